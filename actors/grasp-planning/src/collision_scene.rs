//! The static scene of science §2.5's feasibility filter: the table slab and the object, as
//! `temper-geometry` colliders in the table frame, and whether a finger cuboid touches either.
//!
//! A solid of revolution (the pin) is approximated by the convex hull of rings of its profile:
//! a convex over-approximation (the pin's neck is filled in), so a finger clear of it is clear
//! of the real pin. Hulls are queried exactly (see `temper_geometry::Collider`).

use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use temper_geometry::Collider;
use temper_protocol::s0_world::ObjectShape;

use crate::PlanError;

/// Half thickness of the table slab, m; its top face is the table plane z = 0 (raised by the
/// clearance).
const TABLE_HALF_THICKNESS_M: f32 = 0.05;
/// Half extent of the table slab in the table plane, centred under the object, m.
const TABLE_HALF_EXTENT_M: f32 = 1.0;
/// Points per ring when a solid of revolution is approximated by its convex hull.
const LATHE_RING_POINTS: usize = 24;

/// The object's shape for collision queries, table frame.
pub(crate) enum ObjectSolid {
    /// The convex hull of some points.
    Hull(Vec<Point3<f64>>),
    /// A known S0 shape with its base centre at this pose (z along the shape's axis).
    Known(ObjectShape, Isometry3<f64>),
}

/// The static scene of one object: table and object, in the table frame.
pub(crate) struct CollisionScene {
    table: Collider,
    object: Collider,
}

impl CollisionScene {
    /// The table slab (top at z = `clearance`, centred below `under`) and the object's solid.
    pub(crate) fn new(
        under: &Point3<f64>,
        clearance: f64,
        solid: &ObjectSolid,
    ) -> Result<Self, PlanError> {
        let half = Vector3::new(
            TABLE_HALF_EXTENT_M,
            TABLE_HALF_EXTENT_M,
            TABLE_HALF_THICKNESS_M,
        );
        // The slab's centre in f32 as parry takes it (every value below is exact in f32).
        let top = clearance as f32;
        let centre = Vector3::new(under.x as f32, under.y as f32, top - TABLE_HALF_THICKNESS_M);
        let table = Collider::cuboid(
            &half.cast::<f64>(),
            &Translation3::from(centre.cast::<f64>()).into(),
        );
        Ok(Self {
            table,
            object: object_solid(solid)?,
        })
    }

    /// Whether a cuboid (`half` extents, centred at `pose`, table frame) touches the table.
    pub(crate) fn box_hits_table(
        &self,
        half: &Vector3<f64>,
        pose: &Isometry3<f64>,
    ) -> Result<bool, PlanError> {
        self.table
            .hits_box(half, pose)
            .map_err(|_| PlanError::UnsupportedQuery("a finger cuboid and the table cuboid"))
    }

    /// Whether a cuboid (`half` extents, centred at `pose`, table frame) touches the object.
    pub(crate) fn box_hits_object(
        &self,
        half: &Vector3<f64>,
        pose: &Isometry3<f64>,
    ) -> Result<bool, PlanError> {
        self.object
            .hits_box(half, pose)
            .map_err(|_| PlanError::UnsupportedQuery("a finger cuboid and the object's shape"))
    }
}

fn object_solid(solid: &ObjectSolid) -> Result<Collider, PlanError> {
    match solid {
        ObjectSolid::Hull(points) => hull(points),
        ObjectSolid::Known(shape, base) => {
            let centre = |dz: f64| base * Translation3::new(0.0, 0.0, dz);
            match *shape {
                ObjectShape::Box { half } => {
                    Ok(Collider::cuboid(&Vector3::from(half), &centre(half[2])))
                }
                ObjectShape::Sphere { radius } => Ok(Collider::ball(radius, &centre(radius))),
                // The hull of the profile's rings: a convex over-approximation of the solid (the
                // pin's neck is filled in), so a clear finger is clear of the real pin.
                ObjectShape::Lathe { profile } => hull(&lathe_rings(profile, base)),
            }
        }
    }
}

/// The convex hull of `points`, or the plan's error for a hull without volume.
fn hull(points: &[Point3<f64>]) -> Result<Collider, PlanError> {
    Collider::hull(points).map_err(|_| PlanError::DegenerateHull {
        points: points.len(),
    })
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

#[cfg(test)]
mod tests {
    use super::*;
    use temper_protocol::s0_world::{BALL, CUBE, PIN};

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
    fn a_millimetre_gap_above_the_pins_hull_is_clear() {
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
