//! The coin learner process's configuration (JSON on `--config`, `"kind": "coin"`): the run's
//! [`CoinParams`] with science §4.2 Table V's defaults ([`temper_coin::table_v`]), how many
//! episodes of each phase to run, and how the process waits for its rig.

use std::time::Duration;

use serde::{Deserialize, Serialize};
use temper_coin::{CoinParams, GREEDY_EPISODES, ParamsError, table_v};
use temper_protocol::Seconds;

use crate::config::MAX_RUN_ID_LEN;
use crate::lease_terms::LeaseTerms;
use crate::link::Timing;

/// A configuration value out of its range; the message names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoinConfigError {
    /// An empty or too long run id.
    #[error("invalid coin learner configuration: run_id must be 1-{MAX_RUN_ID_LEN} bytes, got {0}")]
    RunId(usize),
    /// A learning parameter out of its range.
    #[error(transparent)]
    Params(#[from] ParamsError),
}

/// Configuration of one S1 coin learning run (JSON on `--config`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CoinLearnerConfig {
    /// The learning run's content-addressed id (set by the orchestrator).
    pub run_id: String,
    /// The run's seed; every random stream of the run derives from it.
    pub run_seed: u64,
    /// Training episodes (science §4.2 Table V: 500).
    pub episodes: u32,
    /// Max epochs (finger actions) per episode (Table V: 50).
    pub epochs: u32,
    /// Learning rate α (Table V: 0.3).
    pub alpha: f64,
    /// Discount factor γ (Table V: 0.7).
    pub gamma: f64,
    /// Exploration rate ε (Table V: 0.3; \[I\] 1.0 reproduces the paper's uniform runs, Fig 10).
    pub epsilon: f64,
    /// \[I\] Greedy evaluation episodes after training (ε = 0, no learning; Fig 9): 10.
    pub greedy_episodes: u32,
    /// \[I\] How long to wait for the rig's actors and the orchestrator at start, s: 20.
    pub connect_timeout_s: Seconds,
    /// \[I\] How long to wait for each reply of the rig, s: 10 (the camera cycles every 2 s).
    pub reply_timeout_s: Seconds,
    /// \[I\] How long a reply wait spins before it blocks, µs: 0 (block at once, no busy core).
    pub spin_us: u64,
    /// The lease this process runs under, and the run's checkpoint.
    pub lease: LeaseTerms,
}

impl Default for CoinLearnerConfig {
    fn default() -> Self {
        Self {
            run_id: "coin".into(),
            run_seed: 0,
            episodes: table_v::EPISODES,
            epochs: table_v::EPOCHS,
            alpha: table_v::ALPHA,
            gamma: table_v::GAMMA,
            epsilon: table_v::EPSILON,
            greedy_episodes: GREEDY_EPISODES,
            connect_timeout_s: Seconds::lit(20.0),
            reply_timeout_s: Seconds::lit(10.0),
            spin_us: 0,
            lease: LeaseTerms::default(),
        }
    }
}

impl CoinLearnerConfig {
    /// Checks every value once, at load; the message names the field that is wrong. (Durations
    /// are checked when the JSON is read: they are [`Seconds`].)
    pub fn validate(&self) -> Result<(), CoinConfigError> {
        if self.run_id.is_empty() || self.run_id.len() > MAX_RUN_ID_LEN {
            return Err(CoinConfigError::RunId(self.run_id.len()));
        }
        self.params().validate()?;
        Ok(())
    }

    /// What the episode loop is told: the run's id and seed, epochs, α, γ and ε.
    pub fn params(&self) -> CoinParams {
        CoinParams {
            run_id: self.run_id.clone(),
            run_seed: self.run_seed,
            epochs: self.epochs,
            alpha: self.alpha,
            gamma: self.gamma,
            epsilon: self.epsilon,
        }
    }

    /// How long to wait for the rig.
    pub fn timing(&self) -> Timing {
        Timing {
            connect: self.connect_timeout_s.duration(),
            reply: self.reply_timeout_s.duration(),
            spin: Duration::from_micros(self.spin_us),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_v() {
        let c = CoinLearnerConfig::default();
        assert_eq!((c.episodes, c.epochs), (500, 50));
        assert_eq!((c.alpha, c.gamma, c.epsilon), (0.3, 0.7, 0.3));
        assert_eq!(c.greedy_episodes, 10);
        assert_eq!(
            c.timing(),
            Timing {
                connect: Duration::from_secs(20),
                reply: Duration::from_secs(10),
                spin: Duration::ZERO,
            }
        );
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(c.params(), CoinParams::default());
    }

    #[test]
    fn json_fills_defaults_and_refuses_unknown_fields() {
        let c: CoinLearnerConfig =
            serde_json::from_str(r#"{"run_id":"r1","run_seed":9,"epsilon":1.0}"#).unwrap();
        assert_eq!(c.run_id, "r1");
        assert_eq!(c.run_seed, 9);
        assert_eq!(c.epsilon, 1.0);
        assert_eq!(c.episodes, 500);
        let err = serde_json::from_str::<CoinLearnerConfig>(r#"{"epsilom":1.0}"#).unwrap_err();
        assert!(err.to_string().contains("epsilom"), "{err}");
    }

    #[test]
    fn out_of_range_values_name_their_field() {
        let d = CoinLearnerConfig::default;
        let cases = [
            (CoinLearnerConfig { epochs: 0, ..d() }, "epochs"),
            (CoinLearnerConfig { alpha: 1.5, ..d() }, "alpha"),
            (
                CoinLearnerConfig {
                    gamma: f64::NAN,
                    ..d()
                },
                "gamma",
            ),
            (
                CoinLearnerConfig {
                    epsilon: -0.1,
                    ..d()
                },
                "epsilon",
            ),
            (
                CoinLearnerConfig {
                    run_id: String::new(),
                    ..d()
                },
                "run_id",
            ),
        ];
        for (c, name) in cases {
            let e = c.validate().unwrap_err();
            assert!(e.to_string().contains(name), "{e}");
        }
    }

    #[test]
    fn a_bad_number_of_seconds_is_refused_at_parse_naming_the_bound() {
        for (json, bound) in [
            (
                r#"{"connect_timeout_s":1e20}"#,
                "beyond the bound of 1000000 s",
            ),
            (r#"{"reply_timeout_s":0}"#, "must be more than 0 s"),
            (r#"{"lease":{"seconds":-2}}"#, "must be at least 0 s"),
        ] {
            let e = serde_json::from_str::<CoinLearnerConfig>(json)
                .unwrap_err()
                .to_string();
            assert!(e.contains(bound), "{json}: {e}");
        }
    }
}
