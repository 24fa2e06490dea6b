//! The one door to parry3d (f32, glam types): the table, the object and the finger cuboids as
//! parry shapes, and the intersection tests SPEC §2's feasibility filter asks for.
//!
//! Everything outside this module speaks nalgebra f64; conversions go through glamx's
//! `nalgebra` feature (`Isometry3<f32>` → `Pose3`) and nalgebra's `convert-glam033`
//! (`Point3<f32>` → `Vec3`).
//!
//! A convex hull is **not** queried as a `ConvexPolyhedron`: parry 0.31's f32 GJK reports
//! intersections across millimetre gaps on hulls like the pin's (a 1.5 mm gap came out as
//! "intersecting" at a "distance" of 4.2 mm; see the test `gjk_is_not_trusted_with_hulls`). The
//! hull is queried as the `TriMesh` of its boundary (cuboid–triangle SAT, exact) plus an f64
//! half-space test for a finger wholly inside it.

use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use parry3d::math::{Pose, Vector};
use parry3d::query;
use parry3d::shape::{Ball, Cuboid, Shape, TriMesh};
use parry3d::transformation;
use temper_protocol::s0_world::ObjectShape;

use crate::PlanError;

/// Half thickness of the table slab, m; its top face is the table plane z = 0 (raised by the
/// clearance).
const TABLE_HALF_THICKNESS_M: f32 = 0.05;
/// Half extent of the table slab in the table plane, centred under the object, m.
const TABLE_HALF_EXTENT_M: f32 = 1.0;
/// Points per ring when a solid of revolution is approximated by its convex hull.
const LATHE_RING_POINTS: usize = 24;
/// A hull thinner than this has no volume to collide with, m.
const MIN_HULL_THICKNESS_M: f64 = 1e-6;

/// The object's shape for collision queries, table frame.
pub(crate) enum ObjectSolid {
    /// The convex hull of some points.
    Hull(Vec<Point3<f64>>),
    /// A known S0 shape with its base centre at this pose (z along the shape's axis).
    Known(ObjectShape, Isometry3<f64>),
}

/// A hull's boundary triangles and its faces' half-spaces (outward unit normal n and offset c:
/// inside iff n·x ≤ c for every face).
struct Hull {
    boundary: TriMesh,
    planes: Vec<(Vector3<f64>, f64)>,
}

/// The object as a shape parry answers exactly: a cuboid or ball (SAT, point projection) or a hull.
enum Solid {
    Primitive(Box<dyn Shape>, Pose),
    Hull(Box<Hull>),
}

/// The static scene of one object: table and object, as parry shapes in the table frame.
pub(crate) struct CollisionScene {
    table: Cuboid,
    table_pose: Pose,
    object: Solid,
}

impl CollisionScene {
    /// The table slab (top at z = `clearance`, centred below `under`) and the object's solid.
    pub(crate) fn new(
        under: &Point3<f64>,
        clearance: f64,
        solid: &ObjectSolid,
    ) -> Result<Self, PlanError> {
        let table = Cuboid::new(Vector::new(
            TABLE_HALF_EXTENT_M,
            TABLE_HALF_EXTENT_M,
            TABLE_HALF_THICKNESS_M,
        ));
        let top = clearance as f32;
        let table_pose =
            Pose::translation(under.x as f32, under.y as f32, top - TABLE_HALF_THICKNESS_M);
        Ok(Self {
            table,
            table_pose,
            object: object_solid(solid)?,
        })
    }

    /// Whether a cuboid (`half` extents, centred at `pose`, table frame) touches the table.
    pub(crate) fn box_hits_table(
        &self,
        half: &Vector3<f64>,
        pose: &Isometry3<f64>,
    ) -> Result<bool, PlanError> {
        let b = Cuboid::new(vector(half));
        query::intersection_test(&to_pose(pose), &b, &self.table_pose, &self.table)
            .map(|i| i.intersecting)
            .map_err(|_| PlanError::UnsupportedQuery("a finger cuboid and the table cuboid"))
    }

    /// Whether a cuboid (`half` extents, centred at `pose`, table frame) touches the object.
    pub(crate) fn box_hits_object(
        &self,
        half: &Vector3<f64>,
        pose: &Isometry3<f64>,
    ) -> Result<bool, PlanError> {
        let b = Cuboid::new(vector(half));
        let unsupported = |_| PlanError::UnsupportedQuery("a finger cuboid and the object's shape");
        match &self.object {
            Solid::Primitive(shape, at) => {
                query::intersection_test(&to_pose(pose), &b, at, shape.as_ref())
                    .map(|i| i.intersecting)
                    .map_err(unsupported)
            }
            Solid::Hull(hull) => {
                let centre = pose.translation.vector;
                if hull.planes.iter().all(|(n, c)| n.dot(&centre) <= *c) {
                    return Ok(true);
                }
                query::intersection_test(&to_pose(pose), &b, &Pose::IDENTITY, &hull.boundary)
                    .map(|i| i.intersecting)
                    .map_err(unsupported)
            }
        }
    }
}

fn object_solid(solid: &ObjectSolid) -> Result<Solid, PlanError> {
    match solid {
        ObjectSolid::Hull(points) => Ok(Solid::Hull(Box::new(hull(points)?))),
        ObjectSolid::Known(shape, base) => {
            let centre = |dz: f64| to_pose(&(base * Translation3::new(0.0, 0.0, dz)));
            match *shape {
                ObjectShape::Box { half } => Ok(Solid::Primitive(
                    Box::new(Cuboid::new(vector(&Vector3::from(half)))),
                    centre(half[2]),
                )),
                ObjectShape::Sphere { radius } => Ok(Solid::Primitive(
                    Box::new(Ball::new(radius as f32)),
                    centre(radius),
                )),
                // The hull of the profile's rings: a convex over-approximation of the solid (the
                // pin's neck is filled in), so a clear finger is clear of the real pin.
                ObjectShape::Lathe { profile } => {
                    Ok(Solid::Hull(Box::new(hull(&lathe_rings(profile, base))?)))
                }
            }
        }
    }
}

/// Rings of [`LATHE_RING_POINTS`] points at each (height, radius) of a lathe profile.
fn lathe_rings(profile: &[(f64, f64)], base: &Isometry3<f64>) -> Vec<Point3<f64>> {
    let mut points = Vec::with_capacity(profile.len() * LATHE_RING_POINTS);
    for &(h, r) in profile {
        for k in 0..LATHE_RING_POINTS {
            let a = std::f64::consts::TAU * k as f64 / LATHE_RING_POINTS as f64;
            points.push(base * Point3::new(r * a.cos(), r * a.sin(), h));
        }
    }
    points
}

/// The convex hull of `points` as boundary triangles and face half-spaces.
fn hull(points: &[Point3<f64>]) -> Result<Hull, PlanError> {
    let degenerate = PlanError::DegenerateHull {
        points: points.len(),
    };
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

fn to_pose(iso: &Isometry3<f64>) -> Pose {
    Pose::from(iso.cast::<f32>())
}

fn vector(v: &Vector3<f64>) -> Vector {
    Vector::from(v.cast::<f32>())
}

#[cfg(test)]
mod tests {
    use super::*;
    use temper_protocol::s0_world::{BALL, CUBE, PIN, PIN_PROFILE};

    fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        Translation3::new(x, y, z).into()
    }

    #[test]
    fn the_table_top_is_z_zero() {
        let scene = CollisionScene::new(
            &Point3::new(0.3, 0.0, 0.0),
            0.0,
            &ObjectSolid::Known(CUBE.shape, at(0.3, 0.0, 0.0)),
        )
        .unwrap();
        let half = Vector3::new(0.004, 0.009, 0.02);
        assert!(scene.box_hits_table(&half, &at(0.5, 0.0, 0.019)).unwrap());
        assert!(!scene.box_hits_table(&half, &at(0.5, 0.0, 0.021)).unwrap());
        // A clearance raises the slab.
        let raised = CollisionScene::new(
            &Point3::new(0.3, 0.0, 0.0),
            0.005,
            &ObjectSolid::Known(CUBE.shape, at(0.3, 0.0, 0.0)),
        )
        .unwrap();
        assert!(raised.box_hits_table(&half, &at(0.5, 0.0, 0.024)).unwrap());
        assert!(!raised.box_hits_table(&half, &at(0.5, 0.0, 0.026)).unwrap());
    }

    #[test]
    fn known_shapes_stand_on_their_base() {
        let half = Vector3::new(0.001, 0.001, 0.001);
        for spec in [CUBE, BALL, PIN] {
            let scene = CollisionScene::new(
                &Point3::new(0.3, 0.0, 0.0),
                0.0,
                &ObjectSolid::Known(spec.shape, at(0.3, 0.0, 0.0)),
            )
            .unwrap();
            assert!(
                scene
                    .box_hits_object(&half, &at(0.3, 0.0, 0.5 * spec.height()))
                    .unwrap(),
                "{:?} inside",
                spec.kind
            );
            assert!(
                !scene
                    .box_hits_object(&half, &at(0.3, 0.0, spec.height() + 0.003))
                    .unwrap(),
                "{:?} above",
                spec.kind
            );
            assert!(
                !scene.box_hits_object(&half, &at(0.3, 0.0, -0.003)).unwrap(),
                "{:?} below",
                spec.kind
            );
        }
    }

    #[test]
    fn gjk_is_not_trusted_with_hulls() {
        // The pin's hull, and a 2 mm cube 1.5 mm above its top face (z = 0.12).
        let scene = CollisionScene::new(
            &Point3::new(0.3, 0.0, 0.0),
            0.0,
            &ObjectSolid::Known(PIN.shape, at(0.3, 0.0, 0.0)),
        )
        .unwrap();
        let half = Vector3::new(0.001, 0.001, 0.001);
        assert!(!scene.box_hits_object(&half, &at(0.3, 0.0, 0.1225)).unwrap());
        assert!(scene.box_hits_object(&half, &at(0.3, 0.0, 0.1205)).unwrap());
        // parry's GJK on the same hull as a ConvexPolyhedron says "intersecting": the reason for
        // the TriMesh route. If this starts failing, parry fixed it and the route may be simplified.
        let pts: Vec<Vector> = lathe_rings(PIN_PROFILE, &at(0.3, 0.0, 0.0))
            .iter()
            .map(|p| Vector::from(p.cast::<f32>()))
            .collect();
        let poly = parry3d::shape::ConvexPolyhedron::from_convex_hull(&pts).unwrap();
        let gjk = query::intersection_test(
            &Pose::translation(0.3, 0.0, 0.1225),
            &Cuboid::new(vector(&half)),
            &Pose::IDENTITY,
            &poly,
        );
        assert!(gjk.unwrap().intersecting);
    }

    #[test]
    fn a_finger_wholly_inside_the_hull_collides() {
        let scene = CollisionScene::new(
            &Point3::new(0.3, 0.0, 0.0),
            0.0,
            &ObjectSolid::Known(PIN.shape, at(0.3, 0.0, 0.0)),
        )
        .unwrap();
        assert!(
            scene
                .box_hits_object(&Vector3::new(0.002, 0.002, 0.002), &at(0.3, 0.0, 0.03))
                .unwrap()
        );
    }

    #[test]
    fn a_flat_hull_is_degenerate() {
        let flat = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.1, 0.0, 0.0),
            Point3::new(0.0, 0.1, 0.0),
            Point3::new(0.1, 0.1, 0.0),
        ];
        assert!(matches!(
            CollisionScene::new(&Point3::origin(), 0.0, &ObjectSolid::Hull(flat)),
            Err(PlanError::DegenerateHull { points: 4 })
        ));
    }
}
