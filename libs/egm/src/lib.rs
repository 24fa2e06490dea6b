//! temper-egm: ABB's Externally Guided Motion (EGM) for S1's IRB 140, both ends of the link, so
//! the arm driver's EGM backend and the simulator's emulated controller speak the same bytes
//! (`docs/egm.md` describes the protocol as temper uses it).
//!
//! - [`wire`]: the one place abbegm's protobuf messages are built and read: the controller's
//!   [`Feedback`] each cycle, temper's joint [`Setpoint`] in answer, each checked on the way in
//!   ([`WireError`] names what is wrong).
//! - [`fault`]: every controller state but "motors on, RAPID running, EGM running" is a named
//!   [`ControllerFault`].
//! - [`stream`]: the sensor's side of a motion: a speed-limited [`JointMove`] streamed one
//!   setpoint per feedback by a [`Follower`], timed by the controller's clock, done when the
//!   feedback is within tolerance of the goal.
//! - [`controller`]: an emulated controller, cycle by cycle (first-order lag, speed limits,
//!   in-position, EGM's communication timeout, injected faults), and [`emulator`], the same over
//!   a UDP socket in a thread of its own.
//! - [`tool`]: the joint goal of a tool position and the tool position of joints, in EGM's
//!   degrees.
//!
//! Dependencies: `abbegm` (the robotics community's EGM messages; its default features, tokio
//! and an nalgebra that stops below 0.34, are off: the conversions are [`tool`]'s and
//! `temper-kinematics`'), `prost` (to encode and decode them), `temper-kinematics` (the IRB 140),
//! `serde`, `thiserror`.

#![warn(missing_docs)]

pub mod controller;
pub mod emulator;
pub mod fault;
pub mod stream;
pub mod tool;
pub mod wire;

pub use controller::{Controller, ControllerConfig, Counts, FaultKind, InjectedFault};
pub use emulator::{EmulatedController, EmulatorLink, SetpointTiming};
pub use fault::ControllerFault;
pub use stream::{Follower, JointMove, MotionFault, Next, StreamConfig};
pub use wire::{
    ControllerState, Egm, Feedback, JointsDeg, Motors, Rapid, Setpoint, SetpointEncoder, WireError,
    decode_feedback, decode_setpoint, encode_feedback, encode_setpoint,
};
