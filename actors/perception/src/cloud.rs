//! Organized point clouds: row-major `[f32; 3]` in the camera optical frame (z forward, x right,
//! y down), NaN for invalid pixels (science §1.1). The types live in `temper-pcd`, next to
//! the PCD files that hold them, so the camera shares them without depending on perception.

pub use temper_pcd::cloud::{CloudView, OrganizedCloud, ShapeError, is_valid};

use crate::error::PerceptionError;

impl From<ShapeError> for PerceptionError {
    fn from(e: ShapeError) -> Self {
        PerceptionError::CloudShape {
            len: e.len,
            width: e.width,
            height: e.height,
        }
    }
}

/// A valid point as f64 (all perception math is in f64).
pub(crate) fn to_f64(p: [f32; 3]) -> nalgebra::Point3<f64> {
    nalgebra::Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shape_error_is_a_cloud_shape_perception_error() {
        let pts = vec![[0.0f32; 3]; 6];
        let e: PerceptionError = CloudView::new(&pts, 4, 2).unwrap_err().into();
        assert_eq!(
            e,
            PerceptionError::CloudShape {
                len: 6,
                width: 4,
                height: 2
            }
        );
        assert_eq!(
            e.to_string(),
            "organized cloud of 4×2 needs 8 points, got 6"
        );
    }
}
