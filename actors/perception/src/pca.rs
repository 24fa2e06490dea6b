//! Principal components of a point set: the centroid and the eigen-decomposition of the
//! covariance, shared by the plane refinement (science §1.2) and the curvature of edges
//! (step 5).

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};

/// Centroid and covariance eigen-decomposition of a set of points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Principal {
    /// The mean point.
    pub centroid: Point3<f64>,
    /// Covariance eigenvalues, ascending (λ₀ ≤ λ₁ ≤ λ₂).
    pub eigenvalues: [f64; 3],
    /// Unit eigenvector of λ₀: the normal of the best-fit plane.
    pub normal: Vector3<f64>,
    /// Number of points.
    pub count: usize,
}

impl Principal {
    /// PCL's surface curvature λ₀ / (λ₀ + λ₁ + λ₂): 0 on a plane, at most 1/3.
    pub fn curvature(&self) -> f64 {
        let sum: f64 = self.eigenvalues.iter().sum();
        if sum > 0.0 {
            self.eigenvalues[0].max(0.0) / sum
        } else {
            0.0
        }
    }
}

/// The principal components of `points` (iterated twice: mean, then covariance about it, which
/// avoids the cancellation of a one-pass sum at ~1 m from the origin); `None` for no points or a
/// non-finite result.
pub fn principal<I>(points: I) -> Option<Principal>
where
    I: Iterator<Item = Point3<f64>> + Clone,
{
    let mut sum = Vector3::zeros();
    let mut count = 0usize;
    for p in points.clone() {
        sum += p.coords;
        count += 1;
    }
    if count == 0 {
        return None;
    }
    let centroid = Point3::from(sum / count as f64);
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p - centroid;
        cov += d * d.transpose();
    }
    cov /= count as f64;
    if !cov.iter().all(|v| v.is_finite()) {
        return None;
    }
    let eig = SymmetricEigen::new(cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let normal = eig.eigenvectors.column(order[0]).into_owned();
    let norm = normal.norm();
    if !norm.is_finite() || norm <= 0.0 {
        return None;
    }
    Some(Principal {
        centroid,
        eigenvalues: order.map(|i| eig.eigenvalues[i]),
        normal: normal / norm,
        count,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_points_give_their_normal_and_zero_curvature() {
        let n = Vector3::new(0.2, -0.3, 0.9).normalize();
        let u = n.cross(&Vector3::x()).normalize();
        let v = n.cross(&u);
        let origin = Point3::new(0.1, 0.2, 1.0);
        let pts: Vec<Point3<f64>> = (0..100)
            .map(|i| origin + u * f64::from(i % 10) * 0.01 + v * f64::from(i / 10) * 0.02)
            .collect();
        let pc = principal(pts.iter().copied()).unwrap();
        assert!(pc.normal.dot(&n).abs() > 1.0 - 1e-12);
        assert!(pc.curvature() < 1e-12);
        assert_eq!(pc.count, 100);
        let mean = pts.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / 100.0;
        assert!((pc.centroid.coords - mean).norm() < 1e-15);
    }

    #[test]
    fn isotropic_points_have_maximal_curvature() {
        let pts = [-1.0, 1.0].iter().flat_map(|&x| {
            [-1.0, 1.0]
                .iter()
                .flat_map(move |&y| [-1.0, 1.0].iter().map(move |&z| Point3::new(x, y, z)))
        });
        let pc = principal(pts).unwrap();
        assert!((pc.curvature() - 1.0 / 3.0).abs() < 1e-12);
        assert!(principal(std::iter::empty()).is_none());
    }
}
