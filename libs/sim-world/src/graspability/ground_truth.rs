//! The truth behind a rendered frame, for perception tests (science §1.10): the table plane and
//! each object's pose, centre of mass and visible-surface centroid, all in the camera's optical
//! frame.

use nalgebra::{Isometry3, Point3, Unit, Vector3};

use super::camera::DepthCamera;
use super::render::{Frame, LABEL_OBJECT0, RenderConfig, render};
use super::scene::{SceneObject, Table};

/// A plane n·p + d = 0 (PCL's coefficients a, b, c, d), the normal toward the camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Unit normal.
    pub normal: Unit<Vector3<f64>>,
    /// Offset, m: the camera's distance to the plane when positive.
    pub d: f64,
}

impl Plane {
    /// Signed distance of `p` from the plane, m (positive on the camera's side).
    pub fn distance(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&p.coords) + self.d
    }
}

/// One object's truth, optical frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectTruth {
    /// Object frame → optical frame.
    pub pose: Isometry3<f64>,
    /// Centre of mass, m.
    pub com: Point3<f64>,
    /// Mean of its valid noiseless pixels (what science §1.4 estimates as μ), if any.
    pub visible_centroid: Option<Point3<f64>>,
    /// How many of its pixels are valid.
    pub visible_pixels: usize,
}

/// The truth of a scene seen by a camera.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    /// The table top z = 0 in the optical frame.
    pub table: Plane,
    /// Per object, in the order given.
    pub objects: Vec<ObjectTruth>,
}

/// The table top (world z = 0) in the optical frame: with p_w = R·p_c + t, z_w = (Rᵀẑ)·p_c + t_z.
pub fn table_plane(camera: &DepthCamera) -> Plane {
    let normal = Unit::new_normalize(camera.pose.rotation.inverse() * Vector3::z());
    Plane {
        normal,
        d: camera.pose.translation.vector.z,
    }
}

/// The visible-surface centroid of the pixels labelled `label` in a frame.
pub fn centroid_of(frame: &Frame, label: u8) -> (Option<Point3<f64>>, usize) {
    let mut sum = Vector3::zeros();
    let mut n = 0usize;
    for (p, &l) in frame.points.iter().zip(&frame.labels) {
        if l == label && p.iter().all(|c| c.is_finite()) {
            sum += Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
            n += 1;
        }
    }
    ((n > 0).then(|| Point3::from(sum / n as f64)), n)
}

/// The ground truth of `objects` on `table` seen by `camera`; visibility follows `cfg`'s
/// shadows and range, without noise or quantisation.
pub fn ground_truth(
    objects: &[SceneObject],
    table: &Table,
    camera: &DepthCamera,
    cfg: &RenderConfig,
) -> GroundTruth {
    let frame = render(objects, table, camera, &cfg.noiseless(), 0);
    let to_cam = camera.pose.inverse();
    let objects = objects
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let (visible_centroid, visible_pixels) =
                centroid_of(&frame, LABEL_OBJECT0.saturating_add(k as u8));
            ObjectTruth {
                pose: to_cam * o.pose,
                com: to_cam * o.com(),
                visible_centroid,
                visible_pixels,
            }
        })
        .collect();
    GroundTruth {
        table: table_plane(camera),
        objects,
    }
}
