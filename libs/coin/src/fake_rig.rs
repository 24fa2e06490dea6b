//! A tiny deterministic coin world for the episode loop's unit tests (test builds only).

use temper_protocol::arm::ArmMotion;
use temper_protocol::gripper::FingerAction;

use crate::rig::{CameraReading, CoinRig, CoinSighting, FingerState};
use crate::state::StateError;

/// Why the fake world refused a request.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FakeError {
    /// The gripper faulted.
    #[error("gripper faulted: {0}")]
    Fault(String),
    /// The fingers' steps do not fit the state space.
    #[error(transparent)]
    State(#[from] StateError),
}

/// When the coin leaves the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pick {
    /// Never: the coin is always still there.
    Never,
    /// When the arm moves away with both fingers closed.
    OnClosure,
    /// Whenever the arm moves away.
    Always,
}

/// One request the loop made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Call {
    /// `reset_scene(seed)`.
    Reset(u64),
    /// `read_camera()`.
    Camera,
    /// `arm(motion, target)`.
    Arm(ArmMotion, [f32; 2]),
    /// `open_gripper()`.
    Open,
    /// `step(action)`.
    Step(FingerAction),
}

/// Where the fake coin lies.
pub const COIN_MM: [f32; 2] = [12.5, -40.0];
/// Device time of one finger action (science §4.5: ≈ 0.21 s per 50-count action).
pub const STEP_NS: u64 = 210_000_000;

/// The fake world and the log of the calls it received.
#[derive(Debug, Clone)]
pub struct FakeRig {
    /// A coin lies on the table after each reset.
    pub coin_at_start: bool,
    /// When the coin is picked.
    pub pick: Pick,
    /// A finger is closed (blocked) from this step index on; pushing it further clamps.
    pub close_at: u8,
    /// The malformed-datagram count the camera reports.
    pub malformed: u64,
    /// The gripper faults on this step (0-based count of steps since the reset).
    pub fault_on_step: Option<u32>,
    /// The gripper reports a step index out of range.
    pub bad_steps: bool,
    /// Every call, in order.
    pub calls: Vec<Call>,
    steps: [u8; 2],
    time_ns: u64,
    coin_there: bool,
    steps_taken: u32,
}

impl FakeRig {
    /// A world where a coin is always there at the start and fingers close at step 24.
    pub fn new(pick: Pick) -> Self {
        Self {
            coin_at_start: true,
            pick,
            close_at: 24,
            malformed: 0,
            fault_on_step: None,
            bad_steps: false,
            calls: Vec::new(),
            steps: [0; 2],
            time_ns: 5_000_000_000,
            coin_there: false,
            steps_taken: 0,
        }
    }

    fn state(&self, clamped: [bool; 2]) -> FingerState {
        FingerState {
            step: if self.bad_steps { [25, 0] } else { self.steps },
            closed: self.steps.map(|i| i >= self.close_at),
            clamped,
            device_time_ns: self.time_ns,
        }
    }
}

impl CoinRig for FakeRig {
    type Error = FakeError;

    fn reset_scene(&mut self, episode_seed: u64) -> Result<(), FakeError> {
        self.calls.push(Call::Reset(episode_seed));
        self.coin_there = self.coin_at_start;
        self.steps_taken = 0;
        Ok(())
    }

    fn read_camera(&mut self) -> Result<CameraReading, FakeError> {
        self.calls.push(Call::Camera);
        Ok(CameraReading {
            coin: self.coin_there.then_some(CoinSighting {
                position_mm: COIN_MM,
                diameter_mm: 28.0,
            }),
            malformed_datagrams: self.malformed,
        })
    }

    fn arm(&mut self, motion: ArmMotion, target_mm: [f32; 2]) -> Result<(), FakeError> {
        self.calls.push(Call::Arm(motion, target_mm));
        if motion == ArmMotion::Away {
            let closed = self.steps.iter().all(|&i| i >= self.close_at);
            let picked = match self.pick {
                Pick::Never => false,
                Pick::OnClosure => closed,
                Pick::Always => true,
            };
            self.coin_there &= !picked;
        }
        Ok(())
    }

    fn open_gripper(&mut self) -> Result<FingerState, FakeError> {
        self.calls.push(Call::Open);
        self.steps = [0; 2];
        self.time_ns += 1_000_000_000;
        Ok(self.state([false; 2]))
    }

    fn step(&mut self, action: FingerAction) -> Result<FingerState, FakeError> {
        self.calls.push(Call::Step(action));
        if self.fault_on_step == Some(self.steps_taken) {
            return Err(FakeError::Fault("servo 2 overheated".into()));
        }
        self.steps_taken += 1;
        let mut clamped = [false; 2];
        for (k, moves) in action.moves().into_iter().enumerate() {
            if !moves {
                continue;
            }
            if self.steps[k] >= self.close_at {
                clamped[k] = true;
            } else {
                self.steps[k] += 1;
            }
        }
        self.time_ns += STEP_NS;
        Ok(self.state(clamped))
    }
}
