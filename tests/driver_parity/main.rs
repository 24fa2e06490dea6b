//! The drivers themselves on the simulator's emulated Dynamixel buses against the same drivers
//! on the messages of a twin rig (what their `sim` backends send): the statuses and the rigs'
//! states must agree exactly (the in-process form of the sim-vs-Dynamixel parity test, with no
//! process started). The root package holds these tests because they join two actor crates
//! (the drivers) with the simulator, which no actor crate may do.

use nalgebra::{Isometry3, Point3, Vector3};
use temper_protocol::Header;
use temper_protocol::s0_scene::pose_to_wire;
use temper_protocol::s0_trial::{S0Step, SimToolCommand};
use temper_sim_world::graspability::{Approach, Grasp, RigState};

mod arm;
mod gripper;

/// The top-down grasp across the middle of the presented cube.
fn cube_grasp(rig: &RigState) -> Grasp {
    let (_, cube) = rig.world().unwrap_or_else(|| panic!("no cube presented"));
    let c = cube * Point3::new(0.0, 0.0, 0.025);
    let x = cube.rotation * Vector3::x() * 0.025;
    Grasp::from_pair(&(c - x), &(c + x), Approach::TopDown).unwrap_or_else(|e| panic!("{e}"))
}

/// A tool-link command of `step` to `pose` (0.5 s, approach index `approach`).
fn tool(header: Header, pose: &Isometry3<f64>, step: S0Step, approach: u32) -> SimToolCommand {
    SimToolCommand {
        header,
        tool_pose: pose_to_wire(pose),
        joints: [0.0; 7],
        duration_s: 0.5,
        step: step as u32,
        approach,
    }
}
