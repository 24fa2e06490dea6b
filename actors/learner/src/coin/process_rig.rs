//! [`CoinRig`] over the rig's actor processes: one request and its reply per call, through
//! the runtime's zero-copy channels.

use temper_coin::{CameraReading, CoinRig, FingerState};
use temper_protocol::Header;
use temper_protocol::arm::{ArmGoal, ArmGoalTopic, ArmMotion, ArmStatusTopic};
use temper_protocol::camera::{CoinDetectionTopic, CoinRequest, CoinRequestTopic};
use temper_protocol::gripper::{
    FingerAction, GripperCommand, GripperCommandTopic, GripperOp, GripperStatusTopic,
};
use temper_protocol::scene::{SceneReadyTopic, SceneReset, SceneResetTopic};
use temper_runtime::{Actor, RuntimeError};

use super::reply::{arm_reached, camera_reading, finger_state};
use crate::link::{Link, Timing, call};
use crate::rig_error::{Device, RigError};

/// The rig `actor.rig()` as the coin learner's [`CoinRig`].
pub struct ProcessRig<'a> {
    actor: &'a Actor,
    scene: Link<SceneResetTopic, SceneReadyTopic>,
    gripper: Link<GripperCommandTopic, GripperStatusTopic>,
    arm: Link<ArmGoalTopic, ArmStatusTopic>,
    camera: Link<CoinRequestTopic, CoinDetectionTopic>,
    seq: u64,
    trace: u64,
    timing: Timing,
}

impl<'a> ProcessRig<'a> {
    /// Opens every rig channel as a client, then waits until each request has a receiver.
    /// A rig built from another protocol version is refused at the first channel with
    /// [`RuntimeError::ProtocolMismatch`].
    pub fn connect(actor: &'a Actor, timing: Timing) -> Result<Self, RuntimeError> {
        let rig = Self {
            actor,
            scene: Link::open(actor, Device::Scene, timing.connect)?,
            gripper: Link::open(actor, Device::Gripper, timing.connect)?,
            arm: Link::open(actor, Device::Arm, timing.connect)?,
            camera: Link::open(actor, Device::Camera, timing.connect)?,
            seq: 0,
            trace: 0,
            timing,
        };
        rig.scene.tx.wait_for_receiver(actor, timing.connect)?;
        rig.gripper.tx.wait_for_receiver(actor, timing.connect)?;
        rig.arm.tx.wait_for_receiver(actor, timing.connect)?;
        rig.camera.tx.wait_for_receiver(actor, timing.connect)?;
        Ok(rig)
    }

    /// A header for the next request: a fresh seq and the episode's trace id.
    fn next_header(&mut self) -> Header {
        self.seq += 1;
        Header::new(self.seq, self.trace)
    }
}

impl CoinRig for ProcessRig<'_> {
    type Error = RigError;

    fn reset_scene(&mut self, episode_seed: u64) -> Result<(), RigError> {
        // The episode seed is the trace id of every request of the episode.
        self.trace = episode_seed;
        let msg = SceneReset {
            header: self.next_header(),
            episode_seed,
        };
        call(self.actor, &self.scene, msg, self.timing).map(|_| ())
    }

    fn read_camera(&mut self) -> Result<CameraReading, RigError> {
        let msg = CoinRequest {
            header: self.next_header(),
        };
        camera_reading(&call(self.actor, &self.camera, msg, self.timing)?)
    }

    fn arm(&mut self, motion: ArmMotion, target_mm: [f32; 2]) -> Result<(), RigError> {
        let msg = ArmGoal {
            header: self.next_header(),
            motion: motion as u32,
            target_mm,
        };
        arm_reached(&call(self.actor, &self.arm, msg, self.timing)?)
    }

    fn open_gripper(&mut self) -> Result<FingerState, RigError> {
        let msg = GripperCommand {
            header: self.next_header(),
            op: GripperOp::Open as u32,
            action: 0,
        };
        finger_state(&call(self.actor, &self.gripper, msg, self.timing)?)
    }

    fn step(&mut self, action: FingerAction) -> Result<FingerState, RigError> {
        let msg = GripperCommand {
            header: self.next_header(),
            op: GripperOp::Step as u32,
            action: action as u32,
        };
        finger_state(&call(self.actor, &self.gripper, msg, self.timing)?)
    }
}
