//! S0 Algorithm 1: candidate grasp pairs from the cross-sections of the edge cloud H at three
//! reference heights (science §2.2, §2.3, the \[I\] procedure).

use std::collections::HashSet;

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::error::{non_negative, positive};
use crate::pair::angle_between;
use crate::{GraspPair, Observation, PlanError, Reference};

/// An anchor closer than this to the reference axis has no direction towards it, m.
const MIN_ANCHOR_OFFSET_M: f64 = 1e-6;

/// Deviations this close are a tie (rounding of atan2 on mirror-symmetric points), rad.
const ANGLE_TIE_RAD: f64 = 1e-9;

/// The tolerances of Algorithm 1 (science §2.2, §2.3 \[I\]).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PairConfig {
    /// δ_z: half thickness of a cross-section, m (science §2.2: 5 mm).
    pub delta_z_m: f64,
    /// δ_θ: how far the direction q → p may deviate from q → ref, degrees (science §2.3: 3°).
    pub delta_theta_deg: f64,
    /// How far the top and bottom references move inwards from z_max and z_min, m, so that
    /// their sections are not empty (\[I\] 5 mm; capped at half the object's height).
    pub reference_inset_m: f64,
}

impl Default for PairConfig {
    fn default() -> Self {
        Self {
            delta_z_m: 0.005,
            delta_theta_deg: 3.0,
            reference_inset_m: 0.005,
        }
    }
}

impl PairConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), PlanError> {
        positive("delta_z_m", self.delta_z_m)?;
        positive("delta_theta_deg", self.delta_theta_deg)?;
        if self.delta_theta_deg >= 90.0 {
            return Err(PlanError::BadParameter {
                name: "delta_theta_deg",
                value: self.delta_theta_deg,
                why: "must be < 90° (a wider cone no longer points through the reference)",
            });
        }
        non_negative("reference_inset_m", self.reference_inset_m)
    }
}

/// The three reference heights of Algorithm 1, in the order of [`Reference::ALL`]:
/// z_max − inset, z_min + inset and μ_z (science §2.2), table frame, m.
///
/// The inset is capped at half of z_max − z_min, so a flat object's top and bottom references
/// meet in its middle instead of crossing. `edges` must not be empty (it is `validate`d).
pub fn reference_heights(
    obs: &Observation<'_>,
    cfg: &PairConfig,
) -> Result<[(Reference, f64); 3], PlanError> {
    obs.validate()?;
    let (z_min, z_max) = obs
        .edges
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.z), hi.max(p.z))
        });
    let inset = cfg.reference_inset_m.min(0.5 * (z_max - z_min));
    Ok([
        (Reference::Top, z_max - inset),
        (Reference::Bottom, z_min + inset),
        (Reference::Centre, obs.centroid.z),
    ])
}

/// science §2.2: the cross-section C(z_ref) = { h ∈ H : |h_z − z_ref| ≤ δ_z }, as indices into H.
pub fn cross_section(edges: &[Point3<f64>], z_ref: f64, delta_z: f64) -> Vec<usize> {
    edges
        .iter()
        .enumerate()
        .filter(|(_, h)| (h.z - z_ref).abs() <= delta_z)
        .map(|(i, _)| i)
        .collect()
}

/// Runs Algorithm 1 on one object: every candidate pair from the three references, without
/// duplicates, in a deterministic order (reference, then anchor index in H).
///
/// For each reference height z_ref, with ref = (μ_x, μ_y, z_ref), every q ∈ C(z_ref) is an
/// anchor in turn. It pairs with the p ∈ C(z_ref) that lies beyond ref as seen from q
/// ((p − ref)·(ref − q) > 0 in the table plane) and whose direction atan2(p − q) matches
/// atan2(ref − q) within δ_θ; angles are compared through atan2, never through slopes. Of
/// several such p the best-matching one wins: the smallest angular deviation (within 1e-9 rad
/// counts as a tie), then the smallest |p_z − q_z| (a level pair), then the first in H. An unordered pair {q, p} is kept
/// once, by the first reference that finds it.
pub fn generate_pairs(
    obs: &Observation<'_>,
    cfg: &PairConfig,
) -> Result<Vec<GraspPair>, PlanError> {
    cfg.validate()?;
    let references = reference_heights(obs, cfg)?;
    let delta_theta = cfg.delta_theta_deg.to_radians();
    let mut seen = HashSet::new();
    let mut pairs = Vec::new();
    for (reference, z_ref) in references {
        let section = cross_section(obs.edges, z_ref, cfg.delta_z_m);
        let centre = [obs.centroid.x, obs.centroid.y];
        for &qi in &section {
            let Some(pi) = best_partner(obs.edges, &section, qi, centre, delta_theta) else {
                continue;
            };
            if seen.insert((qi.min(pi), qi.max(pi))) {
                pairs.push(GraspPair::new(obs.edges[qi], obs.edges[pi], reference));
            }
        }
        tracing::debug!(
            ?reference,
            z_ref,
            section = section.len(),
            pairs = pairs.len(),
            "algorithm 1 section"
        );
    }
    Ok(pairs)
}

/// The best-matching partner of anchor `qi` in `section`, if any (see [`generate_pairs`]).
fn best_partner(
    edges: &[Point3<f64>],
    section: &[usize],
    qi: usize,
    centre: [f64; 2],
    delta_theta: f64,
) -> Option<usize> {
    let q = edges[qi];
    let to_ref = [centre[0] - q.x, centre[1] - q.y];
    if to_ref[0].hypot(to_ref[1]) < MIN_ANCHOR_OFFSET_M {
        return None;
    }
    let theta_ref = to_ref[1].atan2(to_ref[0]);
    let mut best: Option<(f64, f64, usize)> = None;
    for &pi in section {
        let p = edges[pi];
        let beyond = (p.x - centre[0]) * to_ref[0] + (p.y - centre[1]) * to_ref[1];
        if pi == qi || beyond <= 0.0 {
            continue;
        }
        let deviation = angle_between((p.y - q.y).atan2(p.x - q.x), theta_ref);
        if deviation > delta_theta {
            continue;
        }
        let candidate = (deviation, (p.z - q.z).abs(), pi);
        let better = match best {
            None => true,
            Some(b) if (candidate.0 - b.0).abs() <= ANGLE_TIE_RAD => candidate.1 < b.1,
            Some(b) => candidate.0 < b.0,
        };
        if better {
            best = Some(candidate);
        }
    }
    best.map(|b| b.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(edges: &[Point3<f64>]) -> Observation<'_> {
        Observation::in_world(edges, Point3::new(0.0, 0.0, 0.0))
    }

    #[test]
    fn the_direction_tolerance_is_delta_theta() {
        // Anchor q at (−0.02, 0), ref at the origin; candidates beyond ref at 2.5° and 3.5° off
        // the line q → ref, as seen from q.
        let at = |deg: f64| {
            let (s, c) = deg.to_radians().sin_cos();
            Point3::new(-0.02 + 0.04 * c, 0.04 * s, 0.0)
        };
        let edges = [Point3::new(-0.02, 0.0, 0.0), at(3.5), at(2.5)];
        assert_eq!(
            best_partner(&edges, &[0, 1, 2], 0, [0.0, 0.0], 3f64.to_radians()),
            Some(2)
        );
        assert_eq!(
            best_partner(&edges, &[0, 1], 0, [0.0, 0.0], 3f64.to_radians()),
            None
        );
        // As an anchor, the 3.5° point sees q 3.5° off its own line to ref: no partner; the
        // 2.5° point finds q again, and the duplicate is dropped.
        let pairs = generate_pairs(&obs(&edges), &PairConfig::default()).unwrap();
        assert_eq!(pairs.len(), 1, "{pairs:?}");
        assert_eq!((pairs[0].p1, pairs[0].p2), (edges[0], edges[2]));
    }

    #[test]
    fn the_best_matching_partner_wins() {
        let edges = [
            Point3::new(-0.02, 0.0, 0.0),
            Point3::new(0.02, 0.0005, 0.0),  // 0.72° off
            Point3::new(0.02, -0.0002, 0.0), // 0.29° off
            Point3::new(0.02, 0.0, 0.004),   // 0° off, 4 mm higher: the angle decides first
        ];
        let delta = 3f64.to_radians();
        assert_eq!(
            best_partner(&edges, &[0, 1, 2, 3], 0, [0.0, 0.0], delta),
            Some(3)
        );
        assert_eq!(
            best_partner(&edges, &[0, 1, 2], 0, [0.0, 0.0], delta),
            Some(2)
        );
    }

    #[test]
    fn a_level_partner_breaks_an_exact_angle_tie() {
        let edges = [
            Point3::new(-0.02, 0.0, 0.002),
            Point3::new(0.02, 0.0, 0.006),
            Point3::new(0.02, 0.0, 0.003),
        ];
        assert_eq!(
            best_partner(&edges, &[0, 1, 2], 0, [0.0, 0.0], 3f64.to_radians()),
            Some(2)
        );
    }

    #[test]
    fn points_on_the_near_side_never_pair() {
        // Both points on the same side of ref: no pair even though they are collinear with it.
        let edges = [Point3::new(0.01, 0.0, 0.0), Point3::new(0.03, 0.0, 0.0)];
        assert!(
            generate_pairs(&obs(&edges), &PairConfig::default())
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn the_inset_is_capped_for_flat_objects() {
        let edges = [Point3::new(0.0, 0.0, 0.010), Point3::new(0.0, 0.0, 0.014)];
        let refs = reference_heights(&obs(&edges), &PairConfig::default()).unwrap();
        assert_eq!(refs[0], (Reference::Top, 0.012));
        assert_eq!(refs[1], (Reference::Bottom, 0.012));
        assert_eq!(refs[2], (Reference::Centre, 0.0));
    }

    #[test]
    fn bad_input_is_named() {
        let nan = [Point3::new(0.0, f64::NAN, 0.0)];
        assert!(matches!(
            generate_pairs(&obs(&nan), &PairConfig::default()),
            Err(PlanError::NonFiniteEdgePoint { index: 0, .. })
        ));
        assert_eq!(
            generate_pairs(&obs(&[]), &PairConfig::default()),
            Err(PlanError::EmptyEdgeCloud)
        );
        let cfg = PairConfig {
            delta_theta_deg: 0.0,
            ..PairConfig::default()
        };
        assert!(matches!(
            cfg.validate(),
            Err(PlanError::BadParameter {
                name: "delta_theta_deg",
                ..
            })
        ));
    }
}
