//! What the coin learner needs from a rig, as a trait: the episode loop is written against it,
//! so it runs unchanged over real processes ([`crate::process_rig`]) and over a test world.

use temper_protocol::arm::ArmMotion;
use temper_protocol::gripper::FingerAction;
use temper_runtime::RuntimeError;

use crate::state::{State, StateError};

/// The gripper after a command: what the S1 state, rewards and timing are made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FingerState {
    /// Step index i_k per finger, 0..=24.
    pub step: [u8; 2],
    /// Finger k is closed (i_k = 24 or its load reached its close load).
    pub closed: [bool; 2],
    /// This command pushed finger k past its closed limit (SPEC §4 Table III: −10 each).
    pub clamped: [bool; 2],
    /// The device's clock after the command, ns (simulated time on a sim rig).
    pub device_time_ns: u64,
}

impl FingerState {
    /// The S1 state of the fingers; step indices outside 0..=24 are a malformed gripper reply.
    pub fn state(&self) -> Result<State, RigError> {
        State::from_steps(self.step[0], self.step[1]).map_err(|e: StateError| RigError::Malformed {
            device: Device::Gripper,
            what: e.to_string(),
        })
    }

    /// Both fingers closed: the episode's terminal condition (SPEC §4, the OR→AND fix).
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

/// The rig's parts, as named in errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Device {
    /// Scene reset (the simulator on a sim rig).
    Scene,
    /// The gripper driver.
    Gripper,
    /// The arm driver.
    Arm,
    /// The smart camera.
    Camera,
    /// S0's depth frames: a frame request to the camera, answered by perception's percept.
    Frames,
    /// S0 grasp planning.
    GraspPlanning,
}

impl core::fmt::Display for Device {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Scene => "scene",
            Self::Gripper => "gripper",
            Self::Arm => "arm",
            Self::Camera => "camera",
            Self::Frames => "camera/perception",
            Self::GraspPlanning => "grasp planning",
        })
    }
}

/// How a peer declined a request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The request was malformed and not executed.
    Rejected,
    /// The goal was refused before moving.
    Refused,
    /// The backend failed.
    Fault,
    /// No valid reading arrived in time.
    NoAnswer,
}

impl core::fmt::Display for Verdict {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Rejected => "rejected the request",
            Self::Refused => "refused the goal",
            Self::Fault => "faulted",
            Self::NoAnswer => "gave no answer",
        })
    }
}

/// Why a rig request failed. Any of these ends the run: the orchestrator reports it (and, for
/// a rig fault, reruns the episode elsewhere with the same seed).
#[derive(Debug, thiserror::Error)]
pub enum RigError {
    /// The peer answered with Rejected, Refused, Fault or NoAnswer and its reason.
    #[error("{device} {verdict}: {reason}")]
    Peer {
        /// Which part of the rig.
        device: Device,
        /// How it declined.
        verdict: Verdict,
        /// The peer's reason text.
        reason: String,
    },
    /// The peer's reply does not make sense (unknown outcome, step out of range, NaN position).
    #[error("{device} sent a malformed reply: {what}")]
    Malformed {
        /// Which part of the rig.
        device: Device,
        /// What was wrong.
        what: String,
    },
    /// The request or its reply did not get through (peer gone, timeout, iceoryx2).
    // The runtime error is shown in the message, not chained, so one line says it all.
    #[error("{device}: {error}")]
    Transport {
        /// Which part of the rig.
        device: Device,
        /// The runtime's error.
        error: RuntimeError,
    },
    /// SIGINT/SIGTERM arrived (or the parent died) while waiting for the rig.
    #[error("interrupted")]
    Interrupted,
}

/// One rig as the S1 episode loop sees it. Each call is one request and its reply.
pub trait CoinRig {
    /// Puts a fresh coin on the table; on a sim rig its physics is seeded by `episode_seed`.
    fn reset_scene(&mut self, episode_seed: u64) -> Result<(), RigError>;
    /// Reads the smart camera once.
    fn read_camera(&mut self) -> Result<CameraReading, RigError>;
    /// Moves the arm; `target_mm` (camera frame) matters for [`ArmMotion::OverTarget`].
    fn arm(&mut self, motion: ArmMotion, target_mm: [f32; 2]) -> Result<(), RigError>;
    /// Opens both fingers fully (i₁ = i₂ = 0).
    fn open_gripper(&mut self) -> Result<FingerState, RigError>;
    /// Applies one Table I action.
    fn step(&mut self, action: FingerAction) -> Result<FingerState, RigError>;
}
