//! The tool pose for a grasp pair and an approach ω (science §3.1: top-down or side), the one
//! convention shared by the feasibility filter and the arm driver (see the crate docs).

use nalgebra::{Isometry3, Point3, Translation3};

use crate::GraspPair;

pub use temper_protocol::grasp::Approach;
use temper_protocol::grasp::{approach_direction, tool_rotation};

/// The tool pose at the grasp, **table frame**: origin at the pair's midpoint, x along
/// p1 → p2 (the closing line, (cos φ, sin φ, 0)), z the approach direction, y = z × x.
///
/// `base` is the arm base in the table frame ([`crate::Observation::base_in_table`]); the side
/// approach's z is the horizontal normal of the pair axis that points away from the base, so
/// the tool arrives from the side nearer the base. When the axis points straight at the base
/// (both sides equally near) z is (−sin φ, cos φ, 0).
pub fn tool_pose_in_table(
    pair: &GraspPair,
    approach: Approach,
    base: &Point3<f64>,
) -> Isometry3<f64> {
    let x = pair.axis();
    let z = approach_direction(approach, &x, &pair.midpoint, base);
    Isometry3::from_parts(
        Translation3::from(pair.midpoint.coords),
        tool_rotation(&z, &x),
    )
}

/// The tool pose at the grasp in the **world frame** (arm base at the origin): the
/// [`tool_pose_in_table`] pose carried through `table_to_world`.
pub fn tool_pose(
    pair: &GraspPair,
    approach: Approach,
    table_to_world: &Isometry3<f64>,
) -> Isometry3<f64> {
    let base = table_to_world.inverse_transform_point(&Point3::origin());
    table_to_world * tool_pose_in_table(pair, approach, &base)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Reference;
    use nalgebra::Vector3;
    use std::f64::consts::FRAC_PI_2;

    fn close(a: Vector3<f64>, b: Vector3<f64>) -> bool {
        (a - b).norm() < 1e-12
    }

    fn pair(a: [f64; 3], b: [f64; 3]) -> GraspPair {
        GraspPair::new(Point3::from(a), Point3::from(b), Reference::Centre)
    }

    #[test]
    fn top_down_points_down_and_closes_along_the_pair() {
        let p = pair([0.3, -0.025, 0.02], [0.3, 0.025, 0.02]);
        let t = tool_pose(&p, Approach::TopDown, &Isometry3::identity());
        assert!(close(t * Vector3::z(), -Vector3::z()));
        assert!(close(t * Vector3::x(), (p.p2 - p.p1).normalize()));
        assert!(close(t.translation.vector, p.midpoint.coords));
    }

    #[test]
    fn side_comes_from_the_base_side() {
        // Pair axis along y at x = 0.3: the base (origin) is on the −x side, so z points +x.
        let p = pair([0.3, -0.025, 0.02], [0.3, 0.025, 0.02]);
        let t = tool_pose(&p, Approach::Side, &Isometry3::identity());
        assert!(close(t * Vector3::z(), Vector3::x()));
        assert!(close(t * Vector3::x(), Vector3::y()));
        // The same pair on the other side of the base: z flips to keep coming from the base.
        let q = pair([-0.3, -0.025, 0.02], [-0.3, 0.025, 0.02]);
        assert!(close(
            tool_pose(&q, Approach::Side, &Isometry3::identity()) * Vector3::z(),
            -Vector3::x()
        ));
    }

    #[test]
    fn poses_follow_the_table_frame_into_the_world() {
        // The table frame sits 0.1 m along world x and is turned 90° about z.
        let table = Isometry3::new(Vector3::new(0.1, 0.0, 0.0), Vector3::z() * FRAC_PI_2);
        // In the table frame the pair is at (0, −0.2) with its axis along table x; in the world it
        // is at (0.3, 0) with its axis along world y, and the base is at world −x of it.
        let p = pair([-0.025, -0.2, 0.02], [0.025, -0.2, 0.02]);
        let t = tool_pose(&p, Approach::Side, &table);
        assert!(close(t.translation.vector, Vector3::new(0.3, 0.0, 0.02)));
        assert!(close(t * Vector3::x(), Vector3::y()));
        assert!(close(t * Vector3::z(), Vector3::x()));
        let d = tool_pose(&p, Approach::TopDown, &table);
        assert!(close(d * Vector3::z(), -Vector3::z()));
    }
}
