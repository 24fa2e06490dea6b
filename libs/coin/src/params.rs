//! What one S1 learning run's episode loop is told: the run's id and seed, and Table V's
//! epochs, α, γ and ε; each checked once, with the seeds every random stream derives from.

use temper_protocol::control::Phase;
use temper_protocol::seed::{self, Stream};

use crate::qtable::Learning;
use crate::table_v;

/// A parameter out of its range; the message names it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamsError {
    /// An episode needs at least one action.
    #[error("invalid coin learner configuration: epochs must be at least 1")]
    NoEpochs,
    /// α, γ or ε outside [0, 1] (or NaN).
    #[error("invalid coin learner configuration: {name} = {value} must lie in [0, 1]")]
    OutsideUnitInterval {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

/// The parameters of one S1 learning run that the episode loop uses.
#[derive(Debug, Clone, PartialEq)]
pub struct CoinParams {
    /// The learning run's id, carried into every episode record.
    pub run_id: String,
    /// The run's seed; every random stream of the run derives from it.
    pub run_seed: u64,
    /// Max epochs (finger actions) per episode (Table V: 50).
    pub epochs: u32,
    /// Learning rate α (Table V: 0.3).
    pub alpha: f64,
    /// Discount factor γ (Table V: 0.7).
    pub gamma: f64,
    /// Exploration rate ε of the training phase (Table V: 0.3).
    pub epsilon: f64,
}

impl Default for CoinParams {
    fn default() -> Self {
        Self {
            run_id: "coin".into(),
            run_seed: 0,
            epochs: table_v::EPOCHS,
            alpha: table_v::ALPHA,
            gamma: table_v::GAMMA,
            epsilon: table_v::EPSILON,
        }
    }
}

fn unit_interval(name: &'static str, value: f64) -> Result<(), ParamsError> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(ParamsError::OutsideUnitInterval { name, value })
    }
}

impl CoinParams {
    /// Checks every parameter; the error names the one that is wrong.
    pub fn validate(&self) -> Result<(), ParamsError> {
        if self.epochs == 0 {
            return Err(ParamsError::NoEpochs);
        }
        unit_interval("alpha", self.alpha)?;
        unit_interval("gamma", self.gamma)?;
        unit_interval("epsilon", self.epsilon)?;
        Ok(())
    }

    /// α and γ of Eq. 1.
    pub fn learning(&self) -> Learning {
        Learning {
            alpha: self.alpha,
            gamma: self.gamma,
        }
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
        let p = CoinParams::default();
        assert_eq!(p.epochs, 50);
        assert_eq!((p.alpha, p.gamma, p.epsilon), (0.3, 0.7, 0.3));
        assert_eq!(p.validate(), Ok(()));
    }

    #[test]
    fn out_of_range_values_name_their_parameter() {
        let d = CoinParams::default;
        let cases = [
            (CoinParams { epochs: 0, ..d() }, "epochs"),
            (CoinParams { alpha: 1.5, ..d() }, "alpha"),
            (
                CoinParams {
                    gamma: f64::NAN,
                    ..d()
                },
                "gamma",
            ),
            (
                CoinParams {
                    epsilon: -0.1,
                    ..d()
                },
                "epsilon",
            ),
        ];
        for (p, name) in cases {
            let e = p.validate().unwrap_err();
            assert!(e.to_string().contains(name), "{e}");
        }
    }

    #[test]
    fn seeds_follow_the_derivation_and_separate_phases() {
        let p = CoinParams {
            run_seed: 77,
            ..Default::default()
        };
        assert_eq!(p.policy_seed(), seed::derive(77, Stream::Policy, 0));
        assert_eq!(
            p.episode_seed(Phase::Train, 3),
            seed::derive(77, Stream::Episode, 3)
        );
        assert_eq!(
            p.episode_seed(Phase::Greedy, 3),
            seed::derive(77, Stream::Greedy, 3)
        );
        assert_ne!(
            p.episode_seed(Phase::Train, 3),
            p.episode_seed(Phase::Greedy, 3)
        );
    }
}
