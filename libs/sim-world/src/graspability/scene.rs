//! The S0 scene as solids: the table, the three objects of `temper_protocol::s0_world` at a pose
//! on it, and the gripper's finger pads at a tool pose and opening.
//!
//! Frames: world = table frame (z up, table top z = 0). An **object frame** has its origin at
//! the centre of the object's base and z along its axis, so an upright object on the table has
//! a pose with z = 0 and only a yaw. The **tool frame** has its origin on the closing line,
//! midway between the pads; x is the closing line, z the approach direction (palm → fingertips),
//! y = z × x.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use temper_geometry::{PlacedSolid, ShapeError, Solid};
use temper_protocol::s0_world::{GRIPPER, ObjectKind, ObjectShape, ObjectSpec, PRESENT_AT};

use super::lathe;

/// Segments around the pin's mesh of revolution: the facet error is r·(1 − cos(π/48)) ≈ 0.2 % of
/// the radius, under 0.05 mm.
const LATHE_SEGMENTS: u32 = 48;

/// The table: a thin cuboid with its top at z = 0 (world), large enough to fill the camera's view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table {
    /// Centre of the top face (world x, y), m.
    pub center: [f64; 2],
    /// Half extents of the top face (x, y), m.
    pub half_extent: [f64; 2],
    /// Thickness, m.
    pub thickness: f64,
}

/// \[I\] The rig's table: 1.2 m × 1.6 m centred on the presented object, 2 cm thick.
pub const TABLE: Table = Table {
    center: [PRESENT_AT[0], PRESENT_AT[1] + 0.2],
    half_extent: [0.6, 0.8],
    thickness: 0.02,
};

impl Table {
    /// Whether the world point (x, y) lies on the table top.
    pub fn contains_xy(&self, x: f64, y: f64) -> bool {
        (x - self.center[0]).abs() <= self.half_extent[0]
            && (y - self.center[1]).abs() <= self.half_extent[1]
    }

    /// The table as a parry cuboid in the world frame.
    pub fn solid(&self) -> Solid {
        let half = Vector3::new(
            self.half_extent[0],
            self.half_extent[1],
            self.thickness / 2.0,
        );
        Solid::cuboid(
            half,
            Isometry3::translation(self.center[0], self.center[1], -self.thickness / 2.0),
        )
    }
}

/// One object's shapes: a mesh or primitive for rays and a convex solid for contact queries.
#[derive(Debug)]
pub struct ObjectBody {
    /// The object's physical description.
    pub spec: &'static ObjectSpec,
    ray: Solid,
    contact: Solid,
}

impl ObjectBody {
    /// Builds the shapes of `kind` (Box → cuboid, Sphere → ball, Lathe → mesh + convex hull).
    pub fn new(kind: ObjectKind) -> Result<Self, ShapeError> {
        let spec = kind.spec();
        let (ray, contact) = match spec.shape {
            ObjectShape::Box { half } => {
                let s = Solid::cuboid(
                    Vector3::from(half),
                    Isometry3::translation(0.0, 0.0, half[2]),
                );
                (s.clone(), s)
            }
            ObjectShape::Sphere { radius } => {
                let s = Solid::ball(radius, Isometry3::translation(0.0, 0.0, radius));
                (s.clone(), s)
            }
            ObjectShape::Lathe { profile } => {
                let (v, t) = lathe::mesh(profile, LATHE_SEGMENTS);
                (Solid::trimesh(&v, t)?, Solid::convex_hull(&v)?)
            }
        };
        Ok(Self { spec, ray, contact })
    }

    /// The exact shape used for ray casts (the pin's mesh keeps its neck).
    pub fn ray_solid(&self) -> &Solid {
        &self.ray
    }

    /// The convex shape used for contact queries with the finger pads.
    pub fn contact_solid(&self) -> &Solid {
        &self.contact
    }

    /// The centre of mass in the object frame.
    pub fn com_local(&self) -> Point3<f64> {
        Point3::new(0.0, 0.0, self.spec.com_height_m)
    }

    /// The smooth outward surface normal at a point on (or within a facet of) the surface,
    /// object frame: box faces, the sphere's radius, the lathe's profile (not the mesh facets).
    pub fn normal_local(&self, p: &Point3<f64>) -> Vector3<f64> {
        match self.spec.shape {
            ObjectShape::Box { half } => {
                let q = [p.x / half[0], p.y / half[1], (p.z - half[2]) / half[2]];
                let k = (0..3)
                    .max_by(|&a, &b| q[a].abs().total_cmp(&q[b].abs()))
                    .unwrap_or(2);
                let mut n = Vector3::zeros();
                n[k] = q[k].signum();
                n
            }
            ObjectShape::Sphere { radius } => (p - Point3::new(0.0, 0.0, radius)).normalize(),
            ObjectShape::Lathe { profile } => lathe::normal_at(profile, p),
        }
    }
}

/// The three bodies, built once.
#[derive(Debug, Clone)]
pub struct Bodies {
    cube: Arc<ObjectBody>,
    pin: Arc<ObjectBody>,
    ball: Arc<ObjectBody>,
}

impl Bodies {
    /// Builds the cube, pin and ball shapes.
    pub fn new() -> Result<Self, ShapeError> {
        Ok(Self {
            cube: Arc::new(ObjectBody::new(ObjectKind::Cube)?),
            pin: Arc::new(ObjectBody::new(ObjectKind::Pin)?),
            ball: Arc::new(ObjectBody::new(ObjectKind::Ball)?),
        })
    }

    /// The shared body of `kind`.
    pub fn get(&self, kind: ObjectKind) -> Arc<ObjectBody> {
        match kind {
            ObjectKind::Cube => self.cube.clone(),
            ObjectKind::Pin => self.pin.clone(),
            ObjectKind::Ball => self.ball.clone(),
        }
    }
}

/// An object at a pose (object frame → world).
#[derive(Debug, Clone)]
pub struct SceneObject {
    /// Its shapes.
    pub body: Arc<ObjectBody>,
    /// Object frame → world.
    pub pose: Isometry3<f64>,
}

impl SceneObject {
    /// The object's kind.
    pub fn kind(&self) -> ObjectKind {
        self.body.spec.kind
    }

    /// The ray-cast shape at the object's pose.
    pub fn ray_solid(&self) -> PlacedSolid<'_> {
        self.body.ray.placed(&self.pose)
    }

    /// The contact shape at the object's pose.
    pub fn contact_solid(&self) -> PlacedSolid<'_> {
        self.body.contact.placed(&self.pose)
    }

    /// The centre of mass, world.
    pub fn com(&self) -> Point3<f64> {
        self.pose * self.body.com_local()
    }

    /// The smooth outward normal at a world surface point, world.
    pub fn normal_at(&self, p: &Point3<f64>) -> Vector3<f64> {
        self.pose.rotation
            * self
                .body
                .normal_local(&self.pose.inverse_transform_point(p))
    }
}

/// An upright pose on the table: base centre at world (x, y, 0), turned by `yaw` about z.
pub fn upright_pose(x: f64, y: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(x, y, 0.0),
        UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
    )
}

/// The pose where the rig presents an object (science §2.5 reach; protocol PRESENT_AT), upright.
pub fn presented_pose() -> Isometry3<f64> {
    upright_pose(PRESENT_AT[0], PRESENT_AT[1], 0.0)
}

/// The two finger pads of GRIPPER as cuboids, tool frame: pad k's inner face at x = ∓opening/2,
/// its tip `contact_from_tip_m` beyond the closing line along +z, its palm end a finger length
/// behind the tip.
#[derive(Debug, Clone)]
pub struct FingerPads {
    solid: Solid,
    /// Tool frame → world for pad 0 (at −x) and pad 1 (at +x).
    pub poses: [Isometry3<f64>; 2],
    half: Vector3<f64>,
}

impl FingerPads {
    /// The pads at `tool` (tool → world), `opening` apart (clamped to 0..=max aperture).
    pub fn new(tool: &Isometry3<f64>, opening: f64, contact_from_tip_m: f64) -> Self {
        let g = GRIPPER;
        let half = Vector3::new(
            g.finger_thickness_m / 2.0,
            g.finger_width_m / 2.0,
            g.finger_length_m / 2.0,
        );
        let o = opening.clamp(0.0, g.max_aperture_m) / 2.0 + half.x;
        let z = contact_from_tip_m - half.z;
        let poses = [
            tool * Isometry3::translation(-o, 0.0, z),
            tool * Isometry3::translation(o, 0.0, z),
        ];
        Self {
            solid: Solid::cuboid(half, Isometry3::identity()),
            poses,
            half,
        }
    }

    /// Pad `k` (0 or 1) as a placed solid.
    pub fn pad(&self, k: usize) -> PlacedSolid<'_> {
        self.solid.placed(&self.poses[k.min(1)])
    }

    /// The lowest world z of either pad, m.
    pub fn lowest_z(&self) -> f64 {
        let mut lo = f64::INFINITY;
        for pose in &self.poses {
            for c in 0..8 {
                let s = |bit: usize| if c >> bit & 1 == 1 { 1.0 } else { -1.0 };
                let corner =
                    Point3::new(s(0) * self.half.x, s(1) * self.half.y, s(2) * self.half.z);
                lo = lo.min((pose * corner).z);
            }
        }
        lo
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objects_stand_on_the_table_top() {
        let bodies = Bodies::new().expect("shapes");
        for kind in ObjectKind::ALL {
            let o = SceneObject {
                body: bodies.get(kind),
                pose: presented_pose(),
            };
            let (lo, hi) = o.ray_solid().aabb();
            assert!(lo.z.abs() < 1e-6, "{kind:?} rests on z = 0: {lo}");
            assert!(
                (hi.z - kind.spec().height()).abs() < 1e-6,
                "{kind:?} height {hi}"
            );
        }
    }

    #[test]
    fn a_vertical_ray_hits_the_pin_top_and_normals_are_outward() {
        let bodies = Bodies::new().expect("shapes");
        let o = SceneObject {
            body: bodies.get(ObjectKind::Pin),
            pose: upright_pose(0.3, 0.0, 0.4),
        };
        let hit = o
            .ray_solid()
            .cast_ray(&Point3::new(0.3, 0.0, 1.0), &-Vector3::z(), 2.0)
            .expect("hit");
        assert!((1.0 - hit.distance - 0.12).abs() < 1e-5, "{hit:?}");
        let side = o
            .ray_solid()
            .cast_ray(&Point3::new(0.0, 0.0, 0.045), &Vector3::x(), 1.0)
            .expect("side");
        let p = Point3::new(side.distance, 0.0, 0.045);
        assert!(
            (0.3 - p.x - 0.019).abs() < 1e-4,
            "radius 19 mm at the COM height: {p}"
        );
        assert!(o.normal_at(&p).x < -0.9);
    }

    #[test]
    fn pads_straddle_the_closing_line() {
        let tool = Isometry3::from_parts(
            Translation3::new(0.3, 0.0, 0.03),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
        );
        let pads = FingerPads::new(&tool, 0.05, 0.005);
        let x0 = pads.poses[0].translation.x - 0.3;
        assert!(
            (x0 + 0.025 + GRIPPER.finger_thickness_m / 2.0).abs() < 1e-9,
            "{x0}"
        );
        // Top-down: z points down, so the tips are 5 mm below the closing line.
        assert!(
            (pads.lowest_z() - 0.025).abs() < 1e-9,
            "{}",
            pads.lowest_z()
        );
    }
}
