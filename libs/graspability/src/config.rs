//! The S0 graspability learner's configuration: science §3's \[S\] values and our \[I\] readings,
//! each a field with the science notes' default.

use serde::{Deserialize, Serialize};
use temper_protocol::seed::{self, Stream};

use crate::impulsiveness::ImpulsivenessModel;
use crate::qtable::Learning;
use crate::temperature::TemperatureCurve;

/// A configuration value out of its range; the message names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid graspability learner configuration: {0}")]
pub struct S0ConfigError(pub String);

/// The action-selection method and its own parameter (science §3.2).
///
/// Serde form: internally tagged by `name`, e.g. `{"name": "M4", "gamma": 100}`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Default)]
#[serde(tag = "name", deny_unknown_fields)]
pub enum Method {
    /// ε-greedy; no frustration rule (pairs dropped after |A| consecutive failures).
    M1 {
        /// ε (\[I\] 0.1).
        #[serde(default = "default_epsilon")]
        epsilon: f64,
    },
    /// Softmax with a fixed temperature (Eq. 4); no frustration rule.
    M2 {
        /// τ (\[I\] 1.0).
        #[serde(default = "default_tau")]
        tau: f64,
    },
    /// Softmax with τ(f), frustration leak L = 1 \[S\] (the default).
    #[default]
    M3,
    /// Softmax with τ(f), leak from impulsiveness (Eq. 6).
    M4 {
        /// Γ, the impulsiveness (\[S\] the paper runs 0.01 and 100; no default).
        gamma: f64,
    },
}

fn default_epsilon() -> f64 {
    0.1
}

fn default_tau() -> f64 {
    1.0
}

impl Method {
    /// M3 and M4 decide with frustration: the pair tolerance (Eq. 7) and the frustration limit
    /// (Eq. 8). M1 and M2 only count consecutive failures.
    pub fn uses_frustration(&self) -> bool {
        matches!(self, Self::M3 | Self::M4 { .. })
    }

    /// "M1" … "M4".
    pub fn label(&self) -> &'static str {
        match self {
            Self::M1 { .. } => "M1",
            Self::M2 { .. } => "M2",
            Self::M3 => "M3",
            Self::M4 { .. } => "M4",
        }
    }
}

/// Configuration of one S0 graspability run: one object, one method, one seed.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct S0LearnerConfig {
    /// The run's seed; pair order, policy and trial seeds derive from it.
    pub run_seed: u64,
    /// The action-selection method (default M3).
    pub method: Method,
    /// α of Eq. 3 (\[I\] 0.1).
    pub alpha: f64,
    /// γ of Eq. 3, the discount (\[I\] 0.9); not M4's Γ.
    pub discount: f64,
    /// Q₀, every Q value at the start (\[I\] 0).
    pub q0: f64,
    /// R_max, the reward of a success (\[S\] 10); also Eq. 6's value.
    pub reward_success: f64,
    /// R_min, the reward of a failure (\[S\] 0.1).
    pub reward_failure: f64,
    /// K: consecutive successes on one pair that make the object graspable (\[I\] 3).
    pub successes_to_graspable: u32,
    /// |A|: consecutive failures on one pair that drop it (\[I\] 6; M1/M2's rule, M3/M4's cap).
    pub failure_cap: u32,
    /// A₀ of Eq. 5 on a failure (\[I\] 1; 0 on a success).
    pub failure_drive: f64,
    /// The leak L of M1–M3 (\[S\] 1 for M3; M1/M2 log f with it).
    pub leak: f64,
    /// τ(f) of M3/M4.
    pub temperature: TemperatureCurve,
    /// Eq. 6's constants for M4.
    pub impulsiveness: ImpulsivenessModel,
}

impl Default for S0LearnerConfig {
    fn default() -> Self {
        Self {
            run_seed: 0,
            method: Method::default(),
            alpha: 0.1,
            discount: 0.9,
            q0: 0.0,
            reward_success: 10.0,
            reward_failure: 0.1,
            successes_to_graspable: 3,
            failure_cap: 6,
            failure_drive: 1.0,
            leak: 1.0,
            temperature: TemperatureCurve::default(),
            impulsiveness: ImpulsivenessModel::default(),
        }
    }
}

fn check(name: &str, v: f64, ok: bool, want: &str) -> Result<(), S0ConfigError> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(S0ConfigError(format!("{name} = {v} must be {want}")))
    }
}

impl S0LearnerConfig {
    /// Checks every value once, at load.
    pub fn validate(&self) -> Result<(), S0ConfigError> {
        let unit = |name: &str, v: f64| check(name, v, (0.0..=1.0).contains(&v), "in [0, 1]");
        let positive = |name: &str, v: f64| check(name, v, v > 0.0, "positive and finite");
        let non_negative = |name: &str, v: f64| check(name, v, v >= 0.0, "≥ 0 and finite");
        let finite = |name: &str, v: f64| check(name, v, true, "finite");
        match self.method {
            Method::M1 { epsilon } => unit("method.epsilon", epsilon)?,
            Method::M2 { tau } => positive("method.tau", tau)?,
            Method::M3 => {}
            Method::M4 { gamma } => non_negative("method.gamma", gamma)?,
        }
        unit("alpha", self.alpha)?;
        unit("discount", self.discount)?;
        finite("q0", self.q0)?;
        finite("reward_success", self.reward_success)?;
        finite("reward_failure", self.reward_failure)?;
        if self.successes_to_graspable == 0 {
            return Err(S0ConfigError(
                "successes_to_graspable must be at least 1".into(),
            ));
        }
        if self.failure_cap == 0 {
            return Err(S0ConfigError("failure_cap must be at least 1".into()));
        }
        finite("failure_drive", self.failure_drive)?;
        non_negative("leak", self.leak)?;
        let t = &self.temperature;
        positive("temperature.tau_min", t.tau_min)?;
        check(
            "temperature.tau_max",
            t.tau_max,
            t.tau_max >= t.tau_min,
            "≥ tau_min",
        )?;
        finite("temperature.f_star", t.f_star)?;
        positive("temperature.sigma", t.sigma)?;
        positive("impulsiveness.z", self.impulsiveness.z)?;
        non_negative("impulsiveness.kappa", self.impulsiveness.kappa)?;
        Ok(())
    }

    /// α and γ of Eq. 3.
    pub fn learning(&self) -> Learning {
        Learning {
            alpha: self.alpha,
            gamma: self.discount,
        }
    }

    /// The seed of the policy's random stream (`Stream::Policy`, index 0).
    pub fn policy_seed(&self) -> u64 {
        seed::derive(self.run_seed, Stream::Policy, 0)
    }

    /// The seed of the pair permutation (`Stream::Order`, index 0).
    pub fn order_seed(&self) -> u64 {
        seed::derive(self.run_seed, Stream::Order, 0)
    }

    /// The seed sent to the rig for the trial with 0-based `index` (`Stream::Episode`): a pure
    /// function of the run seed, so a trial rerun on another rig gets the same physics.
    pub fn trial_seed(&self, index: u64) -> u64 {
        seed::derive(self.run_seed, Stream::Episode, index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::impulsiveness::ExpectancyReading;

    #[test]
    fn defaults_are_specs() {
        let c = S0LearnerConfig::default();
        assert_eq!(c.method, Method::M3);
        assert_eq!((c.alpha, c.discount, c.q0), (0.1, 0.9, 0.0));
        assert_eq!((c.reward_success, c.reward_failure), (10.0, 0.1));
        assert_eq!((c.successes_to_graspable, c.failure_cap), (3, 6));
        assert_eq!((c.failure_drive, c.leak), (1.0, 1.0));
        let t = c.temperature;
        assert_eq!(
            (t.tau_min, t.tau_max, t.f_star, t.sigma),
            (0.1, 2.0, 0.5, 0.25)
        );
        let i = c.impulsiveness;
        assert_eq!((i.z, i.kappa), (1.0, 0.01));
        assert_eq!(i.expectancy, ExpectancyReading::SuccessRate);
        assert_eq!(c.validate(), Ok(()));
    }

    #[test]
    fn methods_parse_with_their_defaults_and_m4_needs_gamma() {
        let m = |s: &str| serde_json::from_str::<Method>(s);
        assert_eq!(m(r#"{"name":"M1"}"#).unwrap(), Method::M1 { epsilon: 0.1 });
        assert_eq!(
            m(r#"{"name":"M2","tau":0.5}"#).unwrap(),
            Method::M2 { tau: 0.5 }
        );
        assert_eq!(m(r#"{"name":"M3"}"#).unwrap(), Method::M3);
        assert_eq!(
            m(r#"{"name":"M4","gamma":100}"#).unwrap(),
            Method::M4 { gamma: 100.0 }
        );
        let err = m(r#"{"name":"M4"}"#).unwrap_err().to_string();
        assert!(err.contains("gamma"), "{err}");
        let err = m(r#"{"name":"M1","epsilom":0.2}"#).unwrap_err().to_string();
        assert!(err.contains("epsilom"), "{err}");
        let round = serde_json::to_string(&Method::M4 { gamma: 0.01 }).unwrap();
        assert_eq!(m(&round).unwrap(), Method::M4 { gamma: 0.01 });
    }

    #[test]
    fn json_fills_defaults_and_refuses_unknown_fields() {
        let c: S0LearnerConfig = serde_json::from_str(
            r#"{"run_seed":5,"method":{"name":"M4","gamma":0.01},
                "impulsiveness":{"expectancy":"greedy-probability"}}"#,
        )
        .unwrap();
        assert_eq!(c.run_seed, 5);
        assert_eq!(c.method, Method::M4 { gamma: 0.01 });
        assert_eq!(
            c.impulsiveness.expectancy,
            ExpectancyReading::GreedyProbability
        );
        assert_eq!(c.impulsiveness.kappa, 0.01);
        assert_eq!(c.alpha, 0.1);
        for bad in [r#"{"gamma":0.9}"#, r#"{"temperature":{"tau_mid":1}}"#] {
            let err = serde_json::from_str::<S0LearnerConfig>(bad).unwrap_err();
            assert!(err.to_string().contains("unknown field"), "{err}");
        }
    }

    #[test]
    fn out_of_range_values_name_their_field() {
        let d = S0LearnerConfig::default;
        let mut cases: Vec<(S0LearnerConfig, &str)> = vec![
            (
                S0LearnerConfig {
                    method: Method::M1 { epsilon: 1.5 },
                    ..d()
                },
                "method.epsilon",
            ),
            (
                S0LearnerConfig {
                    method: Method::M2 { tau: 0.0 },
                    ..d()
                },
                "method.tau",
            ),
            (
                S0LearnerConfig {
                    method: Method::M4 { gamma: -1.0 },
                    ..d()
                },
                "method.gamma",
            ),
            (
                S0LearnerConfig {
                    alpha: f64::NAN,
                    ..d()
                },
                "alpha",
            ),
            (
                S0LearnerConfig {
                    discount: 1.1,
                    ..d()
                },
                "discount",
            ),
            (
                S0LearnerConfig {
                    successes_to_graspable: 0,
                    ..d()
                },
                "successes_to_graspable",
            ),
            (
                S0LearnerConfig {
                    failure_cap: 0,
                    ..d()
                },
                "failure_cap",
            ),
            (S0LearnerConfig { leak: -1.0, ..d() }, "leak"),
            (
                S0LearnerConfig {
                    reward_success: f64::INFINITY,
                    ..d()
                },
                "reward_success",
            ),
        ];
        let mut t = d();
        t.temperature.tau_min = 0.0;
        cases.push((t, "temperature.tau_min"));
        let mut t = d();
        t.temperature.tau_max = 0.05;
        cases.push((t, "temperature.tau_max"));
        let mut t = d();
        t.impulsiveness.z = 0.0;
        cases.push((t, "impulsiveness.z"));
        for (c, name) in cases {
            let e = c.validate().unwrap_err();
            assert!(e.to_string().contains(name), "{name}: {e}");
        }
    }

    #[test]
    fn seeds_follow_the_derivation() {
        let c = S0LearnerConfig {
            run_seed: 77,
            ..Default::default()
        };
        assert_eq!(c.policy_seed(), seed::derive(77, Stream::Policy, 0));
        assert_eq!(c.order_seed(), seed::derive(77, Stream::Order, 0));
        assert_eq!(c.trial_seed(4), seed::derive(77, Stream::Episode, 4));
    }
}
