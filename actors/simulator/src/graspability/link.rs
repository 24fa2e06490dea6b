//! The S0 rig's links, as messages (DESIGN "One S0 trial"): object resets, the arm sim
//! backend's tool link and the world state the camera renders (the Cyton gripper's servo is on
//! the rig's gripper bus, [`crate::serve_rig_bus`]). The trial's state is [`RigState`]'s; the
//! clock is the [`World`]'s, one per rig. What an arm motion does is [`move_arm`]'s alone,
//! whether the tool link or the emulated joint servos ([`super::CytonArmBus`]) commanded it.

use nalgebra::Isometry3;
use temper_kinematics::cyton::Joints;
use temper_protocol::s0_scene::{
    ObjectReset, WorldRequest, WorldState, pose_from_wire, pose_to_wire,
};
use temper_protocol::s0_trial::{S0Step, SimToolCommand, SimToolState};
use temper_protocol::s0_world::ObjectKind;
use temper_protocol::scene::SceneReady;
use temper_sim_world::coin::{Motion, World};
use temper_sim_world::graspability::{Approach, RigState};

/// A tool command the simulator does not carry out.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ToolCommandError {
    /// The pose has a NaN or infinite value, or a quaternion not of unit norm.
    #[error("tool pose {0:?} is not finite or its quaternion is not of unit norm")]
    BadPose([f64; 7]),
    /// The step is none of the S0 steps.
    #[error("step {0} is not an S0 step (1 Reach, 2 Lift, 3 Home)")]
    UnknownStep(u32),
    /// A Reach's approach is neither top-down nor side.
    #[error("approach {0} of a Reach is neither 0 (top-down) nor 1 (side)")]
    UnknownApproach(u32),
    /// The duration is negative, NaN or infinite.
    #[error("duration {0} s is not a finite, non-negative number")]
    BadDuration(f64),
    /// A joint angle is NaN or infinite.
    #[error("joints {0:?} rad are not all finite")]
    BadJoints(Joints),
}

/// One motion of the S0 arm, however it was commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmMove {
    /// The tool pose at the end (tool frame → world).
    pub tool: Isometry3<f64>,
    /// The joint angles at the end, rad.
    pub joints: Joints,
    /// The approach ω of a Reach's motion; `None` for the other steps.
    pub reach: Option<Approach>,
    /// Simulated time the motion takes, s (finite, non-negative).
    pub duration_s: f64,
}

/// What an arm motion does to the rig: the tool (and a held object) and the joints go to
/// their end, a Reach sets the approach, and the clock advances by the duration. The one
/// code path of the tool link ([`serve_tool`]) and the emulated joint servos.
pub fn move_arm(world: &mut World, rig: &mut RigState, m: &ArmMove) -> Motion {
    rig.tool_moved(m.tool, &m.joints, m.reach);
    world.elapse(m.duration_s)
}

/// Decodes a tool command, or names what is wrong with it.
pub fn tool_move(req: &SimToolCommand) -> Result<ArmMove, ToolCommandError> {
    let pose = pose_from_wire(req.tool_pose).ok_or(ToolCommandError::BadPose(req.tool_pose))?;
    let step = S0Step::from_wire(req.step).ok_or(ToolCommandError::UnknownStep(req.step))?;
    let reach = match (step, req.approach) {
        (S0Step::Reach, 0) => Some(Approach::TopDown),
        (S0Step::Reach, 1) => Some(Approach::Side),
        (S0Step::Reach, a) => return Err(ToolCommandError::UnknownApproach(a)),
        _ => None,
    };
    if !(req.duration_s.is_finite() && req.duration_s >= 0.0) {
        return Err(ToolCommandError::BadDuration(req.duration_s));
    }
    if !req.joints.iter().all(|q| q.is_finite()) {
        return Err(ToolCommandError::BadJoints(req.joints));
    }
    Ok(ArmMove {
        tool: pose,
        joints: req.joints,
        reach,
        duration_s: req.duration_s,
    })
}

/// Step 1: presents the object (an unknown one clears the table) and resets the rig.
pub fn serve_object_reset(world: &World, rig: &mut RigState, req: &ObjectReset) -> SceneReady {
    let kind = ObjectKind::from_wire(req.object);
    if kind.is_none() {
        tracing::warn!(
            "object reset {} with unknown object {}: the table is cleared",
            req.header.seq,
            req.object
        );
    }
    rig.reset(req.trial_seed, kind);
    tracing::debug!(?kind, seed = req.trial_seed, "object presented");
    SceneReady {
        header: req.header.reply(),
        sim_time_ns: world.sim_time_ns(),
    }
}

/// The object and its current pose, held or not (0 and the identity when the table is empty).
pub fn serve_world(world: &World, rig: &RigState, req: &WorldRequest) -> WorldState {
    let (object, pose) = match rig.world() {
        Some((kind, pose)) => (kind.to_wire(), pose_to_wire(&pose)),
        None => (0, pose_to_wire(&Isometry3::identity())),
    };
    WorldState {
        header: req.header.reply(),
        object,
        pose,
        sim_time_ns: world.sim_time_ns(),
    }
}

/// Steps 3, 5, 7: the tool moves to the command's pose and the clock advances by its duration.
/// A malformed command is not carried out: a warning names the problem and the reply reports
/// the tool where it still is (the state has no reason field).
pub fn serve_tool(
    world: &mut World,
    rig: &mut RigState,
    req: &SimToolCommand,
) -> (SimToolState, Motion) {
    let motion = match tool_move(req) {
        Ok(m) => move_arm(world, rig, &m),
        Err(e) => {
            tracing::warn!("tool command {} not executed: {e}", req.header.seq);
            Motion::IDLE
        }
    };
    let state = SimToolState {
        header: req.header.reply(),
        tool_pose: pose_to_wire(&rig.tool()),
        holding: u32::from(rig.holding()),
        sim_time_ns: world.sim_time_ns(),
    };
    (state, motion)
}

#[cfg(test)]
mod tests;

/// Scenes the simulator's tests share.
#[cfg(test)]
pub(crate) mod fixtures {
    use nalgebra::{Isometry3, Point3, Vector3};
    use temper_protocol::Header;
    use temper_protocol::s0_scene::pose_to_wire;
    use temper_protocol::s0_trial::{S0Step, SimToolCommand};

    use temper_sim_world::graspability::{Approach, Grasp, RigState};

    /// The top-down grasp across the middle of the presented cube.
    pub(crate) fn cube_grasp(rig: &RigState) -> Grasp {
        let (_, cube) = rig.world().unwrap_or_else(|| panic!("no cube presented"));
        let c = cube * Point3::new(0.0, 0.0, 0.025);
        let x = cube.rotation * Vector3::x() * 0.025;
        Grasp::from_pair(&(c - x), &(c + x), Approach::TopDown).unwrap_or_else(|e| panic!("{e}"))
    }

    /// A tool-link command of `step` to `pose` (0.5 s, approach index `approach`).
    pub(crate) fn tool(
        header: Header,
        pose: &Isometry3<f64>,
        step: S0Step,
        approach: u32,
    ) -> SimToolCommand {
        SimToolCommand {
            header,
            tool_pose: pose_to_wire(pose),
            joints: [0.0; 7],
            duration_s: 0.5,
            step: step as u32,
            approach,
        }
    }
}
