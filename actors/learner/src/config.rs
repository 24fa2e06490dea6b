//! The coin learner's configuration: SPEC §4 Table V defaults, and our \[I\] values.

use std::time::Duration;

use serde::{Deserialize, Serialize};
use temper_protocol::control::Phase;
use temper_protocol::seed::{self, Stream};

use crate::lease::LeaseTerms;
use crate::qtable::Learning;

/// Longest run id accepted: every episode report carries it within the 1024-byte report limit.
pub const MAX_RUN_ID_LEN: usize = 256;

/// A configuration value out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid coin learner configuration: {0}")]
pub struct ConfigError(pub String);

/// Configuration of one S1 coin learning run (JSON on `--config`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CoinLearnerConfig {
    /// The learning run's content-addressed id (set by the orchestrator).
    pub run_id: String,
    /// The run's seed; every random stream of the run derives from it.
    pub run_seed: u64,
    /// Training episodes (SPEC §4 Table V: 500).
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
    pub connect_timeout_s: f64,
    /// \[I\] How long to wait for each reply of the rig, s: 10 (the camera cycles every 2 s).
    pub reply_timeout_s: f64,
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
            episodes: 500,
            epochs: 50,
            alpha: 0.3,
            gamma: 0.7,
            epsilon: 0.3,
            greedy_episodes: 10,
            connect_timeout_s: 20.0,
            reply_timeout_s: 10.0,
            spin_us: 0,
            lease: LeaseTerms::default(),
        }
    }
}

fn unit_interval(name: &str, v: f64) -> Result<(), ConfigError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(ConfigError(format!("{name} = {v} must lie in [0, 1]")))
    }
}

/// `v` seconds as a duration, if `v` is positive and finite.
pub(crate) fn positive_seconds(v: f64) -> Option<Duration> {
    Duration::try_from_secs_f64(v).ok().filter(|d| !d.is_zero())
}

fn seconds(name: &str, v: f64) -> Result<Duration, ConfigError> {
    positive_seconds(v).ok_or_else(|| {
        ConfigError(format!(
            "{name} = {v} must be a positive, finite number of seconds"
        ))
    })
}

impl CoinLearnerConfig {
    /// Checks every value once, at load; the message names the field that is wrong.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.run_id.is_empty() || self.run_id.len() > MAX_RUN_ID_LEN {
            return Err(ConfigError(format!(
                "run_id must be 1-{MAX_RUN_ID_LEN} bytes, got {}",
                self.run_id.len()
            )));
        }
        if self.epochs == 0 {
            return Err(ConfigError("epochs must be at least 1".into()));
        }
        unit_interval("alpha", self.alpha)?;
        unit_interval("gamma", self.gamma)?;
        unit_interval("epsilon", self.epsilon)?;
        seconds("connect_timeout_s", self.connect_timeout_s)?;
        seconds("reply_timeout_s", self.reply_timeout_s)?;
        self.lease.validate().map_err(ConfigError)?;
        Ok(())
    }

    /// α and γ of Eq. 1.
    pub fn learning(&self) -> Learning {
        Learning {
            alpha: self.alpha,
            gamma: self.gamma,
        }
    }

    /// The connect timeout (call [`Self::validate`] first; an invalid value gives 20 s).
    pub fn connect_timeout(&self) -> Duration {
        seconds("", self.connect_timeout_s).unwrap_or(Duration::from_secs(20))
    }

    /// The reply timeout (call [`Self::validate`] first; an invalid value gives 10 s).
    pub fn reply_timeout(&self) -> Duration {
        seconds("", self.reply_timeout_s).unwrap_or(Duration::from_secs(10))
    }

    /// The spin before a reply wait blocks.
    pub fn spin(&self) -> Duration {
        Duration::from_micros(self.spin_us)
    }

    /// The seed of the policy's random stream.
    pub fn policy_seed(&self) -> u64 {
        seed::derive(self.run_seed, Stream::Policy, 0)
    }

    /// The seed sent to the rig for episode `index` of `phase`: a pure function of the run seed,
    /// so an episode rerun on another rig gets the same physics.
    pub fn episode_seed(&self, phase: Phase, index: u32) -> u64 {
        let stream = match phase {
            Phase::Train => Stream::Episode,
            Phase::Greedy => Stream::Greedy,
        };
        seed::derive(self.run_seed, stream, u64::from(index))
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
        assert_eq!(c.connect_timeout(), Duration::from_secs(20));
        assert_eq!(c.reply_timeout(), Duration::from_secs(10));
        assert_eq!(c.spin(), Duration::ZERO);
        assert_eq!(c.validate(), Ok(()));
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
        let bad = [
            CoinLearnerConfig {
                epochs: 0,
                ..Default::default()
            },
            CoinLearnerConfig {
                alpha: 1.5,
                ..Default::default()
            },
            CoinLearnerConfig {
                gamma: f64::NAN,
                ..Default::default()
            },
            CoinLearnerConfig {
                epsilon: -0.1,
                ..Default::default()
            },
            CoinLearnerConfig {
                reply_timeout_s: 0.0,
                ..Default::default()
            },
            CoinLearnerConfig {
                connect_timeout_s: f64::INFINITY,
                ..Default::default()
            },
            CoinLearnerConfig {
                run_id: String::new(),
                ..Default::default()
            },
        ];
        let names = [
            "epochs",
            "alpha",
            "gamma",
            "epsilon",
            "reply_timeout_s",
            "connect_timeout_s",
            "run_id",
        ];
        for (c, name) in bad.iter().zip(names) {
            let e = c.validate().unwrap_err();
            assert!(e.to_string().contains(name), "{e}");
        }
    }

    #[test]
    fn seeds_follow_the_derivation_and_separate_phases() {
        let c = CoinLearnerConfig {
            run_seed: 77,
            ..Default::default()
        };
        assert_eq!(c.policy_seed(), seed::derive(77, Stream::Policy, 0));
        assert_eq!(
            c.episode_seed(Phase::Train, 3),
            seed::derive(77, Stream::Episode, 3)
        );
        assert_eq!(
            c.episode_seed(Phase::Greedy, 3),
            seed::derive(77, Stream::Greedy, 3)
        );
        assert_ne!(
            c.episode_seed(Phase::Train, 3),
            c.episode_seed(Phase::Greedy, 3)
        );
    }
}
