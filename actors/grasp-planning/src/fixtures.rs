//! science §2.7: the paper-reproduction experiments use fixture pair sets of exactly 84 (cube),
//! 116 (pin) and 92 (ball) feasible pairs. The pipeline's feasible pairs are thinned or topped up
//! to that count, deterministically; [`crate::PairFixture`] stores the result.

use std::collections::HashSet;

use serde::{Deserialize, Serialize};
use temper_protocol::s0_world::ObjectKind;

use crate::{Feasibility, GraspPair, Observation, PairConfig, PlanError, Reach, generate_pairs};

/// science §2.7: the feasible pair counts the paper reports per object.
pub fn paper_pair_count(kind: ObjectKind) -> usize {
    match kind {
        ObjectKind::Cube => 84,
        ObjectKind::Pin => 116,
        ObjectKind::Ball => 92,
    }
}

/// An error while fitting a pair set to a count or reading/writing a fixture file.
#[derive(Debug, thiserror::Error)]
pub enum FixtureError {
    /// Pair generation or the feasibility filter failed.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// A count of zero pairs was asked for.
    #[error("a fixture needs at least one pair")]
    ZeroCount,
    /// Even the most relaxed Algorithm 1 run found too few feasible pairs.
    #[error(
        "cannot reach {wanted} feasible pairs: {found} after {steps} relaxation steps (δ_θ up to {delta_theta_deg}°, δ_z up to {delta_z_m} m)"
    )]
    CannotReachCount {
        /// The count asked for.
        wanted: usize,
        /// The feasible pairs found with the most relaxed tolerances.
        found: usize,
        /// Relaxation steps tried.
        steps: u32,
        /// The widest δ_θ tried, degrees.
        delta_theta_deg: f64,
        /// The thickest δ_z tried, m.
        delta_z_m: f64,
    },
    /// The file's `count` differs from its number of pairs.
    #[error("fixture says count = {count} but holds {pairs} pairs")]
    CountMismatch {
        /// The `count` field.
        count: usize,
        /// The number of pairs.
        pairs: usize,
    },
    /// A pair breaks an invariant of [`GraspPair`].
    #[error("fixture pair {index} is invalid: {why}")]
    BadPair {
        /// Its index in the file.
        index: usize,
        /// What is wrong with it.
        why: crate::fixture_file::PairDefect,
    },
    /// The file is not valid fixture JSON.
    #[error("fixture JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// The file could not be read or written.
    #[error("fixture file {path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}

/// How topping-up relaxes Algorithm 1 (science §2.7 \[I\]): step k widens δ_θ by
/// ⌈k/2⌉·`theta_step_deg` and δ_z by ⌊k/2⌋·`z_step_m`, so the steps alternate between the two
/// tolerances.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct TopUpConfig {
    /// δ_θ increment, degrees (\[I\] 0.5°).
    pub theta_step_deg: f64,
    /// δ_z increment, m (\[I\] 1 mm).
    pub z_step_m: f64,
    /// Relaxation steps before giving up (\[I\] 20: δ_θ up to +5°, δ_z up to +10 mm).
    pub max_steps: u32,
}

impl Default for TopUpConfig {
    fn default() -> Self {
        Self {
            theta_step_deg: 0.5,
            z_step_m: 0.001,
            max_steps: 20,
        }
    }
}

/// Algorithm 1's tolerances at relaxation step `step` (0 = `base` unchanged).
pub fn relaxed(base: &PairConfig, topup: &TopUpConfig, step: u32) -> PairConfig {
    PairConfig {
        delta_theta_deg: base.delta_theta_deg + f64::from(step.div_ceil(2)) * topup.theta_step_deg,
        delta_z_m: base.delta_z_m + f64::from(step / 2) * topup.z_step_m,
        ..base.clone()
    }
}

/// What [`fit_to_count`] did to reach the count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Adjustment {
    /// The pipeline found exactly the count.
    Exact,
    /// An evenly spread subset was kept.
    Thinned {
        /// How many feasible pairs there were.
        from: usize,
    },
    /// Pairs from relaxed Algorithm 1 runs were added.
    ToppedUp {
        /// How many were added.
        added: usize,
        /// The relaxation step that completed the set.
        steps: u32,
        /// δ_θ at that step, degrees.
        delta_theta_deg: f64,
        /// δ_z at that step, m.
        delta_z_m: f64,
    },
}

/// A pair set fitted to an exact count.
#[derive(Debug, Clone, PartialEq)]
pub struct FitReport {
    /// Exactly the asked-for number of feasible pairs, in [`sort_canonical`] order.
    pub pairs: Vec<GraspPair>,
    /// How many feasible pairs the unrelaxed pipeline found.
    pub feasible_found: usize,
    /// What was done to reach the count.
    pub adjustment: Adjustment,
}

/// Sorts pairs by (reference, φ, width), then by midpoint and points, so that the order is total
/// and independent of the order of H.
pub fn sort_canonical(pairs: &mut [GraspPair]) {
    pairs.sort_by(|a, b| {
        a.reference
            .cmp(&b.reference)
            .then(a.phi.total_cmp(&b.phi))
            .then(a.width.total_cmp(&b.width))
            .then_with(|| cmp_coords(a, b))
    });
}

fn cmp_coords(a: &GraspPair, b: &GraspPair) -> std::cmp::Ordering {
    let coords = |p: &GraspPair| [p.midpoint, p.p1, p.p2].map(|q| [q.x, q.y, q.z]).concat();
    coords(a)
        .iter()
        .zip(coords(b).iter())
        .map(|(x, y)| x.total_cmp(y))
        .find(|o| o.is_ne())
        .unwrap_or(std::cmp::Ordering::Equal)
}

/// An evenly spread subset of `n` pairs: sorted canonically, then the indices
/// ⌊(2k + 1)·M / 2n⌋ for k = 0..n (M = the number of pairs). All pairs, sorted, if n ≥ M.
pub fn thin_evenly(pairs: &[GraspPair], n: usize) -> Vec<GraspPair> {
    let mut sorted = pairs.to_vec();
    sort_canonical(&mut sorted);
    let m = sorted.len();
    if n >= m {
        return sorted;
    }
    (0..n).map(|k| sorted[(2 * k + 1) * m / (2 * n)]).collect()
}

/// Fits the object's feasible pairs to exactly `n`: thinning (see [`thin_evenly`]) if there are
/// more, topping up if fewer. Topping up keeps every unrelaxed pair and re-runs Algorithm 1 at
/// [`relaxed`] steps 1, 2, …; each step's new feasible pairs (not yet in the set) are added whole
/// while they fit, and the step that overshoots contributes an evenly spread subset.
pub fn fit_to_count<R: Reach>(
    obs: &Observation<'_>,
    pair_cfg: &PairConfig,
    feasibility: &Feasibility<R>,
    topup: &TopUpConfig,
    n: usize,
) -> Result<FitReport, FixtureError> {
    if n == 0 {
        return Err(FixtureError::ZeroCount);
    }
    let mut pairs = feasibility.feasible_pairs(&generate_pairs(obs, pair_cfg)?)?;
    let found = pairs.len();
    if found >= n {
        let adjustment = if found == n {
            Adjustment::Exact
        } else {
            Adjustment::Thinned { from: found }
        };
        return Ok(FitReport {
            pairs: thin_evenly(&pairs, n),
            feasible_found: found,
            adjustment,
        });
    }
    let mut seen: HashSet<[u64; 6]> = pairs.iter().map(GraspPair::key).collect();
    let mut last = pair_cfg.clone();
    for step in 1..=topup.max_steps {
        last = relaxed(pair_cfg, topup, step);
        let mut fresh = Vec::new();
        for pair in feasibility.feasible_pairs(&generate_pairs(obs, &last)?)? {
            if seen.insert(pair.key()) {
                fresh.push(pair);
            }
        }
        let missing = n - pairs.len();
        pairs.extend(thin_evenly(&fresh, missing));
        tracing::debug!(
            step,
            fresh = fresh.len(),
            total = pairs.len(),
            "fixture top-up step"
        );
        if pairs.len() == n {
            sort_canonical(&mut pairs);
            let adjustment = Adjustment::ToppedUp {
                added: n - found,
                steps: step,
                delta_theta_deg: last.delta_theta_deg,
                delta_z_m: last.delta_z_m,
            };
            return Ok(FitReport {
                pairs,
                feasible_found: found,
                adjustment,
            });
        }
    }
    Err(FixtureError::CannotReachCount {
        wanted: n,
        found: pairs.len(),
        steps: topup.max_steps,
        delta_theta_deg: last.delta_theta_deg,
        delta_z_m: last.delta_z_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Reference;
    use nalgebra::Point3;

    fn fan(count: usize) -> Vec<GraspPair> {
        (0..count)
            .map(|i| {
                let a = i as f64 * 0.01;
                let d = nalgebra::Vector3::new(a.cos(), a.sin(), 0.0) * 0.02;
                let c = Point3::new(0.3, 0.0, 0.02);
                GraspPair::new(c - d, c + d, Reference::Centre)
            })
            .collect()
    }

    #[test]
    fn thinning_is_even_exact_and_order_free() {
        let pairs = fan(10);
        let thin = thin_evenly(&pairs, 4);
        // ⌊(2k+1)·10/8⌋ = 1, 3, 6, 8.
        let expect: Vec<_> = [1, 3, 6, 8].iter().map(|&i| pairs[i]).collect();
        assert_eq!(thin, expect);
        let mut reversed = pairs.clone();
        reversed.reverse();
        assert_eq!(thin_evenly(&reversed, 4), thin);
        assert_eq!(thin_evenly(&pairs, 10).len(), 10);
        assert_eq!(thin_evenly(&pairs, 12).len(), 10);
    }

    #[test]
    fn relaxation_alternates_theta_and_z() {
        let base = PairConfig::default();
        let t = TopUpConfig::default();
        let expect = [(3.0, 0.005), (3.5, 0.005), (3.5, 0.006), (4.0, 0.006)];
        for (k, (theta, z)) in expect.into_iter().enumerate() {
            let c = relaxed(&base, &t, k as u32);
            assert!(
                (c.delta_theta_deg - theta).abs() < 1e-12 && (c.delta_z_m - z).abs() < 1e-12,
                "step {k}: {c:?}"
            );
            assert_eq!(c.reference_inset_m, base.reference_inset_m);
        }
    }

    #[test]
    fn paper_counts() {
        assert_eq!(ObjectKind::ALL.map(paper_pair_count), [84, 116, 92]);
    }
}
