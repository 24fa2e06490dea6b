//! The table plane: RANSAC with PCL `SACSegmentation` semantics (science §1.2).
//!
//! - Samples of 3 distinct valid points, drawn with `ChaCha8Rng::seed_from_u64(seed)`, so a
//!   frame always gives the same plane. Collinear samples are skipped (PCL's `isSampleGood`);
//!   after `10 × max_iterations` of them the search gives up (PCL's `max_skip`).
//! - A point is an inlier when its distance to the plane is `< distance_threshold_m` (PCL's
//!   strict comparison).
//! - Adaptive stop (PCL `RandomSampleConsensus`): after each better model,
//!   `k = log(1 − p) / log(1 − w³)` with w the best inlier fraction so far, clamped like PCL
//!   (1 − w³ kept within [ε, 1 − ε]); the search stops when `k` or `max_iterations` models have
//!   been evaluated. (PCL's loop checks `iterations > k` and `> max_iterations` after the
//!   increment, which evaluates one model more; we stop at exactly `max_iterations`.)
//! - Refinement (PCL `optimizeModelCoefficients`, on by default in SACSegmentation): the plane
//!   through the centroid of the best model's inliers with the normal of smallest covariance
//!   eigenvalue, then the inliers are selected again against the refined plane.
//! - The normal is oriented towards the camera (the origin of the camera frame), i.e. `d > 0`.

use nalgebra::{Point3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::cloud::{CloudView, to_f64};
use crate::config::TableConfig;
use crate::error::PerceptionError;
use crate::pca;

/// A plane `normal · p + d = 0` with a unit normal.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plane {
    /// Unit normal.
    pub normal: Vector3<f64>,
    /// Offset: the signed distance of the origin is `d`.
    pub d: f64,
}

impl Plane {
    /// The plane through three points, `None` if they are (nearly) collinear.
    pub fn through(a: &Point3<f64>, b: &Point3<f64>, c: &Point3<f64>) -> Option<Self> {
        let (u, v) = (b - a, c - a);
        let n = u.cross(&v);
        let norm = n.norm();
        // sin(angle between u and v) below 1e-6, or a repeated point: no unique plane.
        if norm.is_nan() || norm <= 1e-6 * u.norm() * v.norm() || norm == 0.0 {
            return None;
        }
        let normal = n / norm;
        Some(Self {
            normal,
            d: -normal.dot(&a.coords),
        })
    }

    /// Signed distance of `p` (positive on the side the normal points to).
    pub fn signed_distance(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&p.coords) + self.d
    }

    /// The same plane with its normal towards the camera centre (`d ≥ 0`).
    pub fn facing_camera(self) -> Self {
        if self.d < 0.0 {
            Self {
                normal: -self.normal,
                d: -self.d,
            }
        } else {
            self
        }
    }

    /// The angle between the two planes' normals, rad (0 … π/2, sign-free).
    pub fn angle_to(&self, other: &Plane) -> f64 {
        self.normal.dot(&other.normal).abs().min(1.0).acos()
    }
}

/// The result of the table fit.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneFit {
    /// The refined plane, normal towards the camera.
    pub plane: Plane,
    /// Pixel indices of the inliers of the refined plane, ascending.
    pub inliers: Vec<usize>,
    /// Models evaluated.
    pub iterations: usize,
    /// Degenerate samples skipped.
    pub degenerate: usize,
}

/// Fits the dominant plane of the valid points of `cloud`.
///
/// Errors: [`PerceptionError::TooFewFinitePoints`] with fewer than 3 valid points,
/// [`PerceptionError::NoPlane`] if every sample was degenerate.
pub fn fit_plane(cloud: CloudView<'_>, cfg: &TableConfig) -> Result<PlaneFit, PerceptionError> {
    fit_plane_in(&mut PlaneScratch::default(), cloud, cfg, Vec::new())
}

/// The valid points of a frame and their pixels: [`fit_plane_in`]'s buffers, kept across frames.
#[derive(Debug, Default, Clone)]
pub struct PlaneScratch {
    pixels: Vec<usize>,
    points: Vec<Point3<f64>>,
    model_inliers: Vec<usize>,
}

/// [`fit_plane`] with its buffers in `scratch` and the inliers written into `inliers` (cleared
/// first; pass a previous fit's to reuse it): no allocation once they have grown.
pub fn fit_plane_in(
    scratch: &mut PlaneScratch,
    cloud: CloudView<'_>,
    cfg: &TableConfig,
    mut inliers: Vec<usize>,
) -> Result<PlaneFit, PerceptionError> {
    let PlaneScratch {
        pixels,
        points,
        model_inliers,
    } = scratch;
    pixels.clear();
    points.clear();
    for i in 0..cloud.len() {
        if let Some(p) = cloud.valid(i) {
            pixels.push(i);
            points.push(to_f64(p));
        }
    }
    let (pixels, points) = (&*pixels, &*points);
    let n = points.len();
    if n < 3 {
        return Err(PerceptionError::TooFewFinitePoints {
            finite: n,
            needed: 3,
        });
    }
    let threshold = cfg.distance_threshold_m;
    let count = |plane: &Plane| {
        points
            .iter()
            .filter(|p| plane.signed_distance(p).abs() < threshold)
            .count()
    };

    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let log_probability = (1.0 - cfg.probability).ln();
    let max_skip = cfg.max_iterations.saturating_mul(10);
    let (mut iterations, mut degenerate) = (0usize, 0usize);
    let mut k = f64::MAX;
    let mut best: Option<(Plane, usize)> = None;
    while iterations < cfg.max_iterations && (iterations as f64) < k {
        let [a, b, c] = sample3(&mut rng, n);
        let Some(plane) = Plane::through(&points[a], &points[b], &points[c]) else {
            degenerate += 1;
            if degenerate >= max_skip {
                break;
            }
            continue;
        };
        let inliers = count(&plane);
        if best.is_none_or(|(_, most)| inliers > most) {
            best = Some((plane, inliers));
            let w = inliers as f64 / n as f64;
            let p_outlier = (1.0 - w.powi(3)).clamp(f64::EPSILON, 1.0 - f64::EPSILON);
            k = log_probability / p_outlier.ln();
        }
        iterations += 1;
    }
    let Some((model, _)) = best else {
        return Err(PerceptionError::NoPlane { degenerate });
    };
    let select = |plane: &Plane, out: &mut Vec<usize>| {
        out.clear();
        out.extend((0..n).filter(|&i| plane.signed_distance(&points[i]).abs() < threshold));
    };
    select(&model, model_inliers);
    // Least-squares refinement; keep the sampled model if the inliers are degenerate.
    let refined = pca::principal(model_inliers.iter().map(|&i| points[i]))
        .filter(|pc| pc.count >= 3)
        .map(|pc| Plane {
            normal: pc.normal,
            d: -pc.normal.dot(&pc.centroid.coords),
        })
        .unwrap_or(model)
        .facing_camera();
    select(&refined, &mut inliers);
    inliers.iter_mut().for_each(|i| *i = pixels[*i]);
    Ok(PlaneFit {
        plane: refined,
        inliers,
        iterations,
        degenerate,
    })
}

/// Three distinct indices below `n` (n ≥ 3), redrawn on repeats like PCL's sampler.
fn sample3(rng: &mut ChaCha8Rng, n: usize) -> [usize; 3] {
    let a = rng.random_range(0..n);
    let mut b = rng.random_range(0..n);
    while b == a {
        b = rng.random_range(0..n);
    }
    let mut c = rng.random_range(0..n);
    while c == a || c == b {
        c = rng.random_range(0..n);
    }
    [a, b, c]
}

#[cfg(test)]
mod tests;
