//! The rig's depth camera: where it is (optical frame → world) and its intrinsics (science §1.8:
//! the Xtion Pro Live). The optical frame follows PCL/ROS: z forward, x right, y down.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use temper_protocol::s0_world::{CAMERA, CameraPlacement, Intrinsics, XTION};

/// A camera placement cannot give an optical frame.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CameraError {
    /// Eye and target coincide or a coordinate is not finite.
    #[error("camera eye and target do not define a viewing direction")]
    NoDirection,
    /// The viewing direction is vertical, so "up = world +z" gives no image x axis.
    #[error("camera looks straight up or down: no image x axis from world up")]
    Vertical,
    /// Intrinsics with a zero size or a non-positive focal length.
    #[error("camera intrinsics are degenerate: {0}")]
    Intrinsics(&'static str),
}

/// A depth camera at a pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthCamera {
    /// Optical frame → world.
    pub pose: Isometry3<f64>,
    /// Pinhole intrinsics and valid range.
    pub intrinsics: Intrinsics,
}

impl DepthCamera {
    /// A camera at `pose` (optical → world) with `intrinsics`.
    pub fn new(pose: Isometry3<f64>, intrinsics: Intrinsics) -> Result<Self, CameraError> {
        let i = intrinsics;
        if i.width == 0 || i.height == 0 {
            return Err(CameraError::Intrinsics("zero image size"));
        }
        if !(i.fx > 0.0 && i.fy > 0.0 && i.cx.is_finite() && i.cy.is_finite()) {
            return Err(CameraError::Intrinsics(
                "focal lengths must be positive and the centre finite",
            ));
        }
        Ok(Self { pose, intrinsics })
    }

    /// A camera at `placement` looking from eye to target with world +z up in the image.
    pub fn look_at(
        placement: &CameraPlacement,
        intrinsics: Intrinsics,
    ) -> Result<Self, CameraError> {
        let eye = Point3::from(placement.eye);
        let forward = Point3::from(placement.target) - eye;
        if !(forward.norm() > 1e-9 && forward.iter().all(|c| c.is_finite())) {
            return Err(CameraError::NoDirection);
        }
        let z = forward.normalize();
        let right = z.cross(&Vector3::z());
        if right.norm() < 1e-6 {
            return Err(CameraError::Vertical);
        }
        let x = right.normalize();
        let y = z.cross(&x);
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
        Self::new(
            Isometry3::from_parts(
                Translation3::from(eye.coords),
                UnitQuaternion::from_rotation_matrix(&r),
            ),
            intrinsics,
        )
    }

    /// The S0 rig's camera: protocol CAMERA placement with the XTION at VGA.
    pub fn rig() -> Self {
        // CAMERA is a constant that looks down at about 33°, so this cannot fail.
        Self::look_at(&CAMERA, XTION).unwrap_or(Self {
            pose: Isometry3::identity(),
            intrinsics: XTION,
        })
    }

    /// The ray through pixel (u, v) in the optical frame, scaled to unit depth (z = 1).
    pub fn pixel_ray(&self, u: u32, v: u32) -> Vector3<f64> {
        let i = &self.intrinsics;
        Vector3::new(
            (f64::from(u) - i.cx) / i.fx,
            (f64::from(v) - i.cy) / i.fy,
            1.0,
        )
    }

    /// The pixel (u, v) a point in the optical frame projects to, if it lies in front.
    pub fn project(&self, p: &Point3<f64>) -> Option<(f64, f64)> {
        let i = &self.intrinsics;
        (p.z > 1e-9).then(|| (i.fx * p.x / p.z + i.cx, i.fy * p.y / p.z + i.cy))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rig_camera_looks_at_its_target_with_y_down() {
        let c = DepthCamera::rig();
        let target_cam = c.pose.inverse_transform_point(&Point3::from(CAMERA.target));
        assert!(
            target_cam.x.abs() < 1e-9 && target_cam.y.abs() < 1e-9 && target_cam.z > 0.9,
            "{target_cam}"
        );
        let up_cam = c.pose.inverse_transform_vector(&Vector3::z());
        assert!(up_cam.y < -0.8, "world up is image up (−y): {up_cam}");
        let (u, v) = c.project(&target_cam).expect("in front");
        assert!((u - XTION.cx).abs() < 1e-9 && (v - XTION.cy).abs() < 1e-9);
    }

    #[test]
    fn degenerate_placements_are_refused() {
        let p = CameraPlacement {
            eye: [0.0, 0.0, 1.0],
            target: [0.0, 0.0, 0.0],
        };
        assert_eq!(DepthCamera::look_at(&p, XTION), Err(CameraError::Vertical));
        let p = CameraPlacement {
            eye: [0.0; 3],
            target: [0.0; 3],
        };
        assert_eq!(
            DepthCamera::look_at(&p, XTION),
            Err(CameraError::NoDirection)
        );
        assert!(DepthCamera::new(Isometry3::identity(), XTION.scaled(0, 0)).is_err());
    }
}
