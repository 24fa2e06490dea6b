//! The interface every arm backend implements (sim today, a Dynamixel arm later).

use std::time::Duration;

use crate::envelope::Shown;

/// Why a backend could not complete a motion.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BackendFault {
    /// The device took the command but did not report back in time.
    #[error("the arm did not report back within {waited:?}")]
    NoReply {
        /// How long we waited.
        waited: Duration,
    },
    /// Nobody took the command (the simulator or the bus is gone).
    #[error("nobody received the arm command: {0}")]
    NotListening(String),
    /// The link to the device failed.
    #[error("arm link failed: {0}")]
    Link(String),
    /// The device reported a position that is not a number.
    #[error("the arm reported a non-finite position {}", Shown(*.0))]
    BadPosition([f32; 3]),
    /// The device stopped too far from the goal.
    #[error("the arm stopped at {} m, {miss_mm:.1} mm from the goal {} m", Shown(*.reached), Shown(*.goal))]
    MissedGoal {
        /// The goal, m.
        goal: [f32; 3],
        /// Where it stopped, m.
        reached: [f32; 3],
        /// The distance between them, mm.
        miss_mm: f32,
    },
    /// The actor is shutting down.
    #[error("the arm driver is shutting down")]
    Shutdown,
}

/// An arm that moves its tool to a position in the base frame.
///
/// The driver has checked the goal against the envelope before calling; a backend only moves.
pub trait ArmBackend {
    /// Moves the tool to `target_m` (base frame, m) and returns where it ended up.
    fn move_to(&mut self, target_m: [f32; 3]) -> Result<[f32; 3], BackendFault>;

    /// The trace id of the goal about to be served, for backends whose messages carry one.
    fn set_trace(&mut self, _trace_id: u64) {}
}
