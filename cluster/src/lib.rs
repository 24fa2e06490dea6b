//! The control plane between hosts.
//!
//! A lab runs one orchestrator and one `temper agent` per rig PC or compute box. A rig lives
//! whole on one host, its actors on that host's iceoryx2; only the control plane crosses hosts:
//! registration, "start these processes", exits, heartbeats, records, checkpoints, leases. That
//! traffic rides zenoh (the transport ROS 2's rmw_zenoh and dora-rs use between machines) in peer
//! mode with explicit endpoints and no scouting.
//!
//! - [`settings`]: the `[cluster]` section of an experiment file and an agent's endpoints.
//! - [`session`]: a zenoh session opened from those settings, and nothing else.
//! - [`keys`]: every key expression, under one lab's namespace.
//! - [`credentials`] and [`refusals`]: the lab's user-password file, and zenoh's refusals of
//!   peers without it, tapped from its log.
//! - [`wire`]: the messages, each framed with a magic and the protocol version, so a peer of
//!   another version is refused with both versions named instead of misread.

#![warn(missing_docs)]

pub mod credentials;
pub mod keys;
pub mod refusals;
pub mod session;
pub mod settings;
pub mod wire;

pub use session::{Session, SessionError};
pub use settings::{ClusterSettings, Endpoint, EndpointError};
pub use wire::{WireError, decode, encode};
/// The zenoh this crate opens sessions of, for the callers' subscribers and queryables.
pub use zenoh;
