//! S0 grasp geometry: a grasp pair and an action (science §3.1: approach ω, slide |R_v|) → the
//! tool poses of one trial, before any kinematics or workspace check.

use std::f64::consts::PI;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

pub use temper_protocol::grasp::{Approach, GraspAction, approach_direction, tool_rotation};

/// A grasp pair as the arm needs it (science §2.1): two edge points in the world frame and the
/// pair's orientation φ in the xy plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairGoal {
    /// First point, world frame, m.
    pub p1: Point3<f64>,
    /// Second point, world frame, m.
    pub p2: Point3<f64>,
    /// φ = atan2(p2_y − p1_y, p2_x − p1_x) wrapped to [0, π), rad (science §2.4).
    pub phi: f64,
}

/// Why a grasp pair or action cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PairError {
    /// A coordinate or φ is NaN or infinite.
    #[error("the grasp pair has a non-finite coordinate or orientation")]
    NonFinite,
    /// p1 and p2 (seen from above) coincide, so they define no closing line.
    #[error("p1 and p2 are {horizontal_m:.4} m apart in the xy plane: no closing line")]
    Degenerate {
        /// Their distance in the xy plane, m.
        horizontal_m: f64,
    },
    /// φ disagrees with the direction from p1 to p2.
    #[error(
        "φ = {phi_deg:.2}° disagrees with the p1→p2 direction {line_deg:.2}° by more than {tolerance_deg:.2}°"
    )]
    Orientation {
        /// The given φ, degrees.
        phi_deg: f64,
        /// atan2 of p2 − p1, degrees.
        line_deg: f64,
        /// The accepted difference (modulo 180°), degrees.
        tolerance_deg: f64,
    },
}

/// Shortest distance between two line directions (angles modulo π), rad, in [0, π/2].
fn line_angle_between(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(PI);
    d.min(PI - d)
}

impl PairGoal {
    /// The pair's midpoint.
    pub fn midpoint(&self) -> Point3<f64> {
        nalgebra::center(&self.p1, &self.p2)
    }

    /// ‖p1 − p2‖, m.
    pub fn width(&self) -> f64 {
        (self.p2 - self.p1).norm()
    }

    /// The unit closing line in the xy plane, p1 → p2, after checking that the pair is finite,
    /// not degenerate and agrees with φ within `tolerance_rad`.
    pub fn closing_line(&self, tolerance_rad: f64) -> Result<Vector3<f64>, PairError> {
        let finite =
            self.p1.iter().chain(self.p2.iter()).all(|v| v.is_finite()) && self.phi.is_finite();
        if !finite {
            return Err(PairError::NonFinite);
        }
        let d = self.p2 - self.p1;
        let horizontal_m = d.x.hypot(d.y);
        if horizontal_m < 1e-4 {
            return Err(PairError::Degenerate { horizontal_m });
        }
        let line = d.y.atan2(d.x);
        if line_angle_between(line, self.phi) > tolerance_rad {
            return Err(PairError::Orientation {
                phi_deg: self.phi.to_degrees(),
                line_deg: line.to_degrees(),
                tolerance_deg: tolerance_rad.to_degrees(),
            });
        }
        Ok(Vector3::new(d.x, d.y, 0.0) / horizontal_m)
    }
}

/// The tool poses of one trial, world frame (science §3.1 actions; DESIGN.md arm goals).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspPoses {
    /// Back from the grasp along the approach by the clearance, fingers open.
    pub pre_grasp: Isometry3<f64>,
    /// The closing line through p1–p2, centred on the midpoint moved by the slide.
    pub grasp: Isometry3<f64>,
    /// The grasp raised by the lift height.
    pub lift: Isometry3<f64>,
    /// The lift backed off along the approach by the retreat distance.
    pub retreat: Isometry3<f64>,
}

/// Distances that shape the poses, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseDistances {
    /// Pre-grasp clearance back along the approach.
    pub clearance_m: f64,
    /// Lift height along world +z.
    pub lift_m: f64,
    /// Retreat back along the approach, from the lift.
    pub retreat_m: f64,
    /// How far below the pair the closing line runs, m (see [`grasp_point`]).
    pub depth_m: f64,
    /// The lowest the depth may bring the closing line, m above the table.
    pub min_height_m: f64,
}

/// Where the closing line of `pair` runs for `action`: the midpoint, slid along world x by
/// |R_v| (science §3.1; \[I\] in the +x direction), and \[I\] `depth_m` lower: a pair lies on the
/// object's outline that perception saw (for the cube, its top edge), and fingers closing
/// exactly there would pinch the rim; they hold the faces below it, never below `min_height_m`.
pub fn grasp_point(pair: &PairGoal, action: &GraspAction, d: &PoseDistances) -> Point3<f64> {
    let mut p = pair.midpoint() + Vector3::x() * (f64::from(action.slide_cm()) / 100.0);
    p.z = (p.z - d.depth_m).max(p.z.min(d.min_height_m));
    p
}

/// The tool orientation with z along `approach` and x along `closing` (both unit, orthogonal).
/// The hand orientations a plan may use for one action: the closing line either way round
/// (a parallel gripper is symmetric under a half-turn about its approach axis).
pub fn hand_rotations(approach: &Vector3<f64>, closing: &Vector3<f64>) -> [UnitQuaternion<f64>; 2] {
    [
        tool_rotation(approach, closing),
        tool_rotation(approach, &-*closing),
    ]
}

/// The trial's tool poses for `pair` and `action` with the hand turned `rotation` (one of
/// [`hand_rotations`]); `closing` is [`PairGoal::closing_line`].
pub fn grasp_poses(
    pair: &PairGoal,
    action: &GraspAction,
    rotation: &UnitQuaternion<f64>,
    d: &PoseDistances,
) -> GraspPoses {
    let a = rotation * Vector3::z();
    let grasp = grasp_point(pair, action, d);
    let lift = grasp + Vector3::z() * d.lift_m;
    let at = |p: Point3<f64>| Isometry3::from_parts(Translation3::from(p.coords), *rotation);
    GraspPoses {
        pre_grasp: at(grasp - a * d.clearance_m),
        grasp: at(grasp),
        lift: at(lift),
        retreat: at(lift - a * d.retreat_m),
    }
}

/// φ wrapped to [0, π), as science §2.4 defines it for a pair p1 → p2.
pub fn pair_orientation(p1: &Point3<f64>, p2: &Point3<f64>) -> f64 {
    let phi = (p2.y - p1.y).atan2(p2.x - p1.x).rem_euclid(PI);
    if phi >= PI { 0.0 } else { phi }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use super::*;

    const DIST: PoseDistances = PoseDistances {
        clearance_m: 0.06,
        lift_m: 0.08,
        retreat_m: 0.06,
        depth_m: 0.0,
        min_height_m: 0.01,
    };

    fn pair(p1: [f64; 3], p2: [f64; 3]) -> PairGoal {
        let (p1, p2) = (Point3::from(p1), Point3::from(p2));
        PairGoal {
            p1,
            p2,
            phi: pair_orientation(&p1, &p2),
        }
    }

    fn close(a: Vector3<f64>, b: Vector3<f64>) -> bool {
        (a - b).norm() < 1e-12
    }

    #[test]
    fn the_closing_line_runs_the_depth_below_the_pair_but_not_below_its_floor() {
        let d = PoseDistances {
            depth_m: 0.015,
            ..DIST
        };
        let action = GraspAction::new(1, Approach::TopDown).unwrap();
        let high = pair([0.28, 0.0, 0.05], [0.32, 0.0, 0.05]);
        let g = grasp_point(&high, &action, &d);
        assert!((g - Point3::new(0.31, 0.0, 0.035)).norm() < 1e-12, "{g}");
        let low = pair([0.28, 0.0, 0.02], [0.32, 0.0, 0.02]);
        assert!((grasp_point(&low, &action, &d).z - 0.01).abs() < 1e-12);
        let lowest = pair([0.28, 0.0, 0.005], [0.32, 0.0, 0.005]);
        assert!((grasp_point(&lowest, &action, &d).z - 0.005).abs() < 1e-12);
    }

    #[test]
    fn top_down_poses_stack_above_the_slid_midpoint() {
        let p = pair([0.28, -0.01, 0.03], [0.32, 0.01, 0.03]);
        let closing = p.closing_line(1f64.to_radians()).unwrap();
        let a = approach_direction(
            Approach::TopDown,
            &closing,
            &p.midpoint(),
            &Point3::origin(),
        );
        let [r, flipped] = hand_rotations(&a, &closing);
        let action = GraspAction::new(2, Approach::TopDown).unwrap();
        let g = grasp_poses(&p, &action, &r, &DIST);
        assert!(close(
            g.grasp.translation.vector,
            Vector3::new(0.32, 0.0, 0.03)
        ));
        assert!(close(
            g.pre_grasp.translation.vector,
            Vector3::new(0.32, 0.0, 0.09)
        ));
        assert!(close(
            g.lift.translation.vector,
            Vector3::new(0.32, 0.0, 0.11)
        ));
        assert!(close(
            g.retreat.translation.vector,
            Vector3::new(0.32, 0.0, 0.17)
        ));
        // Tool z points down, tool x along p1 → p2.
        assert!(close(r * Vector3::z(), -Vector3::z()));
        assert!(close(r * Vector3::x(), closing));
        assert!(close(flipped * Vector3::x(), -closing));
        assert!(close(flipped * Vector3::z(), -Vector3::z()));
    }

    #[test]
    fn side_approach_is_horizontal_perpendicular_and_outward() {
        // A pair along x in front of the base: approach along ±y, the outward one is +y at y ≥ 0.
        let p = pair([0.28, 0.0, 0.025], [0.32, 0.0, 0.025]);
        let closing = p.closing_line(1f64.to_radians()).unwrap();
        let a = approach_direction(Approach::Side, &closing, &p.midpoint(), &Point3::origin());
        assert!(close(a, Vector3::y()));
        let g = grasp_poses(
            &p,
            &GraspAction::new(0, Approach::Side).unwrap(),
            &hand_rotations(&a, &closing)[0],
            &DIST,
        );
        assert!(close(
            g.pre_grasp.translation.vector,
            Vector3::new(0.30, -0.06, 0.025)
        ));
        assert!(close(
            g.retreat.translation.vector,
            Vector3::new(0.30, -0.06, 0.105)
        ));
        // A pair along y: the approach is along +x, away from the base.
        let p = pair([0.30, 0.02, 0.025], [0.30, -0.02, 0.025]);
        let closing = p.closing_line(1f64.to_radians()).unwrap();
        assert!(close(
            approach_direction(Approach::Side, &closing, &p.midpoint(), &Point3::origin()),
            Vector3::x()
        ));
    }

    #[test]
    fn bad_pairs_are_named() {
        let tol = 1f64.to_radians();
        let mut p = pair([0.28, 0.0, 0.03], [0.32, 0.0, 0.03]);
        p.phi = 0.1;
        let e = p.closing_line(tol).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("φ = 5.73° disagrees with the p1→p2 direction 0.00°"),
            "{e}"
        );
        // φ is a line direction: π away is the same line.
        p.phi = PI - 0.001;
        assert!(p.closing_line(tol).is_ok());
        p.p2 = Point3::new(0.28, 0.0, 0.05);
        assert!(matches!(
            p.closing_line(tol),
            Err(PairError::Degenerate { .. })
        ));
        p.p1.x = f64::NAN;
        assert_eq!(p.closing_line(tol), Err(PairError::NonFinite));
        assert_eq!(
            pair_orientation(&Point3::origin(), &Point3::new(0.0, -1.0, 0.0)),
            FRAC_PI_2
        );
    }
}
