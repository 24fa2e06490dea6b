//! temper-gripper-driver: the finger steps, limits and loads of S1's under-actuated gripper,
//! and S0's Cyton gripper (open, close).
//!
//! The driver turns S1 Table I actions into Dynamixel goal positions (S1 Table II counts) and
//! reports the S1 state of each finger: its step index `i_k = (open_k − pos_k)/50 ∈ 0..=24`,
//! whether it is closed (at the last step, or loaded at or above its close load), and whether
//! the command pushed it past its closed limit (the learner's −10).
//!
//! One module per paper, and the parts both grippers share:
//! - `coin/` (S1): [`Fingers`] and [`FingerCalibration`], the pure state encoding and
//!   [`Fingers::plan_step`]; [`GripperService`], one command in, one status out, around any
//!   [`GripperBackend`].
//! - `graspability/` (S0): [`CytonGripper`], the Cyton Veta's one gripper servo: open, close,
//!   query, around any [`ServoBackend`].
//! - shared: the command decoding and its [`CommandError`]s, the backend interfaces and
//!   [`BackendFault`]; the backends, each with both grippers' servos: [`SimBackend`],
//!   [`SimCytonBackend`] on the simulator's servo bus over iceoryx2, [`DynamixelFingers`],
//!   [`DynamixelCyton`] on a Dynamixel bus (`temper-servo-bus`), real or emulated; the
//!   [`Config`], and [`run`], the actor serving `gripper/command` → `gripper/status` with the
//!   configured [`GripperModel`].

#![warn(missing_docs)]

mod backend;
mod coin;
mod command;
mod config;
mod dynamixel_backend;
mod graspability;
mod serve;
mod sim_backend;

pub use backend::{
    BackendFault, BackendKind, FingerReadings, GripperBackend, ServoBackend, ServoReading,
    load_magnitude,
};
pub use coin::{FingerCalibration, Fingers, GripperService, STEP_COUNTS, STEPS, StepPlan};
pub use command::{CommandError, GripperRequest, decode};
pub use config::{Config, ConfigError, GripperModel};
pub use dynamixel_backend::{DynamixelCyton, DynamixelFingers};
pub use graspability::{CytonGripper, CytonRequest, decode_cyton};
pub use serve::run;
pub use sim_backend::{BusLink, SimBackend, SimBus, SimCytonBackend, reading_from, readings_from};
