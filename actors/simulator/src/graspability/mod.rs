//! S0 (the graspability paper) in the simulator: the S0 trial
//! ([`temper_sim_world::graspability::RigState`]) served as messages: object resets, the arm
//! sim backend's tool link and the world state the camera renders ([`serve_object_reset`],
//! [`serve_tool`], [`serve_world`]), one code path for every arm motion ([`move_arm`]), and the
//! Cyton's joint servos on the emulated bus ([`CytonArmBus`]). The Cyton gripper's servo
//! answers on the rig's gripper bus ([`crate::serve_rig_bus`]).

mod cyton_arm;
mod link;

pub use cyton_arm::{CytonArmBus, CytonArmError, approach_of, is_joint, joint_ids};
pub use link::{
    ArmMove, ToolCommandError, move_arm, serve_object_reset, serve_tool, serve_world, tool_move,
};

#[cfg(test)]
pub(crate) use link::fixtures;
