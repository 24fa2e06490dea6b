//! S0, graspability: the Robai Cyton Veta's trial motions. A grasp pair and an action
//! (approach ω, slide |R_v|; science §3.1) become a checked [`Plan`] of pre-grasp, grasp, lift,
//! retreat and home ([`plan_grasp`]), each step solved by IK and checked against the
//! [`Workspace`], timed within the joint and tool speeds ([`joint_trajectory`]), and served as
//! S0's trial steps by the [`S0Driver`] on a [`ToolBackend`]: the simulator's tool link
//! ([`SimTool`]) or the joint servos on a Dynamixel bus ([`DynamixelJoints`]).

pub mod approach;
pub mod backend;
pub mod driver;
pub mod dynamixel;
pub mod grasp_plan;
pub mod motion;
pub mod motion_error;
pub mod segment;
pub mod sim;
pub mod trajectory;
pub mod workspace;

pub use approach::{Approach, GraspAction, PairError, PairGoal};
pub use backend::{ToolBackend, ToolMove, ToolState, approach_wire};
pub use driver::{S0Driver, S0Refusal};
pub use dynamixel::{ArmDynamixel, DynamixelJoints};
pub use grasp_plan::{Plan, plan_grasp, plan_home};
pub use motion::{MotionConfig, MotionConfigError};
pub use motion_error::{Goal, MotionError};
pub use segment::PlanStep;
pub use sim::SimTool;
pub use trajectory::{SpeedLimits, Trajectory, TrajectoryError, Waypoint, joint_trajectory};
pub use workspace::{Workspace, WorkspaceViolation};
