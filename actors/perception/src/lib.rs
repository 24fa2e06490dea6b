//! temper-perception: S0 perception (science §1): one organized depth frame in, the table and
//! each object's centre of mass μ and edge cloud H out, and the displacement ‖O_v‖ between two
//! frames. The pipeline is pure (no I/O besides the PCD file helpers); [`run`] is the actor
//! shell that perceives each camera frame in place from shared memory and publishes its
//! percept and edge clouds ([`actor`]).
//!
//! # Pipeline ([`perceive`])
//! 1. An organized cloud, `&[[f32; 3]]` row-major with width and height, camera optical frame,
//!    NaN for invalid pixels ([`cloud`]); borrowed, so a shared-memory frame is not copied.
//! 2. The table: RANSAC with PCL `SACSegmentation` semantics, fixed seed ([`ransac`]).
//! 3. Objects: organized connected components of the non-table points ([`components`]).
//! 4. μ: the centroid of each cluster ([`scene`]).
//! 5. H: occluding and high-curvature edge pixels of each cluster ([`edges`]).
//! 6. ‖O_v‖ = ‖μ_after − μ_before‖ in cm ([`displacement_cm`]).
//!
//! Positions are reported in a table frame ([`table_frame`]: z up along the table normal,
//! origin on the table under the centroid of its visible part, x along the camera's view
//! direction), valid for any camera pose. Every parameter is in [`PerceptionConfig`] with the
//! defaults of science §1; [`describe()`] prints a scene for the CLI.
//!
//! # Files
//! [`pcd`] reads and writes PCL's PCD v0.7 (ascii, binary, binary_compressed) with its own
//! [`lzf`] codec: both are the `temper-pcd` crate, re-exported here, which the camera's PCD
//! replay source uses too.

#![warn(missing_docs)]

pub mod actor;
pub mod cloud;
pub mod components;
pub mod config;
pub mod describe;
pub mod edges;
pub mod error;
pub use temper_pcd::lzf;
mod pca;
pub use temper_pcd::format as pcd;
pub mod ransac;
pub mod scene;
#[cfg(test)]
mod synthetic;
pub mod table_frame;

pub use actor::run;
pub use cloud::{CloudView, OrganizedCloud};
pub use config::PerceptionConfig;
pub use describe::describe;
pub use error::PerceptionError;
pub use scene::{
    ObjectPercept, Perceiver, Scene, TablePlane, corresponding, displacement_cm, nearest_object,
    perceive,
};
