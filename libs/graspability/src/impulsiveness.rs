//! Impulsiveness → frustration leak for M4, science §3.5 Eq. 6 (temporal motivation theory):
//! `L = expectancy·value / (Z + Γ·(T − t))`.

use serde::{Deserialize, Serialize};

/// How M4 reads Eq. 6's "expectancy" (science §3.5 \[I\]).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ExpectancyReading {
    /// E = (n_succ + 1)/(n_trials + 2) on the current object, before the trial (the default).
    #[default]
    SuccessRate,
    /// The paper's literal reading: the policy's probability of its greedy action (worse).
    GreedyProbability,
}

/// The \[I\] constants of Eq. 6 (Γ itself belongs to the M4 method).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ImpulsivenessModel {
    /// Z, the discount's additive constant (1: the hyperbolic convention V/(1 + kD)).
    pub z: f64,
    /// κ in `T − t = κ·d`, d = trials since the last success (0.01).
    pub kappa: f64,
    /// Which expectancy M4 uses.
    pub expectancy: ExpectancyReading,
}

impl Default for ImpulsivenessModel {
    fn default() -> Self {
        Self {
            z: 1.0,
            kappa: 0.01,
            expectancy: ExpectancyReading::SuccessRate,
        }
    }
}

/// Laplace's rule of succession, E = (n_succ + 1)/(n_trials + 2) (science §3.5 \[I\]).
pub fn success_rate(n_succ: u32, n_trials: u32) -> f64 {
    (f64::from(n_succ) + 1.0) / (f64::from(n_trials) + 2.0)
}

impl ImpulsivenessModel {
    /// science §3.5 Eq. 6: `L = E·value / (Z + Γ·κ·d)`, value = R_max, d = trials since the last
    /// success. High Γ (impulsive, "short-tempered") → smaller leak → faster frustration.
    pub fn leak(&self, expectancy: f64, value: f64, impulsiveness: f64, d: u32) -> f64 {
        expectancy * value / (self.z + impulsiveness * self.kappa * f64::from(d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq6_by_hand() {
        let m = ImpulsivenessModel::default();
        // First trial on an object: E = 1/2, d = 0 → L = 10·0.5/1 = 5 whatever Γ.
        assert_eq!(success_rate(0, 0), 0.5);
        assert_eq!(m.leak(0.5, 10.0, 100.0, 0), 5.0);
        assert_eq!(m.leak(0.5, 10.0, 0.01, 0), 5.0);
        // Second trial after a failure: E = 1/3, d = 1.
        assert!((m.leak(success_rate(0, 1), 10.0, 100.0, 1) - 10.0 / 6.0).abs() < 1e-15);
        let low = m.leak(success_rate(0, 1), 10.0, 0.01, 1);
        assert!((low - (10.0 / 3.0) / 1.0001).abs() < 1e-15, "{low}");
        // High Γ leaks less.
        assert!(m.leak(0.3, 10.0, 100.0, 5) < m.leak(0.3, 10.0, 0.01, 5));
        assert_eq!(success_rate(3, 4), 4.0 / 6.0);
    }
}
