//! The Cyton Veta's kinematic chain: link lengths, joint axes and offsets, forward kinematics
//! of the tool and of the arm's checked points, and the geometric Jacobian.

use nalgebra::{Isometry3, Point3, SMatrix, Translation3, Unit, UnitQuaternion, Vector3};

use super::limits::{JOINT_COUNT, Joints};

/// \[I\] Base (table) to the shoulder pitch axis, m.
pub const BASE_HEIGHT_M: f64 = 0.12;
/// \[I\] Shoulder pitch axis to elbow pitch axis, m.
pub const UPPER_ARM_M: f64 = 0.20;
/// \[I\] Elbow pitch axis to the wrist centre, m.
pub const FOREARM_M: f64 = 0.20;
/// \[I\] Wrist centre to the tool point (between the fingertips), m.
pub const HAND_M: f64 = 0.08;
/// science §5.1: the Veta's reach, 0.48 m: the farthest tool point from the shoulder.
pub const REACH_M: f64 = UPPER_ARM_M + FOREARM_M + HAND_M;

/// Each joint's axis in its local frame: roll = z, pitch = ±y, and \[I\] wrist_yaw = z, about the
/// approach axis, so the closing line can turn to any pair orientation φ. \[I\] Signs:
/// shoulder_pitch > 0 leans the arm towards +x; elbow_pitch and wrist_pitch turn about −y, so
/// bending forward and down over the table (elbow up, hand down) takes their wider sides of the
/// asymmetric limits, [−2, 1.5] and [−2, 1.8].
pub const JOINT_AXES: [[f64; 3]; JOINT_COUNT] = [
    [0.0, 0.0, 1.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, -1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, -1.0, 0.0],
    [0.0, 0.0, 1.0],
];

/// Offset along local z from the previous joint to joint `i`, m (the hand follows the last).
pub const JOINT_OFFSETS_M: [f64; JOINT_COUNT] =
    [0.0, BASE_HEIGHT_M, 0.0, UPPER_ARM_M, 0.0, FOREARM_M, 0.0];

/// The points of the arm that safety checks look at, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmPoints {
    /// The shoulder (joints 0–2 meet here).
    pub shoulder: Point3<f64>,
    /// The elbow pitch axis.
    pub elbow: Point3<f64>,
    /// The wrist centre (joints 4–6 meet here).
    pub wrist: Point3<f64>,
    /// The tool point.
    pub tool: Point3<f64>,
}

/// The chain at one configuration: each joint's world axis and point, and the tool pose.
struct Chain {
    axes: [Vector3<f64>; JOINT_COUNT],
    points: [Point3<f64>; JOINT_COUNT],
    tool: Isometry3<f64>,
}

fn chain(q: &Joints) -> Chain {
    let mut t = Isometry3::identity();
    let mut axes = [Vector3::zeros(); JOINT_COUNT];
    let mut points = [Point3::origin(); JOINT_COUNT];
    for i in 0..JOINT_COUNT {
        t *= Translation3::new(0.0, 0.0, JOINT_OFFSETS_M[i]);
        let local = Unit::new_unchecked(Vector3::from(JOINT_AXES[i]));
        axes[i] = t.rotation * local.into_inner();
        points[i] = Point3::from(t.translation.vector);
        t *= UnitQuaternion::from_axis_angle(&local, q[i]);
    }
    Chain {
        axes,
        points,
        tool: t * Translation3::new(0.0, 0.0, HAND_M),
    }
}

/// Forward kinematics: the tool pose in the world frame.
pub fn fk(q: &Joints) -> Isometry3<f64> {
    chain(q).tool
}

/// The shoulder, elbow, wrist and tool points at `q`.
pub fn arm_points(q: &Joints) -> ArmPoints {
    let c = chain(q);
    ArmPoints {
        shoulder: c.points[1],
        elbow: c.points[3],
        wrist: c.points[5],
        tool: Point3::from(c.tool.translation.vector),
    }
}

/// The shoulder point (fixed: joints 0 and 1 meet on the base's z axis).
pub fn shoulder() -> Point3<f64> {
    Point3::new(0.0, 0.0, BASE_HEIGHT_M)
}

/// The geometric Jacobian at `q`, world frame: rows 0–2 the tool point's velocity, rows 3–5
/// the tool's angular velocity, per unit speed of each joint.
pub fn jacobian(q: &Joints) -> SMatrix<f64, 6, JOINT_COUNT> {
    let c = chain(q);
    let tip = Point3::from(c.tool.translation.vector);
    let mut j = SMatrix::<f64, 6, JOINT_COUNT>::zeros();
    for i in 0..JOINT_COUNT {
        let w = c.axes[i];
        j.fixed_view_mut::<3, 1>(0, i)
            .copy_from(&w.cross(&(tip - c.points[i])));
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&w);
    }
    j
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use super::*;

    #[test]
    fn zero_pose_stands_straight_up() {
        let t = fk(&[0.0; JOINT_COUNT]);
        // 0.12 + 0.20 + 0.20 + 0.08 = 0.60 m above the base, tool axes = world axes.
        assert!((t.translation.vector - Vector3::new(0.0, 0.0, 0.60)).norm() < 1e-12);
        assert!(t.rotation.angle() < 1e-12);
        let p = arm_points(&[0.0; JOINT_COUNT]);
        assert!((p.elbow - Point3::new(0.0, 0.0, 0.32)).norm() < 1e-12);
        assert!((p.wrist - Point3::new(0.0, 0.0, 0.52)).norm() < 1e-12);
        assert!((REACH_M - 0.48).abs() < 1e-12);
    }

    #[test]
    fn a_bent_elbow_matches_hand_computation() {
        // Upper arm up to (0, 0, 0.32), forearm + hand horizontal along +x: tool (0.28, 0, 0.32);
        // shoulder_roll +90° turns that onto +y. Tool z = world +y, tool x = world −z.
        let t = fk(&[FRAC_PI_2, 0.0, 0.0, -FRAC_PI_2, 0.0, 0.0, 0.0]);
        assert!((t.translation.vector - Vector3::new(0.0, 0.28, 0.32)).norm() < 1e-12);
        assert!((t.rotation * Vector3::z() - Vector3::y()).norm() < 1e-12);
        assert!((t.rotation * Vector3::x() + Vector3::z()).norm() < 1e-12);
        // Wrist yaw turns the hand about its approach axis: the tool point and z axis stay put.
        let t = fk(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.7]);
        assert!((t.translation.vector - Vector3::new(0.0, 0.0, 0.60)).norm() < 1e-12);
        assert!((t.rotation * Vector3::z() - Vector3::z()).norm() < 1e-12);
        assert!(
            (t.rotation * Vector3::x() - Vector3::new(0.7f64.cos(), 0.7f64.sin(), 0.0)).norm()
                < 1e-12
        );
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let q = [0.3, 0.5, -0.4, 1.1, 0.2, 0.9, -0.3];
        let j = jacobian(&q);
        let t0 = fk(&q);
        let h = 1e-7;
        for i in 0..JOINT_COUNT {
            let mut qh = q;
            qh[i] += h;
            let t1 = fk(&qh);
            let v = (t1.translation.vector - t0.translation.vector) / h;
            let w = (t1.rotation * t0.rotation.inverse()).scaled_axis() / h;
            let col = j.column(i);
            for k in 0..3 {
                assert!((col[k] - v[k]).abs() < 1e-5, "joint {i} row {k}");
                assert!((col[k + 3] - w[k]).abs() < 1e-5, "joint {i} row {}", k + 3);
            }
        }
    }
}
