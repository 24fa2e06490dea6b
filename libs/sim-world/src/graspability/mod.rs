//! The S0 rig's world (science §1–3): the table and one of the three objects as parry solids, a
//! physically motivated grasp model, a ray-cast depth renderer of the Xtion, and one trial's
//! state on the rig ([`RigState`]: object, tool, gripper, grasp RNG). Pure: no IPC.
//!
//! parry3d is used only through `temper-geometry`; every public API speaks nalgebra f64.
//!
//! # What the geometry gives (science §3.10)
//!
//! Measured by [`calibration`] over an antipodal sampler (12 directions through the axis at
//! z_max − 5 mm, the centre-of-mass height and z_min + 5 mm) × 12 seeds, default
//! [`GraspConfig`] (`cargo run -p temper-sim-world --release --example calibration_report`
//! prints it; `calibration_tests` holds the bands):
//!
//! | object | top-down p | side p | failures |
//! |---|---|---|---|
//! | cube | ≈ 0.63 | ≈ 0.63 | nudged ≈ 0.3 cm (top-down), ≈ 1.5 cm (side); never topples |
//! | pin | ≈ 0.58 | ≈ 0.22 | toppled (centre of mass ≈ 6.5 cm) or slipped off the head |
//! | ball | 0 | 0 | every touch rolls it, ≈ 12 cm on average (5–17 cm) |
//!
//! Where this departs from the figures of science §3.10, the protocol's numbers decide it: the
//! cube's p is bounded by atan(μ = 0.6) = 31° of the 45° of misalignment a pair can have, and by
//! pads 65 mm apart meeting a 71 mm diagonal; a toppled 12 cm pin with its centre of mass at 4.5 cm
//! lies with it ≥ 4.6 cm away even on a frictionless table (6.5 cm on ours); pads slipping up the
//! pin's head press it into the table rather than knock it over.

pub mod calibration;
pub mod camera;
pub mod config;
pub mod contact;
pub mod depth_noise;
pub mod grasp;
pub mod ground_truth;
pub mod lathe;
pub mod present;
pub mod push;
pub mod render;
pub mod rig_state;
pub mod scene;
pub mod topple;

pub use camera::{CameraError, DepthCamera};
pub use config::{GraspConfig, GraspConfigError, RigConfig, RigConfigError};
pub use grasp::{Approach, Grasp, GraspError, GraspOutcome, GraspReason, STANDOFF, simulate_grasp};
pub use ground_truth::{GroundTruth, ObjectTruth, Plane, centroid_of, ground_truth, table_plane};
pub use present::{PresentConfig, presented};
pub use push::ObjectMotion;
pub use render::{
    Frame, LABEL_NONE, LABEL_OBJECT0, LABEL_TABLE, RenderConfig, render, render_into,
};
pub use rig_state::{GripperEvent, GripperMotion, RigState, closed_count, open_count};
pub use scene::{
    Bodies, FingerPads, ObjectBody, SceneObject, TABLE, Table, presented_pose, upright_pose,
};
/// The error of building a solid (the objects' shapes), from `temper-geometry`.
pub use temper_geometry::ShapeError;

#[cfg(test)]
mod calibration_tests;
#[cfg(test)]
mod render_tests;
