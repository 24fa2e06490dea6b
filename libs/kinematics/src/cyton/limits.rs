//! The Cyton Veta's joints and their limits (science §5.1): names, servo ids, the practical joint
//! limits and top tool speed, and the gripper servo's limits and position counts.

/// Joints of the arm (the gripper is servo 7, not part of the chain).
pub const JOINT_COUNT: usize = 7;

/// A joint configuration, rad, in [`JOINT_NAMES`] order.
pub type Joints = [f64; JOINT_COUNT];

/// science §5.1: joint names; the index is the Dynamixel servo id.
pub const JOINT_NAMES: [&str; JOINT_COUNT] = [
    "shoulder_roll",
    "shoulder_pitch",
    "elbow_roll",
    "elbow_pitch",
    "wrist_roll",
    "wrist_pitch",
    "wrist_yaw",
];

/// science §5.3: the gripper's servo id.
pub const GRIPPER_SERVO_ID: u8 = 7;

/// science §5.1: practical joint limits `[min, max]`, rad.
pub const JOINT_LIMITS: [[f64; 2]; JOINT_COUNT] = [
    [-2.7, 2.7],
    [-1.5, 1.5],
    [-2.6, 2.6],
    [-2.0, 1.5],
    [-2.6, 2.6],
    [-2.0, 1.8],
    [-1.7, 1.8],
];

/// science §5.3: the gripper servo's limits `[min, max]`, rad.
pub const GRIPPER_LIMITS: [f64; 2] = [-1.0, 1.0];

/// \[I\] The gripper's open command (fingers at the full aperture), rad.
pub const GRIPPER_OPEN_RAD: f64 = GRIPPER_LIMITS[1];

/// \[I\] The gripper's close command (fingers together when nothing is between them), rad.
pub const GRIPPER_CLOSED_RAD: f64 = GRIPPER_LIMITS[0];

/// \[I\] Dynamixel position counts per radian (AX/MX series: 1024 counts over 300°).
pub const COUNTS_PER_RAD: f64 = 1023.0 / (300.0 * core::f64::consts::PI / 180.0);

/// The servo's goal count for `rad` (512 at 0 rad), clamped to the gripper's limits.
pub fn gripper_counts(rad: f64) -> u16 {
    let rad = rad.clamp(GRIPPER_LIMITS[0], GRIPPER_LIMITS[1]);
    (512.0 + rad * COUNTS_PER_RAD).round() as u16
}

/// The angle of a gripper servo position count, rad.
pub fn gripper_rad(counts: u16) -> f64 {
    (f64::from(counts) - 512.0) / COUNTS_PER_RAD
}

/// science §5.1: the Veta's top tool speed, m/s.
pub const TOOL_SPEED_M_S: f64 = 0.4;

/// Whether every joint of `q` is finite and within [`JOINT_LIMITS`].
pub fn within_limits(q: &Joints) -> bool {
    q.iter()
        .zip(JOINT_LIMITS)
        .all(|(v, [lo, hi])| (lo..=hi).contains(v))
}

/// `q` with every joint clamped into [`JOINT_LIMITS`].
pub fn clamp(q: &Joints) -> Joints {
    std::array::from_fn(|i| q[i].clamp(JOINT_LIMITS[i][0], JOINT_LIMITS[i][1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gripper_counts_map_the_limits_and_round_trip() {
        assert_eq!(gripper_counts(0.0), 512);
        assert_eq!(gripper_counts(GRIPPER_OPEN_RAD), 707);
        assert_eq!(gripper_counts(GRIPPER_CLOSED_RAD), 317);
        assert_eq!(gripper_counts(5.0), gripper_counts(GRIPPER_OPEN_RAD));
        assert!((gripper_rad(gripper_counts(0.5)) - 0.5).abs() < 0.5 / COUNTS_PER_RAD);
    }

    #[test]
    fn limits_hold_finite_joints_and_clamp_into_them() {
        assert!(within_limits(&[0.0; JOINT_COUNT]));
        assert!(!within_limits(&[0.0, 1.6, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert!(!within_limits(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert_eq!(clamp(&[9.0; JOINT_COUNT])[3], 1.5);
        assert!(within_limits(&clamp(&[-9.0; JOINT_COUNT])));
    }
}
