//! Presenting an object for an S0 trial: upright at `PRESENT_AT`, with a small placement jitter
//! drawn from the trial seed, so every rig presents trial k of a run identically.

use nalgebra::Isometry3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use temper_protocol::s0_world::PRESENT_AT;

use crate::graspability::upright_pose;

/// How exactly a person (or the reset routine) puts the object back. \[I\]
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PresentConfig {
    /// Largest placement error along x and y, mm (uniform).
    pub jitter_mm: f64,
    /// Largest yaw error, degrees (uniform).
    pub yaw_jitter_deg: f64,
}

impl Default for PresentConfig {
    fn default() -> Self {
        Self {
            jitter_mm: 2.0,
            yaw_jitter_deg: 2.0,
        }
    }
}

/// The object's pose for the trial with seed `trial_seed`.
pub fn presented(cfg: &PresentConfig, trial_seed: u64) -> Isometry3<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(trial_seed);
    let mut uniform = |half: f64| {
        if half > 0.0 {
            rng.random_range(-half..=half)
        } else {
            0.0
        }
    };
    let dx = uniform(cfg.jitter_mm) / 1000.0;
    let dy = uniform(cfg.jitter_mm) / 1000.0;
    let yaw = uniform(cfg.yaw_jitter_deg).to_radians();
    upright_pose(PRESENT_AT[0] + dx, PRESENT_AT[1] + dy, yaw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_seed_decides_the_jitter_within_its_bounds() {
        let cfg = PresentConfig::default();
        assert_eq!(presented(&cfg, 7), presented(&cfg, 7));
        assert_ne!(presented(&cfg, 7), presented(&cfg, 8));
        for seed in 0..200 {
            let t = presented(&cfg, seed).translation.vector;
            assert!((t.x - PRESENT_AT[0]).abs() <= 0.002 && (t.y - PRESENT_AT[1]).abs() <= 0.002);
            assert_eq!(t.z, 0.0);
        }
        let exact = PresentConfig {
            jitter_mm: 0.0,
            yaw_jitter_deg: 0.0,
        };
        assert_eq!(
            presented(&exact, 3),
            upright_pose(PRESENT_AT[0], PRESENT_AT[1], 0.0)
        );
    }
}
