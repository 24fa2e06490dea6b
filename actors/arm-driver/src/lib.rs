//! temper-arm-driver: the arm actor of a rig. It turns the S1 arm motions (home, over the
//! coin, away; SPEC §4) into tool goals in the arm's base frame, refuses every goal outside
//! the safety envelope (a box cut by the ABB IRB 140's 810 mm reach, SPEC §5) without moving,
//! and moves the rest on a backend: `sim` (the simulator's arm bus); a Dynamixel arm later.
//!
//! Pure logic — [`Envelope`], [`RigGeometry`], [`Planner`], [`Driver`] — is tested without
//! IPC; [`run`] wires it to iceoryx2.

#![warn(missing_docs)]

pub mod actor;
pub mod backend;
pub mod config;
pub mod driver;
pub mod envelope;
pub mod geometry;
pub mod planner;
pub mod sim;

pub use actor::run;
pub use backend::{ArmBackend, BackendFault};
pub use config::{Backend, Config, ConfigError, Settings};
pub use driver::Driver;
pub use envelope::{Envelope, EnvelopeError};
pub use geometry::RigGeometry;
pub use planner::{GoalError, Planner, Poses};
pub use sim::SimArm;
