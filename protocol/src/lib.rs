//! Every message type, service name and protocol version of temper. No I/O lives here.
//!
//! Two planes, as `DESIGN.md` lays out:
//! - the **data plane**: `#[repr(C)]` zero-copy types ([`gripper`], [`arm`], [`camera`],
//!   [`scene`], [`servo`]) that travel through iceoryx2 shared memory without serialization;
//! - the **control plane**: serde types ([`control`]) encoded with the one [`codec`] pair.
//!
//! Every service name carries [`PROTOCOL_VERSION`] (see [`topic`]), so two builds of different
//! versions never exchange bytes: they refuse each other with an error naming both versions.

#![warn(missing_docs)]

pub mod arm;
pub mod camera;
pub mod codec;
pub mod control;
pub mod frame;
pub mod grasp;
pub mod gripper;
pub mod header;
pub mod percept;
pub mod s0_record;
pub mod s0_scene;
pub mod s0_trial;
pub mod s0_world;
pub mod scene;
pub mod seconds;
pub mod seed;
pub mod servo;
pub mod smart_camera;
pub mod text;
pub mod topic;
pub mod wire;

pub use header::Header;
pub use seconds::{Seconds, SecondsError, SecondsOrZero};
pub use text::Reason;
pub use topic::{ControlTopic, Qos, Scope, Topic};

/// The protocol version of this build. Bump it whenever a message layout or meaning changes.
pub const PROTOCOL_VERSION: u32 = 6;

/// Re-exported so payload crates derive `ZeroCopySend` against the same iceoryx2.
#[cfg(feature = "ipc")]
pub use iceoryx2::prelude::ZeroCopySend;

/// What a data-plane payload must be: iceoryx2's `ZeroCopySend` with the `ipc` feature (the
/// runtime turns it on), nothing without it, so the pure crates that use these types build with
/// no IPC crate in their tree.
#[cfg(feature = "ipc")]
pub trait ZeroCopy: ZeroCopySend {}
#[cfg(feature = "ipc")]
impl<T: ZeroCopySend> ZeroCopy for T {}
/// What a data-plane payload must be: nothing without the `ipc` feature.
#[cfg(not(feature = "ipc"))]
pub trait ZeroCopy {}
#[cfg(not(feature = "ipc"))]
impl<T> ZeroCopy for T {}
