//! The S0 rig's world (SPEC §1–3): the table and one of the three objects as parry solids, a
//! physically motivated grasp model, a ray-cast depth renderer of the Xtion, and one trial's
//! state on the rig ([`RigState`]: object, tool, gripper, grasp RNG). Pure: no IPC.
//!
//! parry3d is used only through [`parry_glue`]; every public API speaks nalgebra f64.
//!
//! # What the geometry gives (SPEC §3 "The simulated objects")
//!
//! Measured by `calibration_tests` over an antipodal sampler (12 directions through the axis at
//! z_max − 5 mm, the centre-of-mass height and z_min + 5 mm) × 12 seeds, default
//! [`GraspConfig`] (`cargo test -p temper-simulator --release calibration_report -- --ignored
//! --nocapture` prints it):
//!
//! | object | top-down p | side p | failures |
//! |---|---|---|---|
//! | cube | ≈ 0.63 | ≈ 0.63 | nudged ≈ 0.3 cm (top-down), ≈ 1.5 cm (side); never topples |
//! | pin | ≈ 0.58 | ≈ 0.22 | toppled (centre of mass ≈ 6.5 cm) or slipped off the head |
//! | ball | 0 | 0 | every touch rolls it, ≈ 12 cm on average (5–17 cm) |
//!
//! Where this departs from SPEC's figures, the protocol's numbers decide it: the cube's p is
//! bounded by atan(μ = 0.6) = 31° of the 45° of misalignment a pair can have, and by pads 65 mm
//! apart meeting a 71 mm diagonal; a toppled 12 cm pin with its centre of mass at 4.5 cm lies
//! with it ≥ 4.6 cm away even on a frictionless table (6.5 cm on ours); pads slipping up the
//! pin's head press it into the table rather than knock it over.

pub mod camera;
pub mod contact;
pub mod depth_noise;
pub mod grasp;
pub mod grasp_config;
pub mod ground_truth;
pub mod lathe;
pub mod parry_glue;
pub mod present;
pub mod push;
pub mod render;
pub mod rig_config;
pub mod rig_state;
pub mod scene;
pub mod topple;

pub use camera::{CameraError, DepthCamera};
pub use grasp::{Approach, Grasp, GraspError, GraspOutcome, GraspReason, STANDOFF, simulate_grasp};
pub use grasp_config::{GraspConfig, GraspConfigError};
pub use ground_truth::{GroundTruth, ObjectTruth, Plane, centroid_of, ground_truth, table_plane};
pub use present::{PresentConfig, presented};
pub use push::ObjectMotion;
pub use render::{
    Frame, LABEL_NONE, LABEL_OBJECT0, LABEL_TABLE, RenderConfig, render, render_into,
};
pub use rig_config::RigConfig;
pub use rig_state::{GripperEvent, GripperMotion, RigState};
pub use scene::{
    Bodies, FingerPads, ObjectBody, SceneObject, TABLE, Table, presented_pose, upright_pose,
};

#[cfg(test)]
mod calibration_tests;
#[cfg(test)]
mod render_tests;
