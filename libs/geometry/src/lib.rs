//! temper-geometry: the one door to parry3d. parry's shapes and queries work in f32 with glam
//! types; every API here speaks nalgebra f64 (`Point3`, `Vector3`, `Isometry3`), so no other
//! crate depends on parry3d or glamx.
//!
//! - [`Solid`] and [`PlacedSolid`]: a shape placed in a body frame, and that body at a world
//!   pose, for ray casts ([`RayHit`]), sweeps ([`SweepHit`]), penetration depths
//!   ([`Penetration`]) and bounding boxes. The simulator's scene and depth renderer use them.
//! - [`Collider`]: a shape for exact intersection tests with boxes (a cuboid, a ball, or a
//!   convex hull queried as its boundary mesh); grasp planning's feasibility filter uses it.
//! - [`ShapeError`] and [`QueryError`]: a shape that cannot be built, a query parry refuses.
//!
//! Conversions go through glamx's `nalgebra` feature (`Isometry3<f32>` ↔ `Pose3`) and
//! nalgebra's `convert-glam033` (`Vector3<f32>` ↔ `Vec3`). f32 is ample here: at 1–4 m it
//! resolves below a micrometre, far under the depth sensor's millimetre noise (science §1.8).

#![warn(missing_docs)]

mod collider;
mod convert;
mod error;
mod solid;

pub use collider::Collider;
pub use error::{QueryError, ShapeError};
pub use solid::{Penetration, PlacedSolid, RayHit, Solid, SweepHit};
