//! The table frame perception reports in (science §1.7; the world frame of `s0_world` is a table
//! frame too, z up with the table top at z = 0).
//!
//! - z: the plane normal, oriented towards the camera (up, for a camera above the table);
//! - origin: the centroid of the table inliers, projected onto the plane;
//! - x: the camera's optical axis projected onto the plane (pointing away from the camera), or,
//!   when the camera looks along the normal (the projection is shorter than 1e-3, i.e. within
//!   0.06° of straight down), the image's "up" direction (−y of the camera) projected instead;
//! - y = z × x (right-handed).
//!
//! Any camera pose gives a proper rigid transform. Note the origin depends on which part of
//! the table is visible, so it can shift by millimetres between frames when an object moves;
//! compare positions across frames in the camera frame (see [`crate::scene::displacement_cm`]).

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::ransac::Plane;

/// Shortest projected optical axis used as the x direction.
const MIN_PROJECTION: f64 = 1e-3;

/// The camera → table transform for `plane` (camera frame, any normal sign) and the centroid of
/// its inliers (camera frame): `p_table = T · p_camera`.
pub fn table_frame(plane: &Plane, inlier_centroid: &Point3<f64>) -> Isometry3<f64> {
    let plane = plane.facing_camera();
    let z = plane.normal;
    let origin = inlier_centroid - z * plane.signed_distance(inlier_centroid);
    let project = |v: Vector3<f64>| v - z * z.dot(&v);
    let axis = project(Vector3::z());
    let x = if axis.norm() >= MIN_PROJECTION {
        axis
    } else {
        project(-Vector3::y())
    }
    .normalize();
    let y = z.cross(&x);
    // Rows x, y, z map camera coordinates to table coordinates.
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_rows(&[
        x.transpose(),
        y.transpose(),
        z.transpose(),
    ]));
    let rotation = UnitQuaternion::from_rotation_matrix(&rotation);
    Isometry3::from_parts(Translation3::from(-(rotation * origin.coords)), rotation)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::look_at;

    fn plane_of(camera_to_world: &Isometry3<f64>) -> Plane {
        crate::synthetic::true_plane(camera_to_world)
    }

    /// For cameras all around (and straight above) a table at world z = 0, the table frame's z
    /// is world z, its origin lies on the table, and x is the view direction on the table.
    #[test]
    fn works_for_any_camera_pose() {
        let on_table = Point3::new(0.3, 0.1, 0.0);
        let cameras = [
            look_at([0.30, -0.85, 0.55], [0.30, 0.0, 0.03], Vector3::z()),
            look_at([1.0, 1.0, 0.4], [0.0, 0.0, 0.0], Vector3::z()),
            look_at([0.0, 0.0, 1.0], [0.2, 0.0, 0.0], Vector3::z()),
            // Rolled 90° and 180° about the optical axis.
            look_at([0.30, -0.85, 0.55], [0.30, 0.0, 0.03], Vector3::x()),
            look_at([0.30, -0.85, 0.55], [0.30, 0.0, 0.03], -Vector3::z()),
            // Straight down: the optical axis is the normal, image up decides x.
            look_at([0.3, 0.1, 1.2], [0.3, 0.1, 0.0], Vector3::y()),
            // Nearly straight down (0.1° tilt): still the optical axis.
            look_at(
                [0.3, 0.1, 1.2],
                [0.3 + 1.2 * 1.745e-3, 0.1, 0.0],
                Vector3::y(),
            ),
        ];
        for (k, cam) in cameras.iter().enumerate() {
            let world_to_cam = cam.inverse();
            let centroid = world_to_cam * on_table;
            let t = table_frame(&plane_of(cam), &centroid);
            // Compose world → camera → table: must be a pure xy-plane motion of the world.
            let world_to_table = t * world_to_cam;
            let up = world_to_table.rotation * Vector3::z();
            assert!(
                (up - Vector3::z()).norm() < 1e-9,
                "camera {k}: world up ↦ {up}"
            );
            assert!(
                (world_to_table * on_table).coords.norm() < 1e-9,
                "camera {k}: origin"
            );
            // x is the optical axis (or image up) projected on the table, in world terms.
            let x_world = world_to_table.inverse().rotation * Vector3::x();
            let view = cam.rotation * Vector3::z();
            let expect = if k == 5 {
                cam.rotation * -Vector3::y()
            } else {
                view
            };
            let expect = Vector3::new(expect.x, expect.y, 0.0).normalize();
            assert!(
                (x_world - expect).norm() < 1e-6,
                "camera {k}: x {x_world} vs {expect}"
            );
            // The camera is above the table in the table frame.
            assert!((t * Point3::origin()).z > 0.0);
        }
    }

    #[test]
    fn either_normal_sign_gives_the_same_frame() {
        let cam = look_at([0.30, -0.85, 0.55], [0.30, 0.0, 0.03], Vector3::z());
        let p = plane_of(&cam);
        let flipped = Plane {
            normal: -p.normal,
            d: -p.d,
        };
        let c = cam.inverse() * Point3::new(0.3, 0.0, 0.0);
        let (a, b) = (table_frame(&p, &c), table_frame(&flipped, &c));
        assert!((a.to_homogeneous() - b.to_homogeneous()).norm() < 1e-12);
        // A centroid off the plane is projected onto it.
        let lifted = c + p.normal * 0.004;
        assert!(
            (table_frame(&p, &lifted).translation.vector - a.translation.vector).norm() < 1e-12
        );
    }
}
