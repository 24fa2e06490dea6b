//! temper-simulator: the physics of one simulated rig: the S1 coin world, and (module [`s0`])
//! the S0 world of S0's V-REP stand-in: table, objects, grasp physics and the depth renderer.
//!
//! A pure [`World`] (coin, two finger servos, the arm's tool, a simulated clock), a pure S0
//! trial state [`s0::RigState`] (the presented object, the Cyton's tool and gripper, the grasp
//! RNG), and [`run`], the actor that serves them: scene and object resets, the gripper's servo
//! bus (S1's fingers, and the Cyton gripper on servo 7), the arm's sim links (S1 moves, S0 tool
//! poses) and the world state over iceoryx2, and a UDP [`SmartCamera`] that answers like S1's
//! camera. The message-level S0 handlers are [`serve_object_reset`], [`serve_tool`],
//! [`serve_rig_bus`] and [`serve_world`].
//!
//! # Emulator mode (`"servo_bus"`, [`ServoBusConfig`])
//!
//! The simulator also presents the rig's servos as Dynamixel servos on pseudo-terminals
//! ([`EmulatedBuses`]): S1's fingers on one; S0's Cyton bus (SPEC §5: joints 0–6 and the
//! gripper 7, one bus) on another, with one port per driver that drives it (a host port has
//! one opener). A finger or gripper packet goes through the same handler as a gripper-bus
//! message ([`serve_rig_bus`]); a joint write is one arm motion through the same
//! [`move_arm`] as a tool-link command, the tool at the forward kinematics of the joints
//! ([`CytonArmBus`]). So a driver's Dynamixel backend sees the same physics and simulated
//! time as its `sim` backend; the clock register (address 248) holds the simulated ns. The
//! iceoryx2 loop, the smart camera and the buses share the state through [`SharedRig`]'s
//! locks. Each pty path is written to its link file; faults from the config are injected from
//! the start. Dependency: `temper-servo-bus` (the wire protocol, the
//! control tables, the pty and the fault injection, shared with the drivers' client).
//!
//! # Coin physics: our reading of SPEC §4 (\[I\], every number a [`CoinConfig`] field)
//!
//! - **Scene.** [`World::reset`] seeds one `ChaCha8Rng` with the episode seed and draws, in this
//!   order, the coin's centre (uniform in ±60 mm around the camera origin), its diameter
//!   (uniform in 25.2–31.9 mm, Table IV's area filter) and a contact jitter. Fingers open; the
//!   tool goes back to its initial position, so an episode never depends on where an earlier
//!   one (or an aborted attempt) left it. Every later draw of the episode comes from the same RNG, so an
//!   episode's outcome depends only on (seed, commands).
//! - **Fingers.** Two servos (ids 1, 2) with S1 Table II counts. A write moves each finger to
//!   its goal clamped to `[closed, open]` (the tendon's travel). Load: 0 while free, the close
//!   load at the closed limit (i = 24), the close load + 20 while blocked by the coin. Time:
//!   0.21 s per 50 counts of the largest move of a write; reads cost nothing.
//! - **Contact.** The fingertips sweep in from the open pose and reach the coin's rim at the
//!   contact index `i_c = 24 − round(d / 4 mm) + jitter(−1..=1)`: a wider coin is met earlier.
//!   The fingers touch the coin only while it lies on the table and the tool is over it
//!   (within 20 mm, below 0.3 m).
//! - **Pressing.** A finger that reaches `i_c` while the other lags more than 8 steps behind
//!   pins the coin to the table: it stays at `i_c` and reports a load above its close load
//!   (SPEC: "a finger blocked by the coin … reports a load at or above its close load") until
//!   the other comes within 8 steps.
//! - **Extraction.** The nail finger can only lever the coin up when the other finger holds the
//!   opposite rim, so the attempt is made once, when both fingers first have `i_k ≥ i_c`:
//!   success with `P = 0.9·exp(−A/4)`, A = max over the episode of |i₁ − i₂| (SPEC §4: "the
//!   success rate increases as the fingers close synchronously"), drawn from the episode RNG.
//!   Success: the coin is held between the fingers, gone from the table until the next reset
//!   (opening the gripper does not put it back: it was picked). Failure: it slips a seeded
//!   2–6 mm and stays on the table; the fingers then close freely. A held coin does not stop
//!   the fingers.
//! - **Arm.** The tool moves straight to its target (base frame, m) at 0.5 m/s. The camera
//!   frame's origin is at [0.5, 0, 0] m in the base frame, with the base's x and y axes, in mm.
//! - **Camera.** The smart camera reports the coin (x, y, d in the camera frame) when it lies on
//!   the table and the tool does not hide it (within 80 mm, below 0.3 m), else all zeros: the
//!   reason S1 moves the arm away before reading the camera.
//! - **Time.** The simulated clock only advances; with `realtime` the simulator also sleeps
//!   for each simulated duration.

#![warn(missing_docs)]

mod bus;
mod coin;
mod config;
mod cyton_arm;
mod emulated_bus;
mod finger;
pub mod s0;
mod s0_link;
mod serve;
mod servo_bus_config;
mod shared_rig;
mod smart_camera;
mod world;

#[cfg(test)]
mod arm_parity_tests;
#[cfg(test)]
mod driver_parity_tests;

pub use bus::{ERR_INSTRUCTION, ERR_RANGE, serve_arm, serve_gripper_bus};
pub use coin::{Coin, CoinPlace, Extraction, contact_index, extraction_probability};
pub use config::{
    ArmConfig, CoinConfig, Config, ConfigError, FingerLimits, GripperConfig, STEPS,
    SmartCameraConfig, SmartCameraMode,
};
pub use cyton_arm::{CytonArmBus, approach_of, joint_ids};
pub use emulated_bus::{EmulatedBusError, EmulatedBuses, RigServos};
pub use finger::Finger;
pub use s0_link::{
    ArmMove, ToolCommandError, move_arm, serve_object_reset, serve_rig_bus, serve_tool,
    serve_world, tool_move,
};
pub use serve::run;
pub use servo_bus_config::{FaultConfig, FaultName, ServoBusConfig};
pub use shared_rig::{Poisoned, RigGuard, SharedRig};
pub use smart_camera::{SmartCamera, SmartCameraError};
pub use world::{Motion, World, WorldError};
