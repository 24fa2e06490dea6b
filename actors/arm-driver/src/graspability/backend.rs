//! The interface of an S0 arm backend: it moves the Cyton's tool to the end of one planned
//! trajectory (`sim`: the simulator's tool link, [`crate::SimTool`]; `dynamixel`: the joint
//! servos, [`crate::DynamixelJoints`]).

use temper_kinematics::cyton::Joints;
use temper_protocol::grasp::Approach;
use temper_protocol::s0_trial::S0Step;

use crate::backend::BackendFault;

/// One motion of an S0 trial: the end of one planned step's trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolMove {
    /// The tool pose at the end, table frame (x, y, z, qx, qy, qz, qw): FK of `joints`.
    pub tool_pose: [f64; 7],
    /// The joint angles at the end, rad.
    pub joints: Joints,
    /// The speed-limited trajectory's duration, s.
    pub duration_s: f64,
    /// The trial step this motion belongs to.
    pub step: S0Step,
    /// The approach ω of the trial's plan.
    pub approach: Approach,
}

/// Where the tool ended up after a [`ToolMove`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolState {
    /// The tool pose the device reports (x, y, z, qx, qy, qz, qw).
    pub tool_pose: [f64; 7],
    /// Whether the object moves with the tool (held between the fingers).
    pub holding: bool,
    /// The device's clock after the motion, ns (simulated time on a sim rig).
    pub device_time_ns: u64,
}

/// An arm that moves its tool along a planned trajectory and reports where it ended.
///
/// The driver has planned and checked the motion before calling; a backend only moves.
pub trait ToolBackend {
    /// Carries out `motion` and returns the tool's state at its end.
    fn move_tool(&mut self, motion: &ToolMove) -> Result<ToolState, BackendFault>;

    /// The trace id of the goal about to be served, for backends whose messages carry one.
    fn set_trace(&mut self, _trace_id: u64) {}
}

/// The wire value of an approach ω (`SimToolCommand::approach`: 0 top-down, 1 side).
pub fn approach_wire(a: Approach) -> u32 {
    match a {
        Approach::TopDown => 0,
        Approach::Side => 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn approaches_have_the_tool_links_wire_values() {
        assert_eq!(
            (
                approach_wire(Approach::TopDown),
                approach_wire(Approach::Side)
            ),
            (0, 1)
        );
    }
}
