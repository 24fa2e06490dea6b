//! nalgebra f64 ↔ parry's f32 glam types, the only place they meet.

use nalgebra::{Isometry3, Vector3};
use parry3d::math::{Pose, Vector};

/// A pose as parry's, in f32.
pub(crate) fn pose(iso: &Isometry3<f64>) -> Pose {
    iso.cast::<f32>().into()
}

/// A vector as parry's, in f32.
pub(crate) fn vec32(v: &Vector3<f64>) -> Vector {
    v.cast::<f32>().into()
}

/// A parry vector as nalgebra f64.
pub(crate) fn vec64(v: Vector) -> Vector3<f64> {
    Vector3::<f32>::from(v).cast::<f64>()
}
