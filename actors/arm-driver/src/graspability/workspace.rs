//! The S0 workspace envelope of the Cyton Veta: where the grasp point, the fingers and the arm's
//! links may go (science §2.5 reach for grasp midpoints, the table top at z = 0).

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};
use temper_kinematics::cyton::{self, Joints};
use temper_protocol::s0_world::GRIPPER;

/// Limits every S0 pose is checked against, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Workspace {
    /// science §2.5: the grasp point's largest distance from the base origin.
    pub max_grasp_reach_m: f64,
    /// \[I\] The lowest any finger may come above the table.
    pub table_clearance_m: f64,
    /// \[I\] The lowest the elbow and the wrist centre may come above the table.
    pub link_clearance_m: f64,
    /// The widest pair the fingers open around (`s0_world::GRIPPER`'s aperture).
    pub max_pair_width_m: f64,
}

impl Default for Workspace {
    fn default() -> Self {
        Self {
            max_grasp_reach_m: 0.45,
            table_clearance_m: 0.005,
            link_clearance_m: 0.01,
            max_pair_width_m: GRIPPER.max_aperture_m,
        }
    }
}

/// A limit of the [`Workspace`] that a pose breaks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorkspaceViolation {
    /// The grasp point is too far from the base.
    #[error(
        "the grasp point is {distance_m:.3} m from the base, beyond the {limit_m:.3} m grasp reach"
    )]
    GraspBeyondReach {
        /// Its distance from the base origin, m.
        distance_m: f64,
        /// [`Workspace::max_grasp_reach_m`].
        limit_m: f64,
    },
    /// The pair is wider than the fingers open.
    #[error("the pair is {width_m:.3} m wide, wider than the {limit_m:.3} m the fingers open")]
    PairTooWide {
        /// ‖p1 − p2‖, m.
        width_m: f64,
        /// [`Workspace::max_pair_width_m`].
        limit_m: f64,
    },
    /// A finger would come too close to (or into) the table.
    #[error("a finger reaches down to z = {z_m:.3} m, below the table clearance {limit_m:.3} m")]
    FingerBelowTable {
        /// The lowest finger point, m.
        z_m: f64,
        /// [`Workspace::table_clearance_m`].
        limit_m: f64,
    },
    /// The elbow or the wrist centre would come too close to the table.
    #[error("the {point} is at z = {z_m:.3} m, below the link clearance {limit_m:.3} m")]
    LinkBelowTable {
        /// "elbow" or "wrist centre".
        point: &'static str,
        /// Its height, m.
        z_m: f64,
        /// [`Workspace::link_clearance_m`].
        limit_m: f64,
    },
}

/// The lowest point of the two open fingers at `tool` (science §5.3 gripper, `s0_world::GRIPPER`):
/// each finger is a box from the fingertip (the tool point's plane) back along −z by its
/// length, centred half an aperture plus half its thickness either side along x.
pub fn lowest_finger_z(tool: &Isometry3<f64>) -> f64 {
    let r = tool.rotation;
    let (x, y, z) = (r * Vector3::x(), r * Vector3::y(), r * Vector3::z());
    let half = [
        GRIPPER.finger_thickness_m / 2.0,
        GRIPPER.finger_width_m / 2.0,
        GRIPPER.finger_length_m / 2.0,
    ];
    let spread = (GRIPPER.max_aperture_m + GRIPPER.finger_thickness_m) / 2.0;
    let extent = half[0] * x.z.abs() + half[1] * y.z.abs() + half[2] * z.z.abs();
    [spread, -spread]
        .iter()
        .map(|s| {
            let centre = tool.translation.vector + x * *s - z * half[2];
            centre.z - extent
        })
        .fold(f64::INFINITY, f64::min)
}

impl Workspace {
    /// Checks a grasp: the grasp point within reach and the pair no wider than the fingers open.
    pub fn check_grasp(
        &self,
        grasp_point: &Point3<f64>,
        width_m: f64,
    ) -> Result<(), WorkspaceViolation> {
        let distance_m = grasp_point.coords.norm();
        if distance_m > self.max_grasp_reach_m {
            return Err(WorkspaceViolation::GraspBeyondReach {
                distance_m,
                limit_m: self.max_grasp_reach_m,
            });
        }
        if width_m > self.max_pair_width_m {
            return Err(WorkspaceViolation::PairTooWide {
                width_m,
                limit_m: self.max_pair_width_m,
            });
        }
        Ok(())
    }

    /// Checks the arm at `q` with the tool at `tool` (= `cyton::fk(q)`): fingers and links
    /// above the table.
    pub fn check_arm(&self, q: &Joints, tool: &Isometry3<f64>) -> Result<(), WorkspaceViolation> {
        let z_m = lowest_finger_z(tool);
        if z_m.is_nan() || z_m < self.table_clearance_m {
            return Err(WorkspaceViolation::FingerBelowTable {
                z_m,
                limit_m: self.table_clearance_m,
            });
        }
        let p = cyton::arm_points(q);
        for (point, at) in [("elbow", p.elbow), ("wrist centre", p.wrist)] {
            if at.z.is_nan() || at.z < self.link_clearance_m {
                return Err(WorkspaceViolation::LinkBelowTable {
                    point,
                    z_m: at.z,
                    limit_m: self.link_clearance_m,
                });
            }
        }
        Ok(())
    }

    /// Why this workspace cannot be used (a limit not finite or negative), if so.
    pub fn problem(&self) -> Option<String> {
        [
            ("max_grasp_reach_m", self.max_grasp_reach_m),
            ("table_clearance_m", self.table_clearance_m),
            ("link_clearance_m", self.link_clearance_m),
            ("max_pair_width_m", self.max_pair_width_m),
        ]
        .iter()
        .find(|(_, v)| !(v.is_finite() && *v >= 0.0))
        .map(|(name, v)| format!("`workspace.{name}` = {v} must be a finite number ≥ 0"))
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use nalgebra::{Translation3, UnitQuaternion};

    use super::*;

    #[test]
    fn finger_extent_depends_on_the_hand_orientation() {
        // Pointing down: the fingertips are the lowest points, at the tool point.
        let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
        let t = Isometry3::from_parts(Translation3::new(0.3, 0.0, 0.02), down);
        assert!((lowest_finger_z(&t) - 0.02).abs() < 1e-12);
        // Horizontal (tool z along +y, x along +x): the pads hang half their width below.
        let side = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -PI / 2.0);
        let t = Isometry3::from_parts(Translation3::new(0.3, 0.0, 0.02), side);
        assert!((lowest_finger_z(&t) - (0.02 - GRIPPER.finger_width_m / 2.0)).abs() < 1e-12);
    }

    #[test]
    fn each_limit_is_named() {
        let w = Workspace::default();
        let e = w
            .check_grasp(&Point3::new(0.46, 0.0, 0.03), 0.04)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "the grasp point is 0.461 m from the base, beyond the 0.450 m grasp reach"
        );
        let e = w
            .check_grasp(&Point3::new(0.3, 0.0, 0.03), 0.08)
            .unwrap_err();
        assert!(matches!(e, WorkspaceViolation::PairTooWide { .. }), "{e}");
        assert_eq!(w.check_grasp(&Point3::new(0.3, 0.0, 0.03), 0.05), Ok(()));
        // Tool straight down 2 mm above the table: the fingertips break the 5 mm clearance.
        let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
        let t = Isometry3::from_parts(Translation3::new(0.3, 0.0, 0.002), down);
        let q = cyton::READY;
        assert!(
            w.check_arm(&q, &t)
                .unwrap_err()
                .to_string()
                .starts_with("a finger reaches down to z = 0.002 m")
        );
        // The zero pose stands up: nothing near the table.
        let q0 = [0.0; 7];
        assert_eq!(w.check_arm(&q0, &cyton::fk(&q0)), Ok(()));
        // Shoulder pitched forward, the forearm folded down below the table top, the hand
        // turned back up so that the fingers stay above it: the wrist centre is refused.
        let low = [0.0, 1.5, 0.0, -0.876, 0.0, 2.376, 0.0];
        let e = w.check_arm(&low, &cyton::fk(&low)).unwrap_err();
        assert!(
            matches!(
                e,
                WorkspaceViolation::LinkBelowTable {
                    point: "wrist centre",
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn an_unusable_workspace_is_named() {
        let w = Workspace {
            link_clearance_m: f64::NAN,
            ..Workspace::default()
        };
        assert!(w.problem().unwrap().contains("link_clearance_m"));
        assert_eq!(Workspace::default().problem(), None);
    }
}
