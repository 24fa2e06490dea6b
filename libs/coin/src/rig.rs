//! What the coin learner needs from a rig, as a trait: the episode loop is written against it,
//! so it runs unchanged over the rig's processes (the learner's process rig) and over a test
//! world. Each rig says what its failures are ([`CoinRig::Error`]).

use temper_protocol::arm::ArmMotion;
use temper_protocol::gripper::FingerAction;

use crate::state::{State, StateError};

/// The gripper after a command: what the S1 state, rewards and timing are made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FingerState {
    /// Step index i_k per finger, 0..=24.
    pub step: [u8; 2],
    /// Finger k is closed (i_k = 24 or its load reached its close load).
    pub closed: [bool; 2],
    /// This command pushed finger k past its closed limit (science §4.2 Table III: −10 each).
    pub clamped: [bool; 2],
    /// The device's clock after the command, ns (simulated time on a sim rig).
    pub device_time_ns: u64,
}

impl FingerState {
    /// The S1 state of the fingers; step indices outside 0..=24 do not fit the state space.
    pub fn state(&self) -> Result<State, StateError> {
        State::from_steps(self.step[0], self.step[1])
    }

    /// Both fingers closed: the episode's terminal condition (science §4.3, the OR→AND fix).
    pub fn both_closed(&self) -> bool {
        self.closed[0] && self.closed[1]
    }

    /// Fingers pushed past their closed limit by this command.
    pub fn clamped_count(&self) -> u32 {
        self.clamped.iter().filter(|&&c| c).count() as u32
    }
}

/// A coin the camera saw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoinSighting {
    /// Coin centre in the camera frame, mm.
    pub position_mm: [f32; 2],
    /// Coin diameter, mm.
    pub diameter_mm: f32,
}

/// One smart-camera reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraReading {
    /// The coin, if detected; `None` is the all-zeros datagram (the coin was picked).
    pub coin: Option<CoinSighting>,
    /// Malformed datagrams the camera has counted since it started.
    pub malformed_datagrams: u64,
}

/// One rig as the S1 episode loop sees it. Each call is one request and its reply.
pub trait CoinRig {
    /// Why a request failed; finger steps outside the state space are one such failure (a
    /// malformed gripper reply).
    type Error: From<StateError>;
    /// Puts a fresh coin on the table; on a sim rig its physics is seeded by `episode_seed`.
    fn reset_scene(&mut self, episode_seed: u64) -> Result<(), Self::Error>;
    /// Reads the smart camera once.
    fn read_camera(&mut self) -> Result<CameraReading, Self::Error>;
    /// Moves the arm; `target_mm` (camera frame) matters for [`ArmMotion::OverTarget`].
    fn arm(&mut self, motion: ArmMotion, target_mm: [f32; 2]) -> Result<(), Self::Error>;
    /// Opens both fingers fully (i₁ = i₂ = 0).
    fn open_gripper(&mut self) -> Result<FingerState, Self::Error>;
    /// Applies one Table I action.
    fn step(&mut self, action: FingerAction) -> Result<FingerState, Self::Error>;
}
