//! S0 grasp geometry: a grasp pair and an action (SPEC §3: approach ω, slide |R_v|) → the
//! tool poses of one trial, before any kinematics or workspace check.

use std::f64::consts::PI;
use std::fmt;

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// SPEC §3: the approach direction ω of an S0 action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Approach {
    /// From above: the tool's z axis points down.
    TopDown,
    /// Horizontal, perpendicular to the pair axis, from the side facing away from the base.
    Side,
}

impl fmt::Display for Approach {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Approach::TopDown => "top-down",
            Approach::Side => "side",
        })
    }
}

/// SPEC §3: the slides |R_v| an action may ask for, cm.
pub const SLIDES_CM: [u8; 3] = [0, 1, 2];

/// SPEC §3: one S0 action, A = [|R_v|, ω].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspAction {
    /// ω.
    pub approach: Approach,
    /// |R_v|, cm, one of [`SLIDES_CM`]; \[I\] the grasp point moves by it along world +x.
    pub slide_cm: u8,
}

/// A grasp pair as the arm needs it (SPEC §2): two edge points in the world frame and the
/// pair's orientation φ in the xy plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairGoal {
    /// First point, world frame, m.
    pub p1: Point3<f64>,
    /// Second point, world frame, m.
    pub p2: Point3<f64>,
    /// φ = atan2(p2_y − p1_y, p2_x − p1_x) wrapped to [0, π), rad (SPEC §2).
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
    /// The slide is none of [`SLIDES_CM`].
    #[error("slide |R_v| = {0} cm is not one of 0, 1, 2 cm")]
    Slide(u8),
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

/// The tool poses of one trial, world frame (SPEC §3 actions; DESIGN.md arm goals).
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
}

/// The tool orientation with z along `approach` and x along `closing` (both unit, orthogonal).
fn tool_rotation(approach: Vector3<f64>, closing: Vector3<f64>) -> UnitQuaternion<f64> {
    let y = approach.cross(&closing);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(
        &[closing, y, approach],
    )))
}

/// The approach direction (the tool's z axis) of `approach` for a pair with closing line
/// `closing` at grasp point `at`. \[I\] A side approach comes from the side facing away from
/// the base (its horizontal component along `at` is ≥ 0), so the arm reaches past nothing.
pub fn approach_direction(
    approach: Approach,
    closing: &Vector3<f64>,
    at: &Point3<f64>,
) -> Vector3<f64> {
    match approach {
        Approach::TopDown => -Vector3::z(),
        Approach::Side => {
            let n = Vector3::new(-closing.y, closing.x, 0.0);
            if n.x * at.x + n.y * at.y >= 0.0 {
                n
            } else {
                -n
            }
        }
    }
}

/// The hand orientations a plan may use for one action: the closing line either way round
/// (a parallel gripper is symmetric under a half-turn about its approach axis).
pub fn hand_rotations(approach: &Vector3<f64>, closing: &Vector3<f64>) -> [UnitQuaternion<f64>; 2] {
    [
        tool_rotation(*approach, *closing),
        tool_rotation(*approach, -*closing),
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
    // SPEC §3: R_v slides the grasp along world x; [I] in the +x direction.
    let grasp = pair.midpoint() + Vector3::x() * (f64::from(action.slide_cm) / 100.0);
    let lift = grasp + Vector3::z() * d.lift_m;
    let at = |p: Point3<f64>| Isometry3::from_parts(Translation3::from(p.coords), *rotation);
    GraspPoses {
        pre_grasp: at(grasp - a * d.clearance_m),
        grasp: at(grasp),
        lift: at(lift),
        retreat: at(lift - a * d.retreat_m),
    }
}

/// φ wrapped to [0, π), as SPEC §2 defines it for a pair p1 → p2.
pub fn pair_orientation(p1: &Point3<f64>, p2: &Point3<f64>) -> f64 {
    let phi = (p2.y - p1.y).atan2(p2.x - p1.x).rem_euclid(PI);
    if phi >= PI { 0.0 } else { phi }
}

/// Checks `action.slide_cm` against [`SLIDES_CM`].
pub fn check_slide(action: &GraspAction) -> Result<(), PairError> {
    if SLIDES_CM.contains(&action.slide_cm) {
        Ok(())
    } else {
        Err(PairError::Slide(action.slide_cm))
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use super::*;

    const DIST: PoseDistances = PoseDistances {
        clearance_m: 0.06,
        lift_m: 0.08,
        retreat_m: 0.06,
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
    fn top_down_poses_stack_above_the_slid_midpoint() {
        let p = pair([0.28, -0.01, 0.03], [0.32, 0.01, 0.03]);
        let closing = p.closing_line(1f64.to_radians()).unwrap();
        let a = approach_direction(Approach::TopDown, &closing, &p.midpoint());
        let [r, flipped] = hand_rotations(&a, &closing);
        let action = GraspAction {
            approach: Approach::TopDown,
            slide_cm: 2,
        };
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
        let a = approach_direction(Approach::Side, &closing, &p.midpoint());
        assert!(close(a, Vector3::y()));
        let g = grasp_poses(
            &p,
            &GraspAction {
                approach: Approach::Side,
                slide_cm: 0,
            },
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
            approach_direction(Approach::Side, &closing, &p.midpoint()),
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
        let e = check_slide(&GraspAction {
            approach: Approach::Side,
            slide_cm: 3,
        })
        .unwrap_err();
        assert_eq!(e.to_string(), "slide |R_v| = 3 cm is not one of 0, 1, 2 cm");
        assert_eq!(
            pair_orientation(&Point3::origin(), &Point3::new(0.0, -1.0, 0.0)),
            FRAC_PI_2
        );
    }
}
