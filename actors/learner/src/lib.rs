//! temper-learner: the S1 coin Q-learner (SPEC §4) and the S0 graspability learner (SPEC §3).
//!
//! The pure core ([`state`], [`qtable`], [`policy`], [`reward`], [`episode`]) is the science,
//! tested with no IPC; [`episode::CoinLearner`] runs the corrected S1 episode loop over any
//! [`rig::CoinRig`]. [`run()`] wires it to a rig's actor processes ([`process_rig`]) and reports
//! every episode to the orchestrator.
//!
//! [`s0`] is the S0 graspability learner: [`s0::GraspabilityLearner`] runs SPEC §3's reference
//! trial loop one trial at a time over any [`s0::TrialRig`]. [`s0_trial`] is one trial's
//! request sequence over any [`s0_trial::TrialPorts`] and [`s0_measure`] reads its outcome
//! from the percepts; [`s0_process_rig`] runs it over the rig's processes.
//!
//! One process, one run: [`run()`] reads the `--config` JSON, tagged by `"kind"`
//! ([`LearnerConfig`]: `"coin"` or `"graspability"`).

#![warn(missing_docs)]

pub mod actor;
pub mod config;
pub mod episode;
pub mod learner_config;
pub mod lease;
mod link;
pub mod policy;
pub mod process_rig;
pub mod qtable;
pub mod reply;
mod reporting;
pub mod reward;
pub mod rig;
pub mod s0;
mod s0_actor;
pub mod s0_config;
pub mod s0_measure;
pub mod s0_process_rig;
pub mod s0_reply;
pub mod s0_trial;
pub mod self_test;
pub mod state;

#[cfg(test)]
mod fake_rig;

pub use actor::run;
pub use config::CoinLearnerConfig;
pub use episode::CoinLearner;
pub use learner_config::LearnerConfig;
pub use rig::{CameraReading, CoinRig, CoinSighting, FingerState, RigError};
pub use s0_actor::TrialAborted;
pub use s0_config::{GraspabilityConfig, PairSourceSetting};
