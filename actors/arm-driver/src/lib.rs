//! temper-arm-driver: the arm actor of a rig. It turns the S1 arm motions (home, over the
//! coin, away; SPEC §4) into tool goals in the arm's base frame, refuses every goal outside
//! the safety envelope (a box cut by the ABB IRB 140's 810 mm reach, SPEC §5) without moving,
//! and moves the rest on a backend: `sim` (the simulator's arm bus), or for S0's Cyton
//! `dynamixel` ([`DynamixelJoints`]: joints 0–6 on a Dynamixel bus).
//!
//! S0 (the Robai Cyton Veta, `temper_protocol::cyton`): [`plan_grasp`] turns a grasp pair and
//! an action (approach ω, slide |R_v|; SPEC §3) into a checked [`Plan`] of pre-grasp, grasp,
//! lift, retreat and home, and [`joint_trajectory`] times it within the joint and tool speeds.
//!
//! In `graspability` mode ([`Mode`]) the actor serves S0's trial steps instead ([`S0Driver`]):
//! Reach plans the trial and moves to the grasp, Lift lifts it, Home retreats and goes home,
//! each planned step one motion of the simulator's tool ([`SimTool`]) or of the joint servos
//! ([`DynamixelJoints`]). On either backend every joint goal is snapped onto the servos'
//! counts ([`JointGrid`]), so a sim rig and a Dynamixel rig get the same goals.
//!
//! Pure logic — [`Envelope`], [`RigGeometry`], [`Planner`], [`Driver`], the S0 motions,
//! [`S0Driver`] — is tested without IPC; [`run`] wires it to iceoryx2.

#![warn(missing_docs)]

pub mod actor;
pub mod approach;
pub mod backend;
pub mod config;
pub mod driver;
pub mod dynamixel;
pub mod envelope;
pub mod geometry;
pub mod grasp_plan;
pub mod motion_config;
pub mod motion_error;
pub mod planner;
pub mod s0_backend;
pub mod s0_driver;
pub mod s0_sim;
pub mod segment;
pub mod sim;
pub mod trajectory;
pub mod workspace;

pub use actor::run;
pub use backend::{ArmBackend, BackendFault};
pub use config::{Backend, Config, ConfigError, Mode, Settings};
pub use driver::Driver;
pub use dynamixel::{ArmDynamixel, DynamixelJoints};
pub use envelope::{Envelope, EnvelopeError};
pub use geometry::RigGeometry;
pub use planner::{GoalError, Planner, Poses};
pub use s0_backend::{ToolBackend, ToolMove, ToolState};
pub use s0_driver::{S0Driver, S0Refusal};
pub use s0_sim::SimTool;
pub use sim::SimArm;
pub use temper_protocol::cyton::JointGrid;

pub use approach::{Approach, GraspAction, PairError, PairGoal};
pub use grasp_plan::{Plan, plan_grasp, plan_home};
pub use motion_config::{MotionConfig, MotionConfigError};
pub use motion_error::{Goal, MotionError};
pub use segment::PlanStep;
pub use trajectory::{SpeedLimits, Trajectory, TrajectoryError, Waypoint, joint_trajectory};
pub use workspace::{Workspace, WorkspaceViolation};
