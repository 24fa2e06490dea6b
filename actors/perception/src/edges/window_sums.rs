//! Window sums of one cluster's points in O(1) per window: a summed-area table (integral
//! image) of the count, x, y, z and the six products x², xy, xz, y², yz, z² of the cluster's
//! valid pixels over its bounding box, grown by the window radius.
//!
//! The covariance of a window then costs four table look-ups instead of a pass over its
//! (2r+1)² pixels. One-pass moments cancel badly far from the origin (the points are ~1 m
//! away), so the coordinates are taken relative to the cluster's centroid: the cluster is a few
//! cm across, and the table's totals stay small enough that a window's covariance keeps ~12
//! significant digits (checked against the two-pass window PCA in the tests).

use nalgebra::Vector3;

use crate::cloud::CloudView;

/// Moments of a set of points: count, Σx, Σy, Σz, Σx², Σxy, Σxz, Σy², Σyz, Σz².
type Moments = [f64; 10];

/// The summed-area table of one cluster; reusable across clusters and frames.
#[derive(Debug, Default, Clone)]
pub struct WindowSums {
    /// `(rows + 1) × (cols + 1)` prefix sums, row-major; row 0 and column 0 are zero.
    table: Vec<Moments>,
    /// First image row and column of the table's box.
    row0: usize,
    col0: usize,
    /// Rows and columns of the box.
    rows: usize,
    cols: usize,
    /// The reference point subtracted from every point (the cluster's centroid).
    origin: Vector3<f64>,
}

impl WindowSums {
    /// Builds the table for the valid pixels of `pixels` carrying `label`, for windows of
    /// radius `radius` around any of them.
    pub fn build(
        &mut self,
        cloud: CloudView<'_>,
        labels: &[u32],
        label: u32,
        pixels: &[usize],
        radius: usize,
    ) {
        let (w, h) = (cloud.width(), cloud.height());
        let mut bounds: Option<(usize, usize, usize, usize)> = None;
        let mut sum = Vector3::zeros();
        let mut count = 0usize;
        for &i in pixels {
            let (r, c) = (i / w, i % w);
            bounds = Some(match bounds {
                None => (r, r, c, c),
                Some((r0, r1, c0, c1)) => (r0.min(r), r1.max(r), c0.min(c), c1.max(c)),
            });
            if let Some(p) = cloud.valid(i) {
                sum += Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
                count += 1;
            }
        }
        self.origin = if count > 0 {
            sum / count as f64
        } else {
            Vector3::zeros()
        };
        let Some((r0, r1, c0, c1)) = bounds else {
            self.rows = 0;
            self.cols = 0;
            self.table.clear();
            return;
        };
        self.row0 = r0.saturating_sub(radius);
        self.col0 = c0.saturating_sub(radius);
        self.rows = (r1 + radius + 1).min(h) - self.row0;
        self.cols = (c1 + radius + 1).min(w) - self.col0;
        let stride = self.cols + 1;
        self.table.clear();
        self.table.resize((self.rows + 1) * stride, [0.0; 10]);
        let o = self.origin;
        for y in 0..self.rows {
            let mut acc: Moments = [0.0; 10];
            let image_row = (self.row0 + y) * w;
            for x in 0..self.cols {
                let j = image_row + self.col0 + x;
                if labels.get(j) == Some(&label)
                    && let Some(p) = cloud.valid(j)
                {
                    let (dx, dy, dz) = (
                        f64::from(p[0]) - o.x,
                        f64::from(p[1]) - o.y,
                        f64::from(p[2]) - o.z,
                    );
                    let m = [
                        1.0,
                        dx,
                        dy,
                        dz,
                        dx * dx,
                        dx * dy,
                        dx * dz,
                        dy * dy,
                        dy * dz,
                        dz * dz,
                    ];
                    acc.iter_mut().zip(m).for_each(|(a, v)| *a += v);
                }
                let (above, here) = (y * stride + x + 1, (y + 1) * stride + x + 1);
                let up = self.table[above];
                self.table[here] = std::array::from_fn(|k| up[k] + acc[k]);
            }
        }
    }

    /// The curvature λ₀/(λ₀+λ₁+λ₂) of the window of radius `radius` (the one given to
    /// [`Self::build`] or less) around image pixel `i`, `None` with fewer than `min_points`
    /// cluster points in it or `i` outside the table's box.
    pub fn curvature(
        &self,
        width: usize,
        height: usize,
        i: usize,
        radius: usize,
        min_points: usize,
    ) -> Option<f64> {
        let (r, c) = (i / width, i % width);
        let rows = r.saturating_sub(radius)..(r + radius + 1).min(height);
        let cols = c.saturating_sub(radius)..(c + radius + 1).min(width);
        if rows.start < self.row0
            || cols.start < self.col0
            || rows.end > self.row0 + self.rows
            || cols.end > self.col0 + self.cols
        {
            return None;
        }
        let (y0, y1) = (rows.start - self.row0, rows.end - self.row0);
        let (x0, x1) = (cols.start - self.col0, cols.end - self.col0);
        let stride = self.cols + 1;
        let (a, b) = (self.table[y1 * stride + x1], self.table[y0 * stride + x1]);
        let (cc, d) = (self.table[y1 * stride + x0], self.table[y0 * stride + x0]);
        let s: Moments = std::array::from_fn(|k| a[k] - b[k] - cc[k] + d[k]);
        // The count is a sum of ones: exact.
        let n = s[0];
        if n < min_points as f64 || n < 1.0 {
            return None;
        }
        let m = [s[1] / n, s[2] / n, s[3] / n];
        let cov = |k: usize, a: usize, b: usize| s[k] / n - m[a] * m[b];
        let cov = [
            cov(4, 0, 0),
            cov(5, 0, 1),
            cov(6, 0, 2),
            cov(7, 1, 1),
            cov(8, 1, 2),
            cov(9, 2, 2),
        ];
        Some(surface_curvature(cov))
    }
}

/// PCL's surface curvature λ₀/(λ₀+λ₁+λ₂) of the symmetric covariance
/// `[xx, xy, xz, yy, yz, zz]`, with the closed-form eigenvalues of a symmetric 3×3 matrix
/// (Smith 1961: the trigonometric solution of its characteristic cubic); 0 for a zero matrix.
pub fn surface_curvature(cov: [f64; 6]) -> f64 {
    let [xx, xy, xz, yy, yz, zz] = cov;
    let trace = xx + yy + zz;
    let off = xy * xy + xz * xz + yz * yz;
    let smallest = if off <= 0.0 {
        xx.min(yy).min(zz)
    } else {
        let q = trace / 3.0;
        let (a, b, c) = (xx - q, yy - q, zz - q);
        let p = ((a * a + b * b + c * c + 2.0 * off) / 6.0).sqrt();
        // det((A − qI)/p) / 2, within [−1, 1] up to rounding.
        let det = a * (b * c - yz * yz) - xy * (xy * c - yz * xz) + xz * (xy * yz - b * xz);
        let half_det = (det / (2.0 * p * p * p)).clamp(-1.0, 1.0);
        let phi = half_det.acos() / 3.0;
        q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos()
    };
    if trace > 0.0 {
        smallest.max(0.0) / trace
    } else {
        0.0
    }
}
