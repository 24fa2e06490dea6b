//! temper-arm-driver: the arm actor of a rig, one module per paper.
//!
//! - [`coin`] (S1): the arm motions of the coin episodes (home, over the coin, away; science §4.8)
//!   become tool goals in the arm's base frame; every goal outside the safety envelope (a box cut
//!   by the ABB IRB 140's 810 mm reach, science §5.5) is refused without moving, the rest move on
//!   the `sim` backend ([`SimArm`]) or S1's ABB IRB 140 over Externally Guided Motion
//!   ([`EgmArm`], `temper-egm`). Every goal is solved on the IRB 140 whatever the backend
//!   ([`Irb140Tool`]): a goal only reachable outside the joint ranges is refused too, and the
//!   sim arm's tool goes where the real axes would put it.
//! - [`graspability`] (S0, the Robai Cyton Veta of `temper_kinematics::cyton`): [`plan_grasp`]
//!   turns a grasp pair and an action (approach ω, slide |R_v|; science §3.1) into a checked
//!   [`Plan`] of pre-grasp, grasp, lift, retreat and home, and [`joint_trajectory`] times it
//!   within the joint and tool speeds. [`S0Driver`] serves S0's trial steps: Reach plans the
//!   trial and moves to the grasp, Lift lifts it, Home retreats and goes home, each planned
//!   step one motion of the simulator's tool ([`SimTool`]) or of the joint servos
//!   ([`DynamixelJoints`]: joints 0–6 on a Dynamixel bus). On either backend every joint goal
//!   is snapped onto the servos' counts ([`temper_kinematics::cyton::JointGrid`]), so a sim rig
//!   and a Dynamixel rig get the same goals.
//!
//! Shared by both: the configuration ([`Config`], whose [`Mode`] picks the paper), the faults
//! every backend reports ([`BackendFault`]), the sim backends' link to the rig's simulator
//! (`sim_link.rs`), and the actor shell [`run`] that wires the pure logic — [`Envelope`],
//! [`RigGeometry`], [`Planner`], [`Driver`], the S0 motions, [`S0Driver`], all tested without
//! IPC — to iceoryx2.

#![warn(missing_docs)]

pub mod actor;
pub mod backend;
pub mod coin;
pub mod config;
pub mod graspability;
mod sim_link;

pub use actor::run;
pub use backend::BackendFault;
pub use coin::{
    ArmBackend, Driver, EgmArm, EgmArmConfig, Envelope, EnvelopeError, GoalError, Irb140Tool,
    Planner, Poses, RigGeometry, SimArm, ToolGoal,
};
pub use config::{Backend, Config, ConfigError, Mode, Settings};
pub use graspability::{
    Approach, ArmDynamixel, DynamixelJoints, Goal, GraspAction, MotionConfig, MotionConfigError,
    MotionError, PairError, PairGoal, Plan, PlanStep, S0Driver, S0Refusal, SimTool, SpeedLimits,
    ToolBackend, ToolMove, ToolState, Trajectory, TrajectoryError, Waypoint, Workspace,
    WorkspaceViolation, joint_trajectory, plan_grasp, plan_home,
};
