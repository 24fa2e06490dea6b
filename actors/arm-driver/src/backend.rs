//! The faults every arm backend reports, S1's ([`crate::coin::ArmBackend`]) and S0's
//! ([`crate::graspability::ToolBackend`]).

use std::fmt;
use std::time::Duration;

/// A position shown as `(x, y, z)` with mm resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shown(pub [f32; 3]);

impl fmt::Display for Shown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [x, y, z] = self.0;
        write!(f, "({x:.3}, {y:.3}, {z:.3})")
    }
}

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
    /// A joint goal outside the arm's ranges, refused before anything moved.
    #[error("refused before any setpoint: {0}")]
    JointRange(temper_kinematics::irb140::LimitError),
    /// The ABB controller faulted, or stopped answering, during an EGM motion (its name).
    #[error(transparent)]
    Egm(#[from] temper_egm::MotionFault),
    /// A Dynamixel bus exchange failed (checksum, timeout, error bits, stuck servo, a goal
    /// outside the joint limits, …), with its reason.
    #[error(transparent)]
    Bus(#[from] temper_servo_bus::BusFault),
}
