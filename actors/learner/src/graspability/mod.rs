//! S0, the graspability learner process (science §3): the model ([`temper_graspability`]) over
//! the rig's actor processes. [`trial`] is one trial's request sequence over any
//! [`trial::TrialPorts`], [`measure`] reads its outcome from the percepts and [`reply`] the
//! devices' answers; [`process_rig::ProcessTrialRig`] runs it over the rig's processes, and the
//! process ([`actor`]) runs trials until a verdict and reports each to the orchestrator.

pub mod actor;
pub mod config;
pub mod measure;
pub mod process_rig;
pub mod reply;
pub mod trial;

pub use actor::TrialAborted;
pub(crate) use actor::run;
pub use config::{GraspabilityConfig, PairSourceSetting};
pub use process_rig::{PairsError, ProcessTrialRig};
pub use trial::{TrialPlan, TrialPorts, run_trial};
