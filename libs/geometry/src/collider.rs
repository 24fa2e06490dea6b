//! Shapes for exact intersection tests with boxes: a cuboid, a ball, or a convex hull.
//!
//! A convex hull is **not** queried as a `ConvexPolyhedron`: parry 0.31's f32 GJK reports
//! intersections across millimetre gaps on hulls like the S0 pin's (a 1.5 mm gap came out as
//! "intersecting" at a "distance" of 4.2 mm; see the test `gjk_is_not_trusted_with_hulls`). The
//! hull is queried as the `TriMesh` of its boundary (cuboid–triangle SAT, exact) plus an f64
//! half-space test for a box whose centre lies inside it.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d::math::{Pose, Vector};
use parry3d::query;
use parry3d::shape::{Ball, Cuboid, Shape, TriMesh};
use parry3d::transformation;

use crate::convert::{pose, vec32};
use crate::{QueryError, ShapeError};

/// A hull thinner than this has no volume to collide with, m.
const MIN_HULL_THICKNESS_M: f64 = 1e-6;

/// A hull's boundary triangles and its faces' half-spaces (outward unit normal n and offset c:
/// inside iff n·x ≤ c for every face).
struct Hull {
    boundary: TriMesh,
    planes: Vec<(Vector3<f64>, f64)>,
}

/// A shape parry answers exactly: a primitive (SAT, point projection) or a convex hull.
enum Shaped {
    Primitive(Box<dyn Shape>, Pose),
    Hull(Box<Hull>),
}

/// A shape at a fixed pose, for intersection tests with boxes.
pub struct Collider(Shaped);

impl Collider {
    /// A box with these half extents, centred at `centre`.
    pub fn cuboid(half: &Vector3<f64>, centre: &Isometry3<f64>) -> Self {
        Self(Shaped::Primitive(
            Box::new(Cuboid::new(vec32(half))),
            pose(centre),
        ))
    }

    /// A ball of this radius, centred at `centre`.
    pub fn ball(radius: f64, centre: &Isometry3<f64>) -> Self {
        Self(Shaped::Primitive(
            Box::new(Ball::new(radius as f32)),
            pose(centre),
        ))
    }

    /// The convex hull of `points`; refused when they have no volume (all on a plane or a
    /// line, thinner than a micrometre) or parry finds no hull.
    pub fn hull(points: &[Point3<f64>]) -> Result<Self, ShapeError> {
        hull(points).map(|h| Self(Shaped::Hull(Box::new(h))))
    }

    /// Whether a box (`half` extents, centred at `centre`) touches this shape.
    pub fn hits_box(
        &self,
        half: &Vector3<f64>,
        centre: &Isometry3<f64>,
    ) -> Result<bool, QueryError> {
        let b = Cuboid::new(vec32(half));
        match &self.0 {
            Shaped::Primitive(shape, at) => {
                query::intersection_test(&pose(centre), &b, at, shape.as_ref())
                    .map(|i| i.intersecting)
                    .map_err(|_| QueryError)
            }
            Shaped::Hull(hull) => {
                let c = centre.translation.vector;
                if hull.planes.iter().all(|(n, off)| n.dot(&c) <= *off) {
                    return Ok(true);
                }
                query::intersection_test(&pose(centre), &b, &Pose::IDENTITY, &hull.boundary)
                    .map(|i| i.intersecting)
                    .map_err(|_| QueryError)
            }
        }
    }
}

/// The convex hull of `points` as boundary triangles and face half-spaces.
fn hull(points: &[Point3<f64>]) -> Result<Hull, ShapeError> {
    let degenerate = ShapeError::Hull(points.len());
    if thickness(points) < MIN_HULL_THICKNESS_M {
        return Err(degenerate);
    }
    let v: Vec<Vector> = points
        .iter()
        .map(|p| Vector::from(p.cast::<f32>()))
        .collect();
    let (vertices, triangles) =
        transformation::try_convex_hull(&v).map_err(|_| degenerate.clone())?;
    let corners: Vec<Point3<f64>> = vertices
        .iter()
        .map(|&q| Point3::<f32>::from(q).cast::<f64>())
        .collect();
    let inside = Point3::from(
        corners.iter().map(|p| p.coords).sum::<Vector3<f64>>() / corners.len().max(1) as f64,
    );
    let mut planes = Vec::with_capacity(triangles.len());
    for t in &triangles {
        let [a, b, c] = t.map(|i| corners[i as usize]);
        let Some(n) = (b - a).cross(&(c - a)).try_normalize(1e-12) else {
            continue;
        };
        // Orient outwards from an interior point; tolerate f32 rounding of the vertices.
        let n = if n.dot(&(a - inside)) < 0.0 { -n } else { n };
        planes.push((n, n.dot(&a.coords) + 1e-7));
    }
    let boundary = TriMesh::new(vertices, triangles).map_err(|_| degenerate.clone())?;
    if planes.len() < 4 {
        return Err(degenerate);
    }
    Ok(Hull { boundary, planes })
}

/// How far the points extend out of the plane of their widest triangle, m (0 when they lie on
/// a plane or a line).
fn thickness(points: &[Point3<f64>]) -> f64 {
    let Some(&p0) = points.first() else {
        return 0.0;
    };
    let farthest = |f: &dyn Fn(&Point3<f64>) -> f64| {
        points.iter().copied().max_by(|a, b| f(a).total_cmp(&f(b)))
    };
    let Some(p1) = farthest(&|p| (p - p0).norm()) else {
        return 0.0;
    };
    let Some(axis) = (p1 - p0).try_normalize(1e-12) else {
        return 0.0;
    };
    let off_line = |p: &Point3<f64>| (p - p0).cross(&axis).norm();
    let Some(p2) = farthest(&off_line) else {
        return 0.0;
    };
    let Some(normal) = (p1 - p0).cross(&(p2 - p0)).try_normalize(1e-18) else {
        return 0.0;
    };
    points
        .iter()
        .map(|p| (p - p0).dot(&normal).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use nalgebra::Translation3;
    use temper_protocol::s0_world::PIN_PROFILE;

    use super::*;

    fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        Translation3::new(x, y, z).into()
    }

    /// The pin's profile as rings of 24 points, its base at (0.3, 0, 0).
    fn pin_rings() -> Vec<Point3<f64>> {
        let mut points = Vec::new();
        for &(h, r) in PIN_PROFILE {
            for k in 0..24 {
                let a = std::f64::consts::TAU * k as f64 / 24.0;
                points.push(Point3::new(0.3 + r * a.cos(), r * a.sin(), h));
            }
        }
        points
    }

    #[test]
    fn gjk_is_not_trusted_with_hulls() {
        // The pin's hull, and a 2 mm cube 1.5 mm above its top face (z = 0.12).
        let half = Vector3::new(0.001, 0.001, 0.001);
        let hull = Collider::hull(&pin_rings()).unwrap();
        assert!(!hull.hits_box(&half, &at(0.3, 0.0, 0.1225)).unwrap());
        assert!(hull.hits_box(&half, &at(0.3, 0.0, 0.1205)).unwrap());
        // parry's GJK on the same hull as a ConvexPolyhedron says "intersecting": the reason for
        // the TriMesh route. If this starts failing, parry fixed it and the route may be simplified.
        let pts: Vec<Vector> = pin_rings()
            .iter()
            .map(|p| Vector::from(p.cast::<f32>()))
            .collect();
        let poly = parry3d::shape::ConvexPolyhedron::from_convex_hull(&pts).unwrap();
        let gjk = query::intersection_test(
            &Pose::translation(0.3, 0.0, 0.1225),
            &Cuboid::new(vec32(&half)),
            &Pose::IDENTITY,
            &poly,
        );
        assert!(gjk.unwrap().intersecting);
    }

    #[test]
    fn a_box_wholly_inside_the_hull_hits_it() {
        let hull = Collider::hull(&pin_rings()).unwrap();
        let half = Vector3::new(0.002, 0.002, 0.002);
        assert!(hull.hits_box(&half, &at(0.3, 0.0, 0.03)).unwrap());
    }

    #[test]
    fn primitives_touch_a_box_at_their_surface() {
        let half = Vector3::new(0.01, 0.01, 0.01);
        let ball = Collider::ball(0.05, &at(0.0, 0.0, 0.0));
        assert!(ball.hits_box(&half, &at(0.0, 0.0, 0.059)).unwrap());
        assert!(!ball.hits_box(&half, &at(0.0, 0.0, 0.061)).unwrap());
        let slab = Collider::cuboid(&Vector3::new(1.0, 1.0, 0.05), &at(0.0, 0.0, -0.05));
        assert!(slab.hits_box(&half, &at(0.5, 0.0, 0.009)).unwrap());
        assert!(!slab.hits_box(&half, &at(0.5, 0.0, 0.011)).unwrap());
    }

    #[test]
    fn a_flat_hull_is_degenerate() {
        let flat = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.1, 0.0, 0.0),
            Point3::new(0.0, 0.1, 0.0),
            Point3::new(0.1, 0.1, 0.0),
        ];
        assert_eq!(Collider::hull(&flat).err(), Some(ShapeError::Hull(4)));
    }
}
