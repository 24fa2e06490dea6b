//! What the S0 learner needs from a rig, as a trait: one call runs one trial (arm, gripper,
//! camera, perception) and reports whether the object was lifted and how far it moved.

use serde::{Deserialize, Serialize};

use temper_protocol::grasp::GraspAction;

/// The result of one trial on the rig.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialOutcome {
    /// The object was lifted (the grasp succeeded).
    pub success: bool,
    /// ‖O_v‖ = ‖μ_after − μ_before‖, cm (science §1.6); finite and ≥ 0.
    pub ov_cm: f64,
}

/// A trial the rig could not run. Per DESIGN it is aborted, not failed: the learner learns
/// nothing from it and the same request (same seed) can be run again.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TrialError {
    /// A driver fault, timeout or dead process; the reason names it.
    #[error("trial aborted: {0}")]
    Aborted(String),
    /// SIGINT/SIGTERM arrived while the trial was running.
    #[error("trial interrupted")]
    Interrupted,
}

/// One rig as the S0 trial loop sees it.
pub trait TrialRig {
    /// Executes `action` on grasp pair `pair`, its physics seeded by `trial_seed` on a sim rig.
    fn execute(
        &mut self,
        pair: usize,
        action: GraspAction,
        trial_seed: u64,
    ) -> Result<TrialOutcome, TrialError>;
}
