//! What one S0 trial asks for: the request. The per-trial record and the run's verdict are
//! protocol types ([`temper_protocol::s0_record`]): the orchestrator journals them.

use serde::{Deserialize, Serialize};

use temper_protocol::grasp::GraspAction;
pub use temper_protocol::s0_record::{Decision, TrialRecord, Verdict};

/// The trial the learner wants run next: everything the rig needs plus what the learner
/// computed before it (the τ, L and E of the reference loop's first lines).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialRequest {
    /// 1-based trial number on the object (φ of Eq. 7 once it has run).
    pub trial: u32,
    /// The rig's seed: `seed::derive(run_seed, Stream::Episode, trial − 1)`.
    pub seed: u64,
    /// The grasp-pair index ρ (into the object's pair list).
    pub pair: usize,
    /// The action to execute.
    pub action: GraspAction,
    /// E, the expectancy before the trial.
    pub expectancy: f64,
    /// The softmax temperature used (None for M1).
    pub tau: Option<f64>,
    /// L, the frustration leak for this trial.
    pub leak: f64,
}
