//! The Cyton's joint servos 0–6 on the emulated bus (science §5.1: one 1 Mbps bus, ids 0–7 in the
//! order shoulder_roll … wrist_yaw, gripper): a goal write of joint counts is one motion of the
//! arm, through the same [`move_arm`] the tool link's commands take, and a joint's present
//! position is its count.
//!
//! - **Counts.** \[I\] `count = zero_count + rad · counts_per_rad` (defaults 2048 and 4096 / 2π:
//!   MX series, 0 rad mid-range), the arm driver's Dynamixel mapping (`ArmDynamixel`); the
//!   two must agree, so both are configured with the same numbers.
//! - **Tool.** The forward kinematics of the joints (`cyton::fk`) after the write: the joints
//!   a write names go to their goals, the others (and a stuck servo, which the device leaves
//!   out) stay.
//! - **Approach.** A joint write names no trial step, so \[I\] the approach ω the next close
//!   resolves with is read from the tool itself: its approach axis (tool z) more than 45°
//!   below the horizontal is top-down, else side. A planned Reach ends at its approach's
//!   orientation (top-down straight down, side horizontal), so the close that follows sees
//!   the ω the tool link's Reach would have named.
//! - **Time.** \[I\] Every joint moves at `joint_speed_rad_s`: a write takes the largest joint
//!   travel over it (the servos start together and each stops at its goal).

use std::f64::consts::FRAC_1_SQRT_2;
use std::path::PathBuf;

use nalgebra::{Isometry3, Vector3};
use serde::{Deserialize, Serialize};
use temper_kinematics::cyton::{self, JOINT_COUNT, JointGrid};
use temper_servo_bus::{MAX_GOAL, Present};

use temper_sim_world::coin::{Motion, World};
use temper_sim_world::graspability::{Approach, RigState};

use super::link::{ArmMove, move_arm};

/// The joint servos of the emulated Cyton bus (`servo_bus.cyton_arm`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CytonArmBus {
    /// A file the simulator writes the arm driver's `/dev/pts/N` path into: a port of its own
    /// onto the Cyton bus (a pty has one opener; the gripper driver has `cyton_pty_link`).
    pub pty_link: Option<PathBuf>,
    /// \[I\] The count at 0 rad (the arm driver's `dynamixel.zero_count`).
    pub zero_count: u16,
    /// \[I\] Counts per radian (the arm driver's `dynamixel.counts_per_rad`).
    pub counts_per_rad: f64,
    /// \[I\] How fast each joint servo turns, rad/s.
    pub joint_speed_rad_s: f64,
}

impl Default for CytonArmBus {
    fn default() -> Self {
        Self {
            pty_link: None,
            zero_count: JointGrid::default().zero_count,
            counts_per_rad: JointGrid::default().counts_per_rad,
            joint_speed_rad_s: 1.0,
        }
    }
}

/// Numbers that cannot serve the arm.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CytonArmError {
    /// A joint speed that is not positive.
    #[error("`joint_speed_rad_s` {0} must be positive")]
    JointSpeed(f64),
    /// A count ↔ angle mapping that does not hold the joints' limits (the kinematics' reason).
    #[error("{0}")]
    Grid(String),
}

/// The servo ids of the joints, science §5.1 order (the gripper's, 7, follows them).
pub fn joint_ids() -> std::ops::Range<u8> {
    0..JOINT_COUNT as u8
}

impl CytonArmBus {
    /// The count ↔ angle mapping (the arm driver's, from the same numbers).
    pub fn grid(&self) -> JointGrid {
        JointGrid {
            zero_count: self.zero_count,
            counts_per_rad: self.counts_per_rad,
        }
    }

    /// Checks these numbers once, at load.
    pub fn validate(&self) -> Result<(), CytonArmError> {
        if !(self.joint_speed_rad_s.is_finite() && self.joint_speed_rad_s > 0.0) {
            return Err(CytonArmError::JointSpeed(self.joint_speed_rad_s));
        }
        self.grid()
            .problem()
            .map_or(Ok(()), |p| Err(CytonArmError::Grid(p)))
    }

    /// The count of `rad`, if one holds it.
    pub fn count(&self, rad: f64) -> Option<u16> {
        self.grid().count(rad)
    }

    /// The angle of `count`, rad.
    pub fn rad(&self, count: u16) -> f64 {
        self.grid().rad(count)
    }

    /// The joints `goals` (servo id, count) moved to: one motion of the arm (module doc).
    /// Ids that are not joints are left out; the caller routes them.
    pub fn written(&self, world: &mut World, rig: &mut RigState, goals: &[(u8, u16)]) -> Motion {
        let from = rig.joints();
        let mut q = from;
        for &(id, count) in goals {
            if let Some(j) = q.get_mut(usize::from(id)) {
                *j = self.rad(count);
            }
        }
        let travel = q
            .iter()
            .zip(&from)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let tool = cyton::fk(&q);
        let m = ArmMove {
            tool,
            joints: q,
            reach: Some(approach_of(&tool)),
            duration_s: travel / self.joint_speed_rad_s,
        };
        move_arm(world, rig, &m)
    }

    /// What joint servo `id` reports: its count (clamped to the servo's range), no load.
    pub fn present(&self, rig: &RigState, id: u8) -> Option<Present> {
        let rad = *rig.joints().get(usize::from(id))?;
        // The joints are finite (the tool link refuses others) and within limits that fit.
        Some(Present {
            position: self.grid().nearest(rad).clamp(0.0, f64::from(MAX_GOAL)) as u16,
            load: 0,
            error: 0,
        })
    }
}

/// \[I\] The approach ω a tool pose stands for: its approach axis (tool z) more than 45° below
/// the horizontal is top-down, else side.
pub fn approach_of(tool: &Isometry3<f64>) -> Approach {
    if (tool.rotation * Vector3::z()).z < -FRAC_1_SQRT_2 {
        Approach::TopDown
    } else {
        Approach::Side
    }
}

/// Whether `id` is one of the joints.
pub fn is_joint(id: u8) -> bool {
    usize::from(id) < JOINT_COUNT
}

#[cfg(test)]
mod tests;
