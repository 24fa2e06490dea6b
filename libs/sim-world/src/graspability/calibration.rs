//! The calibration measurement of science §3.10: grasp pairs from a simple
//! antipodal sampler (surface points at three heights, pairs through the axis) × many trial
//! seeds, and the rates and displacements they give. `calibration_tests` holds the bands; the
//! `calibration_report` example prints the table of the module docs.

use nalgebra::{Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use temper_protocol::s0_world::ObjectKind;

use super::config::GraspConfig;
use super::grasp::{Approach, Grasp, GraspError, GraspOutcome, GraspReason, simulate_grasp};
use super::push::ObjectMotion;
use super::scene::{Bodies, SceneObject, presented_pose};

/// Pairs sit this far inside the object's top and bottom, m.
const INSET: f64 = 0.005;
/// Pair directions per height, over a half turn.
pub const DIRECTIONS: usize = 12;
/// Trial seeds per pair.
pub const SEEDS: u64 = 12;

/// Pairs through the object's axis at z_max − inset, μ_z (the centre of mass) and z_min + inset,
/// `DIRECTIONS` directions over a half turn; the points are where rays from outside meet the
/// surface.
pub fn antipodal_pairs(o: &SceneObject) -> Vec<(Point3<f64>, Point3<f64>)> {
    let spec = o.body.spec;
    let c = o.pose.translation.vector;
    let mut pairs = Vec::new();
    for z in [spec.height() - INSET, spec.com_height_m, INSET] {
        for k in 0..DIRECTIONS {
            let a = std::f64::consts::PI * k as f64 / DIRECTIONS as f64;
            let u = Vector3::new(a.cos(), a.sin(), 0.0);
            let centre = Point3::new(c.x, c.y, z);
            let hit = |s: f64| {
                let from = centre + u * (s * 0.3);
                o.ray_solid()
                    .cast_ray(&from, &(-u * s), 0.6)
                    .map(|h| from - u * s * h.distance)
            };
            if let (Some(p1), Some(p2)) = (hit(-1.0), hit(1.0)) {
                pairs.push((p1, p2));
            }
        }
    }
    pairs
}

/// The outcomes of every pair × seed for one object and approach.
#[derive(Debug, Clone)]
pub struct Stats {
    /// Trials simulated.
    pub trials: usize,
    /// Trials that lifted the object.
    pub successes: usize,
    /// The failed trials' outcomes.
    pub failures: Vec<GraspOutcome>,
}

impl Stats {
    /// The success rate p.
    pub fn rate(&self) -> f64 {
        self.successes as f64 / self.trials as f64
    }
    /// The mean displacement of the failures (those with `motion`, or all), cm.
    pub fn mean_failure_cm(&self, motion: Option<ObjectMotion>) -> f64 {
        let v: Vec<f64> = self
            .failures
            .iter()
            .filter(|o| motion.is_none_or(|m| o.motion == m))
            .map(|o| o.displacement_m.norm() * 100.0)
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    }
    /// The share of the failures with `motion`.
    pub fn share(&self, motion: ObjectMotion) -> f64 {
        self.failures.iter().filter(|o| o.motion == motion).count() as f64
            / self.failures.len().max(1) as f64
    }
}

/// Every antipodal pair of `kind` (presented upright) × [`SEEDS`] trial seeds, default
/// [`GraspConfig`]; a pair that is no grasp stops the measurement.
pub fn run(bodies: &Bodies, kind: ObjectKind, approach: Approach) -> Result<Stats, GraspError> {
    let cfg = GraspConfig::default();
    let o = SceneObject {
        body: bodies.get(kind),
        pose: presented_pose(),
    };
    let mut s = Stats {
        trials: 0,
        successes: 0,
        failures: Vec::new(),
    };
    for (i, (p1, p2)) in antipodal_pairs(&o).into_iter().enumerate() {
        let g = Grasp::from_pair(&p1, &p2, approach)?;
        for seed in 0..SEEDS {
            let mut rng = ChaCha8Rng::seed_from_u64(seed * 1000 + i as u64);
            let out = simulate_grasp(&o, &g, &cfg, &mut rng);
            s.trials += 1;
            if out.success {
                s.successes += 1;
            } else {
                s.failures.push(out);
            }
        }
    }
    Ok(s)
}

/// One line of the calibration table: p, the failures' displacement, their motions and reasons.
pub fn report(kind: ObjectKind, approach: Approach, s: &Stats) -> String {
    let mut reasons = std::collections::BTreeMap::<String, usize>::new();
    for f in &s.failures {
        let key = match f.reason {
            GraspReason::TooWide(_) => "TooWide".to_string(),
            r => format!("{r:?}"),
        };
        *reasons.entry(key).or_default() += 1;
    }
    format!(
        "{kind:?} {approach:?}: p = {:.3} over {}; failure ‖O_v‖ mean {:.2} cm; toppled {:.2} ({:.2} cm) rolled {:.2} ({:.2} cm); {reasons:?}",
        s.rate(),
        s.trials,
        s.mean_failure_cm(None),
        s.share(ObjectMotion::Toppled),
        s.mean_failure_cm(Some(ObjectMotion::Toppled)),
        s.share(ObjectMotion::Rolled),
        s.mean_failure_cm(Some(ObjectMotion::Rolled)),
    )
}
