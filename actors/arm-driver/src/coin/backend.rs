//! The interface every S1 arm backend implements (sim today, the ABB arm next).

use crate::backend::BackendFault;

/// An arm that moves its tool to a position in the base frame.
///
/// The driver has checked the goal against the envelope before calling; a backend only moves.
pub trait ArmBackend {
    /// Moves the tool to `target_m` (base frame, m) and returns where it ended up.
    fn move_to(&mut self, target_m: [f32; 3]) -> Result<[f32; 3], BackendFault>;

    /// The trace id of the goal about to be served, for backends whose messages carry one.
    fn set_trace(&mut self, _trace_id: u64) {}
}
