//! Solids for ray casts, sweeps and penetration: a parry shape placed in a body frame
//! ([`Solid`]), and that body at a world pose ([`PlacedSolid`]).

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d::bounding_volume::Aabb;
use parry3d::math::{Pose, Vector};
use parry3d::query::{self, Ray, ShapeCastOptions};
use parry3d::shape::{FeatureId, SharedShape};

use crate::ShapeError;
use crate::convert::{pose, vec32, vec64};

/// A ray's first hit on a solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Distance along the (unit) ray direction, m.
    pub distance: f64,
    /// parry's surface normal at the hit (faceted for meshes), world frame.
    pub normal: Vector3<f64>,
}

/// Two solids overlap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Penetration {
    /// How deep they overlap, m (≥ 0).
    pub depth: f64,
    /// Unit direction from the first solid toward the second (the push on the second), world.
    pub normal: Vector3<f64>,
    /// The deepest point on the second solid's surface, world, m.
    pub point: Point3<f64>,
}

/// A moving solid's first touch of a still one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepHit {
    /// Fraction of the travel done at the touch, 0..=1 (0: they overlapped from the start).
    pub fraction: f64,
    /// The touching point on the still solid, world, m.
    pub point: Point3<f64>,
    /// Unit normal from the moving solid toward the still one at the touch, world.
    pub normal: Vector3<f64>,
}

/// A parry shape with its placement inside a body frame (for example a cuboid whose centre
/// sits half its height above the body's base).
#[derive(Clone)]
pub struct Solid {
    shape: SharedShape,
    offset: Isometry3<f64>,
    mesh: bool,
}

impl std::fmt::Debug for Solid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Solid")
            .field("offset", &self.offset)
            .finish_non_exhaustive()
    }
}

impl Solid {
    /// A box with these half extents, its centre at `offset` in the body frame.
    pub fn cuboid(half: Vector3<f64>, offset: Isometry3<f64>) -> Self {
        let h = half.cast::<f32>();
        Self {
            shape: SharedShape::cuboid(h.x, h.y, h.z),
            offset,
            mesh: false,
        }
    }

    /// A ball of this radius, its centre at `offset` in the body frame.
    pub fn ball(radius: f64, offset: Isometry3<f64>) -> Self {
        Self {
            shape: SharedShape::ball(radius as f32),
            offset,
            mesh: false,
        }
    }

    /// A triangle mesh given in the body frame (triangles counter-clockwise seen from outside).
    pub fn trimesh(vertices: &[Point3<f64>], triangles: Vec<[u32; 3]>) -> Result<Self, ShapeError> {
        let v = vertices.iter().map(|p| vec32(&p.coords)).collect();
        let shape =
            SharedShape::trimesh(v, triangles).map_err(|e| ShapeError::Mesh(e.to_string()))?;
        Ok(Self {
            shape,
            offset: Isometry3::identity(),
            mesh: true,
        })
    }

    /// The convex hull of points given in the body frame.
    pub fn convex_hull(points: &[Point3<f64>]) -> Result<Self, ShapeError> {
        let v: Vec<Vector> = points.iter().map(|p| vec32(&p.coords)).collect();
        let shape = SharedShape::convex_hull(&v).ok_or(ShapeError::Hull(points.len()))?;
        Ok(Self {
            shape,
            offset: Isometry3::identity(),
            mesh: false,
        })
    }

    /// This solid with its body placed at `body_pose` (body → world), ready for queries.
    pub fn placed(&self, body_pose: &Isometry3<f64>) -> PlacedSolid<'_> {
        PlacedSolid {
            shape: &self.shape,
            pose: pose(&(body_pose * self.offset)),
            mesh: self.mesh,
        }
    }
}

/// A [`Solid`] at a world pose, with the pose converted once for many queries.
#[derive(Clone, Copy)]
pub struct PlacedSolid<'a> {
    shape: &'a SharedShape,
    pose: Pose,
    mesh: bool,
}

impl PlacedSolid<'_> {
    /// The first hit of the ray `origin + t·dir` (dir of unit length) for 0 ≤ t ≤ `max`, m.
    pub fn cast_ray(&self, origin: &Point3<f64>, dir: &Vector3<f64>, max: f64) -> Option<RayHit> {
        let o = origin.coords.cast::<f32>();
        let d = dir.cast::<f32>();
        self.cast_ray_f32([o.x, o.y, o.z], [d.x, d.y, d.z], max as f32)
    }

    /// [`Self::cast_ray`] in f32 (the renderer's loop): `dir` need not be of unit length, and
    /// the distance is then in units of it.
    ///
    /// A ray through a mesh edge can slip between its two triangles in f32 and report the far
    /// side from within (a back face); it is then cast again from an origin moved 10 µm aside.
    pub fn cast_ray_f32(&self, origin: [f32; 3], dir: [f32; 3], max: f32) -> Option<RayHit> {
        let (origin, dir) = (Vector::from_array(origin), Vector::from_array(dir));
        let mut hit = None;
        for attempt in 0..3u8 {
            // The aside vector costs a division: only retries need it.
            let from = match attempt {
                0 => origin,
                _ => origin + dir.any_orthonormal_vector() * 1e-5 * f32::from(attempt),
            };
            let ray = Ray::new(from, dir);
            hit = self
                .shape
                .cast_ray_and_get_normal(&self.pose, &ray, max, true);
            let back_face = self.mesh && hit.is_some_and(|h| h.feature == FeatureId::Face(1));
            if !back_face {
                break;
            }
        }
        hit.map(|h| RayHit {
            distance: f64::from(h.time_of_impact),
            normal: vec64(h.normal),
        })
    }

    /// Whether the ray hits the solid before `max` (cheaper than [`Self::cast_ray_f32`]).
    pub fn hits_ray_f32(&self, origin: [f32; 3], dir: [f32; 3], max: f32) -> bool {
        let (origin, dir) = (Vector::from_array(origin), Vector::from_array(dir));
        self.shape
            .intersects_ray(&self.pose, &Ray::new(origin, dir), max)
    }

    /// The world-axis-aligned bounding box (min corner, max corner), m.
    pub fn aabb(&self) -> (Point3<f64>, Point3<f64>) {
        let Aabb { mins, maxs } = self.shape.compute_aabb(&self.pose);
        (Point3::from(vec64(mins)), Point3::from(vec64(maxs)))
    }

    /// Moves this solid by `travel` (straight, no turn) and reports its first touch of `other`.
    pub fn sweep(&self, travel: &Vector3<f64>, other: &PlacedSolid<'_>) -> Option<SweepHit> {
        let options = ShapeCastOptions {
            max_time_of_impact: 1.0,
            compute_impact_geometry_on_penetration: true,
            ..ShapeCastOptions::default()
        };
        let hit = query::cast_shapes(
            &self.pose,
            vec32(travel),
            self.shape.as_ref(),
            &other.pose,
            Vector::ZERO,
            other.shape.as_ref(),
            options,
        )
        .ok()??;
        Some(SweepHit {
            fraction: f64::from(hit.time_of_impact),
            point: Point3::from(vec64(other.pose.transform_point(hit.witness2))),
            normal: vec64(self.pose.rotation * hit.normal1),
        })
    }

    /// How `other` overlaps this solid, if it does (None when apart or touching only).
    pub fn penetration(&self, other: &PlacedSolid<'_>) -> Option<Penetration> {
        let c = query::contact(
            &self.pose,
            self.shape.as_ref(),
            &other.pose,
            other.shape.as_ref(),
            0.0,
        )
        .ok()??;
        (c.dist < 0.0).then(|| Penetration {
            depth: f64::from(-c.dist),
            normal: vec64(c.normal1),
            point: Point3::from(vec64(c.point2)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_hits_a_raised_cuboid_on_its_face() {
        let s = Solid::cuboid(
            Vector3::new(0.5, 0.5, 0.5),
            Isometry3::translation(0.0, 0.0, 0.5),
        );
        let placed = s.placed(&Isometry3::translation(1.0, 0.0, 0.0));
        let hit = placed
            .cast_ray(&Point3::new(1.0, 0.0, 3.0), &-Vector3::z(), 10.0)
            .expect("hit");
        assert!((hit.distance - 2.0).abs() < 1e-6, "{hit:?}");
        assert!((hit.normal - Vector3::z()).norm() < 1e-6);
        let (lo, hi) = placed.aabb();
        assert!(
            (lo - Point3::new(0.5, -0.5, 0.0)).norm() < 1e-6
                && (hi - Point3::new(1.5, 0.5, 1.0)).norm() < 1e-6
        );
    }

    #[test]
    fn overlapping_balls_report_depth_and_push_direction() {
        let b = Solid::ball(1.0, Isometry3::identity());
        let a = b.placed(&Isometry3::identity());
        let c = b.placed(&Isometry3::translation(1.5, 0.0, 0.0));
        let p = a.penetration(&c).expect("overlap");
        assert!(
            (p.depth - 0.5).abs() < 1e-5 && (p.normal - Vector3::x()).norm() < 1e-5,
            "{p:?}"
        );
        assert!(
            a.penetration(&b.placed(&Isometry3::translation(3.0, 0.0, 0.0)))
                .is_none()
        );
    }

    #[test]
    fn a_swept_box_touches_a_ball_on_its_way() {
        let pad = Solid::cuboid(Vector3::new(0.01, 0.01, 0.01), Isometry3::identity());
        let ball = Solid::ball(0.05, Isometry3::identity());
        let b = ball.placed(&Isometry3::translation(0.0, 0.0, -0.2));
        let hit = pad
            .placed(&Isometry3::identity())
            .sweep(&Vector3::new(0.0, 0.0, -0.3), &b)
            .expect("touch");
        assert!((hit.fraction - 0.14 / 0.3).abs() < 5e-3, "{hit:?}");
        // GJK stops within a millimetre or two on a flat face meeting a curved one.
        assert!(
            (hit.normal + Vector3::z()).norm() < 1e-2 && (hit.point.z + 0.15).abs() < 1e-3,
            "{hit:?}"
        );
        assert!(
            pad.placed(&Isometry3::translation(0.2, 0.0, 0.0))
                .sweep(&Vector3::new(0.0, 0.0, -0.3), &b)
                .is_none()
        );
    }

    #[test]
    fn too_few_points_have_no_hull() {
        assert_eq!(
            Solid::convex_hull(&[Point3::origin()]).err(),
            Some(ShapeError::Hull(1))
        );
    }
}
