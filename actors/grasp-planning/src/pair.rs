//! A grasp pair ρ = [p1, p2] and its orientation φ_ρ (science §2.4).

use std::f64::consts::PI;

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// Which of Algorithm 1's three reference heights produced a pair (science §2.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Reference {
    /// The top height z_max (inset downwards).
    Top,
    /// The bottom height z_min (inset upwards).
    Bottom,
    /// The centroid's height μ_z.
    Centre,
}

impl Reference {
    /// The three references, in the paper's order (z_max, z_min, μ_z).
    pub const ALL: [Reference; 3] = [Self::Top, Self::Bottom, Self::Centre];
}

/// A candidate grasp: two edge points the fingers close on, table frame.
///
/// Invariants (kept by [`GraspPair::new`], checked by the fixture loader): `p1 → p2` points
/// along the orientation, i.e. `atan2(p2_y − p1_y, p2_x − p1_x) = phi` up to rounding, with
/// `phi ∈ [0, π)`; `midpoint = (p1 + p2)/2`; `width = ‖p1 − p2‖`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspPair {
    /// The first contact point, table frame, m.
    pub p1: Point3<f64>,
    /// The second contact point, table frame, m.
    pub p2: Point3<f64>,
    /// The point halfway between them, table frame, m.
    pub midpoint: Point3<f64>,
    /// ‖p1 − p2‖, m.
    pub width: f64,
    /// φ_ρ = atan2(p2_y − p1_y, p2_x − p1_x) wrapped to [0, π), rad (science §2.4).
    pub phi: f64,
    /// The reference height whose cross-section produced the pair.
    pub reference: Reference,
}

impl GraspPair {
    /// The pair of two points, ordered so that p1 → p2 points along φ ∈ [0, π).
    pub fn new(a: Point3<f64>, b: Point3<f64>, reference: Reference) -> Self {
        let axis = orientation(&a, &b);
        // Order by the sign along the wrapped axis, not by the raw angle, so that an angle that
        // rounds across ±π still gives p1 → p2 along +axis; then φ from the ordered points, so
        // that (a, b) and (b, a) give the same bits.
        let along = (b.x - a.x) * axis.cos() + (b.y - a.y) * axis.sin();
        let (p1, p2) = if along >= 0.0 { (a, b) } else { (b, a) };
        let phi = orientation(&p1, &p2);
        Self {
            p1,
            p2,
            midpoint: nalgebra::center(&p1, &p2),
            width: (p2 - p1).norm(),
            phi,
            reference,
        }
    }

    /// The closing line's unit direction in the table plane: (cos φ, sin φ, 0).
    pub fn axis(&self) -> Vector3<f64> {
        Vector3::new(self.phi.cos(), self.phi.sin(), 0.0)
    }

    /// The exact identity of the pair's two points (bit patterns), for deduplication.
    pub(crate) fn key(&self) -> [u64; 6] {
        let (a, b) = (self.p1, self.p2);
        [a.x, a.y, a.z, b.x, b.y, b.z].map(f64::to_bits)
    }
}

/// science §2.4: φ_ρ = atan2(p2_y − p1_y, p2_x − p1_x) wrapped to [0, π) (an unordered pair's
/// closing line has no sign).
pub fn orientation(p1: &Point3<f64>, p2: &Point3<f64>) -> f64 {
    wrap_half_turn((p2.y - p1.y).atan2(p2.x - p1.x))
}

/// An angle wrapped to [0, π); −0 becomes +0 and a value that rounds up to π becomes 0.
pub fn wrap_half_turn(angle: f64) -> f64 {
    let phi = angle.rem_euclid(PI);
    if phi >= PI || phi == 0.0 { 0.0 } else { phi }
}

/// The absolute difference of two angles, in [0, π].
pub(crate) fn angle_between(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > PI { std::f64::consts::TAU - d } else { d }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_is_wrapped_and_sign_free() {
        let o = Point3::origin();
        assert_eq!(orientation(&o, &Point3::new(1.0, 0.0, 0.0)), 0.0);
        assert_eq!(orientation(&o, &Point3::new(-1.0, 0.0, 0.0)), 0.0);
        assert_eq!(
            orientation(&o, &Point3::new(-1.0, -0.0, 0.0)).to_bits(),
            0.0f64.to_bits()
        );
        assert!((orientation(&o, &Point3::new(0.0, -1.0, 0.0)) - PI / 2.0).abs() < 1e-15);
        assert!((orientation(&o, &Point3::new(-1.0, -1.0, 0.0)) - PI / 4.0).abs() < 1e-15);
        assert!((orientation(&o, &Point3::new(1.0, -1.0, 0.0)) - 3.0 * PI / 4.0).abs() < 1e-15);
        assert_eq!(wrap_half_turn(-1e-18), 0.0);
        // A line that rounds across −π still runs p1 → p2 along +x.
        let pair = GraspPair::new(o, Point3::new(-1.0, -1e-18, 0.0), Reference::Top);
        assert!((0.0..1e-15).contains(&pair.phi), "{}", pair.phi);
        assert!(pair.p2.x > pair.p1.x);
    }

    #[test]
    fn new_orders_the_points_along_phi() {
        let a = Point3::new(0.3, 0.0, 0.02);
        let b = Point3::new(0.28, -0.02, 0.02);
        let pair = GraspPair::new(a, b, Reference::Centre);
        assert_eq!((pair.p1, pair.p2), (b, a));
        assert!((pair.phi - PI / 4.0).abs() < 1e-12);
        let d = pair.p2 - pair.p1;
        assert!((d.y.atan2(d.x) - pair.phi).abs() < 1e-12);
        assert!((pair.width - 0.02 * 2f64.sqrt()).abs() < 1e-15);
        assert!((pair.midpoint - Point3::new(0.29, -0.01, 0.02)).norm() < 1e-15);
        assert_eq!(GraspPair::new(b, a, Reference::Centre), pair);
    }

    #[test]
    fn angle_between_wraps() {
        assert!((angle_between(0.1, -0.1) - 0.2).abs() < 1e-15);
        assert!((angle_between(PI - 0.05, -PI + 0.05) - 0.1).abs() < 1e-12);
    }
}
