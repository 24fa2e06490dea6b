//! The edge cloud H of an object: its edge pixels, like PCL's `OrganizedEdgeFromNormals`
//! (science §1.5), restricted to one cluster.
//!
//! - **OCCLUDING**: a depth jump to one of the 8 neighbours, `z_neighbour − z > t·z`
//!   (t = `depth_discontinuity`, PCL's 0.02), where this pixel is the nearer side. A NaN
//!   neighbour (no return: sky, shadow, out of range) counts as a jump; neighbours outside the
//!   image do not (the image border is not the object's silhouette).
//! - **HIGH_CURVATURE**: PCL's surface curvature λ₀/(λ₀+λ₁+λ₂) of the covariance of the
//!   valid points of the same cluster in a (2r+1)² pixel window (r = `curvature_radius_px`),
//!   above `curvature_threshold`. PCL estimates normals with integral images and runs Canny on
//!   them; we use the window PCA the curvature is defined by, computed only on the cluster so the
//!   background cannot leak in.
//!
//! **Default curvature parameters** (ours, \[I\]): r = 5 (an 11×11 window, ≈ 1.9 cm across
//! at 1 m) and threshold 0.06. Measured on the S0 rig's view of a 5 cm cube at 1 m with the
//! Xtion's axial noise (σ ≈ 1.9 mm) and depth quantisation (2.9 mm): pixels on a 90° crease
//! have a median curvature of ≈ 0.066 (0.14 at the 90th percentile), pixels of a flat face
//! ≥ 12 mm from any crease at most 0.040. Smaller windows drown in the noise: flat faces reach
//! 0.056 with r = 4 and 0.17 with r = 2 (5×5). Noise-free flat faces stay below 0.005.

use crate::cloud::{CloudView, to_f64};
use crate::config::EdgeConfig;
use crate::pca;

mod window_sums;

pub use window_sums::WindowSums;

/// Why a pixel is an edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum EdgeKind {
    /// A depth discontinuity where this pixel is in front.
    Occluding,
    /// A crease or corner of the surface.
    HighCurvature,
}

/// The 8-neighbourhood as (row, column) offsets.
const NEIGHBOURS: [(isize, isize); 8] = [
    (-1, -1),
    (-1, 0),
    (-1, 1),
    (0, -1),
    (0, 1),
    (1, -1),
    (1, 0),
    (1, 1),
];

/// Fewest same-cluster points in the window for a curvature estimate.
const MIN_CURVATURE_POINTS: usize = 9;

/// The edge pixels of the cluster `pixels` (whose pixels carry `label` in `labels`), in the order
/// of `pixels`; a pixel that is both occluding and curved is reported as occluding.
pub fn cluster_edges(
    cloud: CloudView<'_>,
    labels: &[u32],
    label: u32,
    pixels: &[usize],
    cfg: &EdgeConfig,
) -> Vec<(usize, EdgeKind)> {
    let mut out = Vec::new();
    cluster_edges_into(
        &mut WindowSums::default(),
        cloud,
        labels,
        label,
        pixels,
        cfg,
        &mut out,
    );
    out
}

/// [`cluster_edges`] into `out` (cleared first), with the summed-area table in `sums` reused
/// (no allocation once the buffers have grown to the largest cluster).
pub fn cluster_edges_into(
    sums: &mut WindowSums,
    cloud: CloudView<'_>,
    labels: &[u32],
    label: u32,
    pixels: &[usize],
    cfg: &EdgeConfig,
    out: &mut Vec<(usize, EdgeKind)>,
) {
    out.clear();
    let radius = cfg.curvature_radius_px;
    if cfg.high_curvature {
        sums.build(cloud, labels, label, pixels, radius);
    }
    let (w, h) = (cloud.width(), cloud.height());
    for &i in pixels {
        if is_occluding(cloud, i, cfg.depth_discontinuity) {
            out.push((i, EdgeKind::Occluding));
        } else if cfg.high_curvature
            && sums
                .curvature(w, h, i, radius, MIN_CURVATURE_POINTS)
                .is_some_and(|c| c > cfg.curvature_threshold)
        {
            out.push((i, EdgeKind::HighCurvature));
        }
    }
}

/// True if pixel `i` is valid and the nearer side of a depth jump to an 8-neighbour.
pub fn is_occluding(cloud: CloudView<'_>, i: usize, threshold: f64) -> bool {
    let Some(p) = cloud.valid(i) else {
        return false;
    };
    let z = f64::from(p[2]);
    let (w, h) = (cloud.width() as isize, cloud.height() as isize);
    let (r, c) = ((i / cloud.width()) as isize, (i % cloud.width()) as isize);
    NEIGHBOURS.iter().any(|&(dr, dc)| {
        let (nr, nc) = (r + dr, c + dc);
        if nr < 0 || nc < 0 || nr >= h || nc >= w {
            return false;
        }
        match cloud.valid((nr * w + nc) as usize) {
            None => true,
            Some(q) => f64::from(q[2]) - z > threshold * z.abs(),
        }
    })
}

/// Curvature at pixel `i` from the same-cluster points of its (2r+1)² window, `None` with too
/// few of them.
pub fn curvature(
    cloud: CloudView<'_>,
    labels: &[u32],
    label: u32,
    i: usize,
    radius: usize,
) -> Option<f64> {
    let (w, h) = (cloud.width(), cloud.height());
    let (r, c) = (i / w, i % w);
    let rows = r.saturating_sub(radius)..(r + radius + 1).min(h);
    let cols = c.saturating_sub(radius)..(c + radius + 1).min(w);
    let window = rows
        .flat_map(|rr| cols.clone().map(move |cc| rr * w + cc))
        .filter(|&j| labels.get(j) == Some(&label))
        .filter_map(|j| cloud.valid(j).map(to_f64));
    pca::principal(window)
        .filter(|pc| pc.count >= MIN_CURVATURE_POINTS)
        .map(|pc| pc.curvature())
}

#[cfg(test)]
mod tests;
