//! One frame → a [`Scene`]: the table, its frame, and each object's μ and edge cloud H
//! (science §1.1–§1.5), plus the displacement ‖O_v‖ between two frames (step 6).
//!
//! What a frame without something gives:
//! - no valid point at all (NaN-only), or fewer than 3: `Err(TooFewFinitePoints)`;
//! - valid points but all collinear: `Err(NoPlane)`;
//! - a best plane with fewer than `table.min_table_points` inliers (scaled to the resolution):
//!   `Err(NoTable)`, since positions are expressed in the table frame;
//! - a table but nothing on it (or only clusters below `min_cluster_points`, or, with
//!   `clusters.drop_below_table`, only clusters entirely below the table top): `Ok(Scene)` with
//!   an **empty** `objects` list; an empty table is a valid observation (after a successful
//!   lift the object is gone from the table).

use nalgebra::{Isometry3, Point3, Vector3};

use crate::cloud::{CloudView, to_f64};
use crate::components::{ComponentScratch, Components, connected_components_in};
use crate::config::{PerceptionConfig, scale_to_resolution};
use crate::edges::{EdgeKind, WindowSums, cluster_edges_into};
use crate::error::PerceptionError;
use crate::ransac::{PlaneScratch, fit_plane_in};
use crate::table_frame::table_frame;

/// The table plane in the camera frame: `normal · p + d = 0`, normal towards the camera.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TablePlane {
    /// Unit normal, camera frame, pointing to the camera.
    pub normal: Vector3<f64>,
    /// Offset, m: the camera's height above the table.
    pub d: f64,
    /// Points within the distance threshold.
    pub inliers: usize,
}

/// One object: a cluster of the frame (science §1.3–§1.5). Positions are in the table frame
/// unless named `_camera`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ObjectPercept {
    /// μ: the centroid of the cluster's points, table frame, m.
    pub centroid: Point3<f64>,
    /// μ in the camera frame, m (for comparing frames: see [`displacement_cm`]).
    pub centroid_camera: Point3<f64>,
    /// Smallest x, y, z of the cluster's points, table frame, m.
    pub min: Point3<f64>,
    /// Largest x, y, z of the cluster's points, table frame, m (`max.z` is the height).
    pub max: Point3<f64>,
    /// Points in the cluster.
    pub point_count: usize,
    /// H: the edge points, table frame, m.
    pub edges: Vec<Point3<f64>>,
    /// How many of `edges` are occluding boundaries (the rest are high-curvature points).
    pub occluding_edges: usize,
}

impl ObjectPercept {
    /// |H|.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }
}

/// What perception saw in one frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Scene {
    /// The table plane.
    pub table: TablePlane,
    /// Camera → table frame ([`crate::table_frame`]): `p_table = camera_to_table · p_camera`.
    pub camera_to_table: Isometry3<f64>,
    /// The objects, largest first (ties in raster order of their first pixel).
    pub objects: Vec<ObjectPercept>,
    /// Valid (finite) points in the frame.
    pub valid_points: usize,
}

/// Perceives one organized frame: `points` row-major, `width × height`, camera optical frame,
/// NaN for invalid pixels (borrowed as is, e.g. straight from a shared-memory sample).
///
/// Uses a [`Perceiver`] kept per thread, so repeated calls do not allocate its working buffers
/// again (they stay allocated for the thread's lifetime); a caller can keep its own instead.
pub fn perceive(
    points: &[[f32; 3]],
    width: usize,
    height: usize,
    config: &PerceptionConfig,
) -> Result<Scene, PerceptionError> {
    thread_local! {
        static PERCEIVER: std::cell::RefCell<Perceiver> = std::cell::RefCell::default();
    }
    PERCEIVER.with(|p| match p.try_borrow_mut() {
        Ok(mut p) => p.perceive(points, width, height, config),
        // Not reachable (perceiving calls nothing that perceives), but never a panic.
        Err(_) => Perceiver::new().perceive(points, width, height, config),
    })
}

/// [`perceive`] with its per-frame working buffers (≈ 15 MB at 640×480) kept across frames:
/// once they have grown, a frame allocates only its [`Scene`].
#[derive(Debug, Default, Clone)]
pub struct Perceiver {
    plane: PlaneScratch,
    inliers: Vec<usize>,
    excluded: Vec<bool>,
    components: ComponentScratch,
    comps: Components,
    sums: WindowSums,
    edges: Vec<(usize, EdgeKind)>,
}

impl Perceiver {
    /// A perceiver with empty buffers (they grow on the first frame).
    pub fn new() -> Self {
        Self::default()
    }

    /// Perceives one frame like [`perceive`], reusing this perceiver's buffers.
    pub fn perceive(
        &mut self,
        points: &[[f32; 3]],
        width: usize,
        height: usize,
        config: &PerceptionConfig,
    ) -> Result<Scene, PerceptionError> {
        config.validate()?;
        let cloud = CloudView::new(points, width, height)?;
        // science §1.2: the table.
        let inliers = std::mem::take(&mut self.inliers);
        let fit = fit_plane_in(&mut self.plane, cloud, &config.table, inliers)?;
        let needed = scale_to_resolution(config.table.min_table_points, cloud.len());
        if fit.inliers.len() < needed {
            let inliers = fit.inliers.len();
            self.inliers = fit.inliers;
            return Err(PerceptionError::NoTable { inliers, needed });
        }
        let table_centroid = centroid(cloud, &fit.inliers);
        let camera_to_table = table_frame(&fit.plane, &table_centroid);
        // Step 3: objects are the clusters of what is not table.
        self.excluded.clear();
        self.excluded.resize(cloud.len(), false);
        for &i in &fit.inliers {
            self.excluded[i] = true;
        }
        let min_points = scale_to_resolution(config.clusters.min_cluster_points, cloud.len());
        connected_components_in(
            &mut self.components,
            cloud,
            &self.excluded,
            config.clusters.distance_m,
            min_points,
            &mut self.comps,
        );
        let mut objects = Vec::with_capacity(self.comps.clusters.len());
        for (k, pixels) in self.comps.clusters.iter().enumerate() {
            // Steps 4–5: μ, extent and H of the cluster.
            cluster_edges_into(
                &mut self.sums,
                cloud,
                &self.comps.labels,
                k as u32 + 1,
                pixels,
                &config.edges,
                &mut self.edges,
            );
            let o = object(cloud, pixels, &self.edges, &camera_to_table);
            // Table inliers are excluded, so a cluster's points are ≥ 1 threshold off the
            // plane: max.z < 0 means all of it is under the table top.
            if !config.clusters.drop_below_table || o.max.z >= 0.0 {
                objects.push(o);
            }
        }
        let valid_points = (0..cloud.len())
            .filter(|&i| cloud.valid(i).is_some())
            .count();
        let scene = Scene {
            table: TablePlane {
                normal: fit.plane.normal,
                d: fit.plane.d,
                inliers: fit.inliers.len(),
            },
            camera_to_table,
            objects,
            valid_points,
        };
        self.inliers = fit.inliers;
        tracing::debug!(
            inliers = scene.table.inliers,
            iterations = fit.iterations,
            objects = scene.objects.len(),
            "perceived a frame"
        );
        Ok(scene)
    }
}

/// Mean of the (valid) points at `pixels`, camera frame.
fn centroid(cloud: CloudView<'_>, pixels: &[usize]) -> Point3<f64> {
    let sum = pixels
        .iter()
        .filter_map(|&i| cloud.valid(i))
        .fold(Vector3::zeros(), |s, p| s + to_f64(p).coords);
    Point3::from(sum / pixels.len().max(1) as f64)
}

fn object(
    cloud: CloudView<'_>,
    pixels: &[usize],
    edges: &[(usize, EdgeKind)],
    to_table: &Isometry3<f64>,
) -> ObjectPercept {
    let centroid_camera = centroid(cloud, pixels);
    let mut min = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut max = Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for p in pixels.iter().filter_map(|&i| cloud.valid(i)) {
        let q = to_table * to_f64(p);
        min = min.inf(&q);
        max = max.sup(&q);
    }
    let table_point = |i: usize| cloud.valid(i).map(|p| to_table * to_f64(p));
    ObjectPercept {
        centroid: to_table * centroid_camera,
        centroid_camera,
        min,
        max,
        point_count: pixels.len(),
        edges: edges.iter().filter_map(|&(i, _)| table_point(i)).collect(),
        occluding_edges: edges
            .iter()
            .filter(|(_, k)| *k == EdgeKind::Occluding)
            .count(),
    }
}

/// science §1.6: ‖O_v‖ = ‖μ_after − μ_before‖, in **cm**.
///
/// Uses the camera-frame centroids: the camera does not move between the two frames, while
/// the table frame's origin (the centroid of the visible table) shifts slightly when the object
/// moves and uncovers other parts of the table.
pub fn displacement_cm(before: &ObjectPercept, after: &ObjectPercept) -> f64 {
    (after.centroid_camera - before.centroid_camera).norm() * 100.0
}

/// Index of the object whose centroid is nearest to `point_camera` (camera frame), if any.
pub fn nearest_object(objects: &[ObjectPercept], point_camera: &Point3<f64>) -> Option<usize> {
    objects
        .iter()
        .enumerate()
        .min_by(|(_, a), (_, b)| {
            let (da, db) = (
                (a.centroid_camera - point_camera).norm(),
                (b.centroid_camera - point_camera).norm(),
            );
            da.total_cmp(&db)
        })
        .map(|(i, _)| i)
}

/// The object of `after` that corresponds to `before`: the nearest centroid (camera frame);
/// `None` if `after` has no objects.
pub fn corresponding<'a>(before: &ObjectPercept, after: &'a Scene) -> Option<&'a ObjectPercept> {
    nearest_object(&after.objects, &before.centroid_camera).map(|i| &after.objects[i])
}

#[cfg(test)]
mod tests;
