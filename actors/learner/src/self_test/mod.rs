//! A rig's self-test (DESIGN "Rigs, leases and scheduling"): the orchestrator runs it when a
//! rig starts, after a restart and after a fault, before the rig's next lease. It drives the
//! arm to reachable goals and checks where it went, checks that an unreachable goal is
//! refused, and checks that the camera sees the table. A rig that fails is quarantined.
//!
//! Three parts: its configuration ([`config`]), its checks ([`checks`]: pure judgements of
//! what the rig answered) and its process ([`process`]: the order of requests over the rig's
//! ports, and the IPC that connects them to the rig's actors and reports the result).

pub mod checks;
pub mod config;
pub mod process;

pub use checks::CheckFailed;
pub use config::{RigProblem, SelfTestConfig};
pub(crate) use process::run;
pub use process::{coin_checks, s0_checks};
