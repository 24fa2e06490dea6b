//! The Robai Cyton Veta arm of S0 (science §5.1, §5.2): joints and limits (`limits.rs`), forward
//! kinematics and the Jacobian (`chain.rs`), damped-least-squares inverse kinematics (`ik.rs`),
//! and the servo counts its joints can stand at ([`JointGrid`]). Shared by the simulator,
//! grasp planning and the arm driver, so every one of them moves the same arm.
//!
//! Frames: the world frame of `temper_protocol::s0_world` (table top z = 0, z up), the arm's
//! base at its origin. The **tool frame** sits at the midpoint between the fingertips; its z
//! axis is the approach direction (out of the palm), its x axis the fingers' closing line.
//!
//! \[I\] The kinematic chain (Robai publishes no link lengths for the Veta): at the zero pose
//! the arm stands straight up. Joint `i` turns about its local axis [`JOINT_AXES`]`[i]` after
//! the offset along local z in [`JOINT_OFFSETS_M`]; the roll joints lie on the link they turn,
//! and wrist roll, pitch and yaw meet in one point (a spherical wrist, roll–pitch–roll: yaw
//! turns the hand about its approach axis). Upper arm + forearm + hand = 0.20 + 0.20 + 0.08 =
//! 0.48 m = the Veta's reach (science §5.2), measured from the shoulder.
//!
//! A consequence of these lengths and science §5.1's limits: top-down grasps over
//! `s0_world::PRESENT_AT` are reachable for every pair orientation, but a horizontal approach
//! pointing straight away from the base is not at that distance: the wrist would have to fold
//! into the shoulder past elbow_pitch's −2 rad ([`IkError::TooClose`]).

mod chain;
mod ik;
mod joint_grid;
mod limits;

pub use chain::{
    ArmPoints, BASE_HEIGHT_M, FOREARM_M, HAND_M, JOINT_AXES, JOINT_OFFSETS_M, REACH_M, UPPER_ARM_M,
    arm_points, fk, jacobian, shoulder,
};
pub use ik::{IK_POSTURES, IkError, IkOptions, READY, ik, ik_starts, pose_error, reachable};
pub use joint_grid::JointGrid;
pub use limits::{
    COUNTS_PER_RAD, GRIPPER_CLOSED_RAD, GRIPPER_LIMITS, GRIPPER_OPEN_RAD, GRIPPER_SERVO_ID,
    JOINT_COUNT, JOINT_LIMITS, JOINT_NAMES, Joints, TOOL_SPEED_M_S, clamp, gripper_counts,
    gripper_rad, within_limits,
};
