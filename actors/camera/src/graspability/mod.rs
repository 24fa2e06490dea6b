//! S0 (the graspability paper) in the camera: depth frames on request from one of two sources
//! ([`DepthSource`]), rendered from the simulator's world ([`sim`], over `temper-sim-world`'s
//! renderer) or replayed from recorded PCD files ([`pcd`] over [`replay`], paced by [`pacing`]
//! through a [`playlist`]); their configurations are in [`config`].

pub mod config;
pub mod depth_source;
pub mod pacing;
pub mod pcd;
pub mod playlist;
pub mod replay;
pub mod sim;

pub use config::{DepthConfig, PcdReplayConfig, ReplayConfigError, ReplaySettings};
pub use depth_source::{CaptureError, DepthSource, DepthSourceError};
pub use replay::{Replay, ReplayError, ReplayFrame, load_frame};
pub use sim::{DepthError, SimDepth};
