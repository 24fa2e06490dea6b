//! temper-graspability: the S0 graspability learner model (science §3). Q-learning over an
//! object's grasp pairs with four action-selection methods (M1 ε-greedy, M2 softmax, M3/M4
//! softmax with a frustration-driven temperature), and frustration (Eq. 5), impulsiveness
//! (Eq. 6), pair tolerance (Eq. 7) and the frustration limit (Eq. 8) deciding when to give up.
//!
//! [`GraspabilityLearner`] is the reference trial loop as a state machine over any
//! [`TrialRig`]; everything else is the pure science it is made of. The crate does no I/O and
//! depends on no IPC crate: the learner process (`temper-learner`) wires it to a rig.

#![warn(missing_docs)]

pub mod config;
pub mod error;
pub mod frustration;
pub mod impulsiveness;
mod learner_state;
pub mod limit;
pub mod pair_order;
pub mod qtable;
pub mod record;
pub mod rig;
pub mod selection;
pub mod temperature;
pub mod tolerance;
pub mod trial_loop;

#[cfg(test)]
mod golden;
#[cfg(test)]
mod loop_tests;
#[cfg(test)]
mod test_rig;

pub use config::{Method, S0ConfigError, S0LearnerConfig};
pub use error::S0Error;
pub use impulsiveness::{ExpectancyReading, ImpulsivenessModel};
pub use qtable::PairQTable;
pub use record::{Decision, TrialRecord, TrialRequest, Verdict};
pub use rig::{TrialError, TrialOutcome, TrialRig};
pub use temper_policy_rng::PolicyRng;
pub use temper_protocol::grasp::{ACTION_COUNT, ActionError, Approach, GraspAction};
pub use temperature::TemperatureCurve;
pub use trial_loop::GraspabilityLearner;
