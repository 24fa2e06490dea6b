//! temper-simulator: the process of one simulated rig. The physics and the renderer are
//! `temper-sim-world`'s (pure); this crate serves them: over iceoryx2, on emulated Dynamixel
//! buses on pseudo-terminals, and as a UDP smart camera.
//!
//! # Layout
//!
//! - [`coin`] (S1): the coin world on the gripper's servo bus and the arm's sim link
//!   ([`coin::serve_gripper_bus`], [`coin::serve_arm`]), and the UDP [`coin::SmartCamera`] that
//!   answers like S1's camera.
//! - [`graspability`] (S0): object resets, the arm sim backend's tool link and the world state
//!   the camera renders ([`graspability::serve_object_reset`], [`graspability::serve_tool`],
//!   [`graspability::serve_world`]), one code path for every arm motion
//!   ([`graspability::move_arm`]), and the Cyton's joint servos on the emulated bus
//!   ([`graspability::CytonArmBus`]).
//! - Shared by both: the rig's gripper bus, where S1's fingers and the S0 Cyton gripper's servo
//!   7 answer ([`serve_rig_bus`]); the [`emulated_bus`]es; the rig's state behind its locks
//!   ([`SharedRig`]); the configuration ([`Config`]); and [`run`], the actor.
//!
//! # Emulator mode (`"servo_bus"`, [`emulated_bus::ServoBusConfig`])
//!
//! The simulator also presents the rig's servos as Dynamixel servos on pseudo-terminals
//! ([`emulated_bus::EmulatedBuses`]): S1's fingers on one; S0's Cyton bus (science §5.1: joints 0–6
//! and the gripper 7, one bus) on another, with one port per driver that drives it (a host port
//! has one opener). A finger or gripper packet goes through the same handler as a gripper-bus
//! message ([`serve_rig_bus`]); a joint write is one arm motion through the same
//! [`graspability::move_arm`] as a tool-link command, the tool at the forward kinematics of
//! the joints. So a driver's Dynamixel backend sees the same physics and simulated time as its
//! `sim` backend; the clock register (address 248) holds the simulated ns. The iceoryx2 loop,
//! the smart camera and the buses share the state through [`SharedRig`]'s locks. Each pty path
//! is written to its link file; faults from the config are injected from the start.
//!
//! # Dependencies
//!
//! `temper-sim-world` (the coin world, the S0 world and its renderer), `temper-runtime` (the
//! actor harness, iceoryx2), `temper-servo-bus` (the wire protocol, the control tables, the
//! pty and the fault injection, shared with the drivers' client), `temper-kinematics` (the
//! Cyton's forward kinematics for joint writes). The coin physics is documented in
//! `temper_sim_world::coin`.

#![warn(missing_docs)]

pub mod coin;
pub mod emulated_bus;
pub mod graspability;

mod config;
mod rig_bus;
mod serve;
mod shared_rig;

pub use config::{Config, ConfigError};
pub use emulated_bus::{EmulatedBuses, ServoBusConfig};
pub use rig_bus::serve_rig_bus;
pub use serve::run;
pub use shared_rig::{Poisoned, RigGuard, SharedRig};
