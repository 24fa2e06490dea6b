//! Frustration → softmax temperature for M3 and M4, science §3.4 \[I\]: an inverted U.

use serde::{Deserialize, Serialize};

/// `τ(f) = τ_min + (τ_max − τ_min)·exp(−(f − f*)² / (2σ²))` (science §3.4 \[I\]): most exploration
/// at an optimal frustration f*, exploitation when frustration is low or high.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct TemperatureCurve {
    /// τ_min, the temperature far from f* (0.1).
    pub tau_min: f64,
    /// τ_max, the temperature at f* (2.0).
    pub tau_max: f64,
    /// f*, the optimal level of frustration (0.5).
    pub f_star: f64,
    /// σ, the width of the U (0.25).
    pub sigma: f64,
}

impl Default for TemperatureCurve {
    fn default() -> Self {
        Self {
            tau_min: 0.1,
            tau_max: 2.0,
            f_star: 0.5,
            sigma: 0.25,
        }
    }
}

impl TemperatureCurve {
    /// τ(f); the τ used at a trial is τ of the frustration before it (science §3.4).
    pub fn tau(&self, f: f64) -> f64 {
        let z = (f - self.f_star) / self.sigma;
        self.tau_min + (self.tau_max - self.tau_min) * (-0.5 * z * z).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_curve_peaks_at_f_star_and_falls_to_tau_min() {
        let c = TemperatureCurve::default();
        assert_eq!(c.tau(0.5), 2.0);
        // One σ away: 0.1 + 1.9·e^{−1/2}.
        let one_sigma = 0.1 + 1.9 * (-0.5f64).exp();
        assert!((c.tau(0.25) - one_sigma).abs() < 1e-15);
        assert!((c.tau(0.75) - one_sigma).abs() < 1e-15);
        // f = 0: two σ below, 0.1 + 1.9·e^{−2} = 0.357137…
        assert!(
            (c.tau(0.0) - 0.357_137_038_1).abs() < 1e-9,
            "{}",
            c.tau(0.0)
        );
        assert!((c.tau(10.0) - 0.1).abs() < 1e-15);
        assert!(c.tau(0.4) > c.tau(0.2) && c.tau(0.6) > c.tau(0.8));
    }
}
