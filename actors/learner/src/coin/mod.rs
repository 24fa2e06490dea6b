//! S1, the coin learner process (science §4): the model ([`temper_coin`]) over the rig's actor
//! processes. [`process_rig::ProcessRig`] is the [`temper_coin::CoinRig`] over the processes,
//! [`reply`] reads their replies, and the process ([`actor`]) runs the episodes and reports
//! each to the orchestrator.

pub mod actor;
pub mod config;
pub mod process_rig;
pub mod reply;

pub use actor::EpisodeFailed;
pub(crate) use actor::run;
pub use config::{CoinConfigError, CoinLearnerConfig};
pub use process_rig::ProcessRig;
