//! Test-only rigs for the S0 loop.

use crate::rig::{TrialError, TrialOutcome, TrialRig};
use temper_protocol::grasp::GraspAction;

/// science §3.8: every trial fails and moves the object ‖O_v‖ = 1.5 cm (≥ 1 cm,
/// as on the ball). Remembers every call.
#[derive(Debug, Default)]
pub struct FailingRig {
    /// (pair, action, seed) of every trial run.
    pub calls: Vec<(usize, GraspAction, u64)>,
}

/// The golden rig's displacement, cm.
pub const GOLDEN_OV_CM: f64 = 1.5;

impl TrialRig for FailingRig {
    fn execute(
        &mut self,
        pair: usize,
        action: GraspAction,
        trial_seed: u64,
    ) -> Result<TrialOutcome, TrialError> {
        self.calls.push((pair, action, trial_seed));
        Ok(TrialOutcome {
            success: false,
            ov_cm: GOLDEN_OV_CM,
        })
    }
}

/// A rig whose outcome is any function of (pair, action, seed).
pub struct FnRig<F>(pub F);

impl<F> TrialRig for FnRig<F>
where
    F: FnMut(usize, GraspAction, u64) -> Result<TrialOutcome, TrialError>,
{
    fn execute(
        &mut self,
        pair: usize,
        action: GraspAction,
        trial_seed: u64,
    ) -> Result<TrialOutcome, TrialError> {
        (self.0)(pair, action, trial_seed)
    }
}
