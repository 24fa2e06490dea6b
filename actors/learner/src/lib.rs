//! temper-learner: the learner process, a thin shell over the two papers' models. The S1 coin
//! Q-learner's science is [`temper_coin`], the S0 graspability learner's is
//! [`temper_graspability`]; both are pure crates, and this one wires them to a rig's actor
//! processes through `temper-runtime` and reports to the orchestrator.
//!
//! One folder per paper:
//! - [`coin`] (S1, science §4): the process rig ([`coin::ProcessRig`], a
//!   [`temper_coin::CoinRig`] over the rig's processes), reading its replies, the process's
//!   configuration and the episode loop's process ([`coin::EpisodeFailed`]).
//! - [`graspability`] (S0, science §3): one trial's request sequence over any
//!   [`graspability::TrialPorts`] ([`graspability::trial`]), its outcome read from the percepts
//!   ([`graspability::measure`]) and the devices' replies ([`graspability::reply`]), the
//!   process rig ([`graspability::ProcessTrialRig`], a [`temper_graspability::TrialRig`]), the
//!   configuration and the process.
//!
//! What both share: the link to a rig's part ([`link`]), why a rig request failed
//! ([`rig_error`]), the lease's terms ([`lease_terms`]) and the run's checkpoint
//! ([`checkpoint`]), the reports to the orchestrator (`reporting`), and the tagged `--config`
//! ([`config::LearnerConfig`]). A rig's [`self_test`] (its configuration, pure checks and
//! process) runs in a learner process too.
//!
//! One process, one run: [`run()`] reads the `--config` JSON, tagged by `"kind"`
//! ([`LearnerConfig`]: `"coin"`, `"graspability"` or `"self-test"`).

#![warn(missing_docs)]

pub mod checkpoint;
pub mod coin;
pub mod config;
pub mod graspability;
pub mod lease_terms;
pub mod link;
mod reporting;
pub mod rig_error;
pub mod self_test;

use temper_runtime::ActorArgs;

pub use checkpoint::{Checkpoint, CheckpointError};
pub use coin::CoinLearnerConfig;
pub use config::{LearnerConfig, LearnerConfigError};
pub use graspability::{GraspabilityConfig, PairSourceSetting, TrialAborted};
pub use lease_terms::LeaseTerms;
pub use link::Timing;
pub use reporting::RELEASE_TIMEOUT;
pub use rig_error::{Declined, Device, RigError};

/// Runs the learner process: a coin run, a graspability run or a rig's self-test, as
/// `--config`'s `"kind"` says (no `--config`: a coin run with the defaults). See
/// [`LearnerConfig`].
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    match LearnerConfig::parse(args.config.as_deref())? {
        LearnerConfig::Coin(config) => coin::run(args, config),
        LearnerConfig::Graspability(config) => graspability::run(args, config),
        LearnerConfig::SelfTest(config) => self_test::run(args, config),
    }
}
