//! S1 (the coin paper) in the camera: the smart camera's UDP link ([`SmartCameraLink`], over
//! the [`UdpConfig`] section), its receiver thread and the board its readings are posted to,
//! and the coin detection a request is answered with.

pub mod board;
pub mod config;
pub mod detection;
pub mod link;
pub mod receiver;

pub use config::{Mode, UdpConfig, UdpConfigError, UdpSettings};
pub use link::{LinkError, NoAnswer, SmartCameraLink};
