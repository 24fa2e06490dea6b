//! The interface every S1 arm backend implements (sim today, a Dynamixel arm later), and the
//! faults every backend (S1 and S0) reports.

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
    /// The device reported a tool pose that is not a finite pose (S0).
    #[error("the arm reported an unusable tool pose {0:?}")]
    BadToolPose([f64; 7]),
    /// The tool stopped too far from the commanded pose (S0).
    #[error(
        "the tool stopped {miss_mm:.1} mm and {angle_deg:.2}° from the commanded pose (limits {limit_mm:.1} mm, {limit_deg:.2}°)"
    )]
    MissedToolPose {
        /// Position miss, mm.
        miss_mm: f64,
        /// Orientation miss, degrees.
        angle_deg: f64,
        /// The accepted position miss, mm.
        limit_mm: f64,
        /// The accepted orientation miss, degrees.
        limit_deg: f64,
    },
    /// The actor is shutting down.
    #[error("the arm driver is shutting down")]
    Shutdown,
    /// A Dynamixel bus exchange failed (checksum, timeout, error bits, stuck servo, a goal
    /// outside the joint limits, …), with its reason.
    #[error(transparent)]
    Bus(#[from] temper_servo_bus::BusFault),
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
