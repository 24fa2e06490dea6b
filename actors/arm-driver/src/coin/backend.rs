//! The interface every S1 arm backend implements: the simulator's arm link and the ABB IRB 140
//! over EGM.

use temper_egm::JointsDeg;

use crate::backend::BackendFault;

/// A checked S1 goal: the IRB 140's axes that put the tool there, and where they put it.
///
/// Every backend gets the same goal: the driver solves the IRB 140's inverse kinematics of
/// every target whatever the backend (refusing one only reachable outside the joint ranges),
/// and the position is the forward kinematics of those axes ([`temper_egm::tool::tool_position`]),
/// so the simulator's tool goes where the real arm's would, to the bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolGoal {
    /// The axes, ° (EGM's unit).
    pub joints_deg: JointsDeg,
    /// The tool point at those axes, base frame, m.
    pub position_m: [f32; 3],
}

/// An arm that moves its tool to a goal in the base frame.
///
/// The driver has checked the goal against the envelope and the joint ranges before calling;
/// a backend only moves.
pub trait ArmBackend {
    /// Moves the tool to `goal` and returns where it ended up (base frame, m).
    fn move_to(&mut self, goal: &ToolGoal) -> Result<[f32; 3], BackendFault>;

    /// The trace id of the goal about to be served, for backends whose messages carry one.
    fn set_trace(&mut self, _trace_id: u64) {}
}
