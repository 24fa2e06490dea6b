//! [`TrialRig`] over the S0 rig's actor processes: the simulator, camera and perception, the
//! arm and gripper drivers, and grasp planning, one request and its reply per call through the
//! runtime's zero-copy channels. The trial's sequence and its reading are pure
//! ([`super::trial`], [`super::measure`]); this file only moves the messages.

use temper_graspability::{GraspAction, TrialError, TrialOutcome, TrialRig};
use temper_protocol::Header;
use temper_protocol::frame::{FrameRequest, FrameRequestTopic};
use temper_protocol::gripper::{
    GripperCommand, GripperCommandTopic, GripperOp, GripperStatus, GripperStatusTopic,
};
use temper_protocol::percept::{ScenePercept, ScenePerceptTopic};
use temper_protocol::s0_scene::{ObjectReset, ObjectResetTopic};
use temper_protocol::s0_trial::{
    GraspPairsRequest, GraspPairsRequestTopic, GraspPairsTopic, S0ArmGoal, S0ArmGoalTopic,
    S0ArmStatus, S0ArmStatusTopic, S0Step,
};
use temper_protocol::s0_world::ObjectKind;
use temper_protocol::scene::{SceneReady, SceneReadyTopic};
use temper_protocol::topic::Topic;
use temper_runtime::{Actor, RuntimeError};

use super::config::PairSourceSetting;
use super::reply::{PairsReplyError, grasp_pairs};
use super::trial::{TrialPlan, TrialPorts, echoes, run_trial};
use crate::link::{Link, Timing, call};
use crate::rig_error::{Device, RigError};

/// Why the run got no grasp pairs.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PairsError {
    /// A request did not get its answer (the rig's part and why), or the live scene could not
    /// be taken.
    #[error("no grasp pairs: {0}")]
    Aborted(String),
    /// Grasp planning answered without pairs (its reason), or garbage.
    #[error("no grasp pairs: {0}")]
    Reply(#[from] PairsReplyError),
    /// SIGINT/SIGTERM arrived while waiting.
    #[error("interrupted")]
    Interrupted,
}

impl From<TrialError> for PairsError {
    fn from(e: TrialError) -> Self {
        match e {
            TrialError::Aborted(why) => Self::Aborted(why),
            TrialError::Interrupted => Self::Interrupted,
        }
    }
}

/// A rig request's failure as a trial's: shutdown interrupts, anything else aborts, naming
/// the device ("arm: no reply on `…/arm/s0_status` to request 50 within 10s").
fn trial_error(e: RigError) -> TrialError {
    match e {
        RigError::Interrupted => TrialError::Interrupted,
        e => TrialError::Aborted(e.to_string()),
    }
}

/// The S0 rig `actor.rig()` as the graspability learner's [`TrialRig`], presenting `object`.
pub struct ProcessTrialRig<'a> {
    actor: &'a Actor,
    scene: Link<ObjectResetTopic, SceneReadyTopic>,
    frames: Link<FrameRequestTopic, ScenePerceptTopic>,
    arm: Link<S0ArmGoalTopic, S0ArmStatusTopic>,
    gripper: Link<GripperCommandTopic, GripperStatusTopic>,
    planning: Link<GraspPairsRequestTopic, GraspPairsTopic>,
    timing: Timing,
    object: ObjectKind,
    on_table_max_m: f64,
    pairs: Vec<[f64; 6]>,
    trial_index: u64,
}

impl<'a> ProcessTrialRig<'a> {
    /// Opens every rig channel as a client, then waits until each request has a receiver.
    /// A rig built from another protocol version is refused at the first channel with
    /// [`RuntimeError::ProtocolMismatch`]. No pairs yet: see [`Self::load_pairs`].
    pub fn connect(
        actor: &'a Actor,
        timing: Timing,
        object: ObjectKind,
        on_table_max_m: f64,
    ) -> Result<Self, RuntimeError> {
        let c = timing.connect;
        let rig = Self {
            actor,
            scene: Link::open(actor, Device::Scene, c)?,
            // Perception serves its percepts once it reads the camera's frames, so a percept
            // service that exists means frames have a reader.
            frames: Link::open(actor, Device::Frames, c)?,
            arm: Link::open(actor, Device::Arm, c)?,
            gripper: Link::open(actor, Device::Gripper, c)?,
            planning: Link::open(actor, Device::GraspPlanning, c)?,
            timing,
            object,
            on_table_max_m,
            pairs: Vec::new(),
            trial_index: 0,
        };
        rig.scene.tx.wait_for_receiver(actor, c)?;
        rig.frames.tx.wait_for_receiver(actor, c)?;
        rig.arm.tx.wait_for_receiver(actor, c)?;
        rig.gripper.tx.wait_for_receiver(actor, c)?;
        rig.planning.tx.wait_for_receiver(actor, c)?;
        Ok(rig)
    }

    /// Asks grasp planning for the object's pairs and keeps them (index ρ = position);
    /// returns n, their count.
    ///
    /// For a live source the object is first presented and one frame taken (trace
    /// `planning_seed`, seqs 0 and 1), so perception's latest scene is the object on the
    /// table; the request itself is seq 2.
    pub fn load_pairs(
        &mut self,
        source: PairSourceSetting,
        planning_seed: u64,
    ) -> Result<usize, PairsError> {
        if source == PairSourceSetting::Live {
            let h = Header::new(0, planning_seed);
            echoes(
                self.present(h, planning_seed, self.object)?,
                &h,
                "simulator",
            )?;
            let h = Header::new(1, planning_seed);
            echoes(self.frame(h)?, &h, "perception")?;
        }
        let h = Header::new(2, planning_seed);
        let msg = GraspPairsRequest {
            header: h,
            object: self.object.to_wire(),
            source: source.wire() as u32,
        };
        let reply = echoes(self.ask(&self.planning, msg)?, &h, "grasp planning")?;
        self.pairs = grasp_pairs(&reply, self.object)?;
        tracing::info!(
            object = self.object.name(),
            pairs = self.pairs.len(),
            ?source,
            "grasp pairs loaded"
        );
        Ok(self.pairs.len())
    }

    /// The pairs loaded, (p₁, p₂) each, table frame, m.
    pub fn pairs(&self) -> &[[f64; 6]] {
        &self.pairs
    }

    /// Sets the 0-based index of the next trial (its seqs are `index · 16 + k`); it counts up
    /// by one after each completed trial.
    pub fn set_trial_index(&mut self, index: u64) {
        self.trial_index = index;
    }

    /// Sends `msg` on `link` and waits for its reply; failures name the device.
    fn ask<Q: Topic, P: Topic>(
        &self,
        link: &Link<Q, P>,
        msg: Q::Payload,
    ) -> Result<P::Payload, TrialError> {
        call(self.actor, link, msg, self.timing).map_err(trial_error)
    }
}

impl TrialPorts for ProcessTrialRig<'_> {
    fn present(
        &mut self,
        header: Header,
        trial_seed: u64,
        object: ObjectKind,
    ) -> Result<SceneReady, TrialError> {
        let msg = ObjectReset {
            header,
            trial_seed,
            object: object.to_wire(),
        };
        self.ask(&self.scene, msg)
    }

    fn frame(&mut self, header: Header) -> Result<ScenePercept, TrialError> {
        self.ask(&self.frames, FrameRequest { header })
    }

    fn arm(
        &mut self,
        header: Header,
        step: S0Step,
        action: GraspAction,
        pair: [f64; 6],
    ) -> Result<S0ArmStatus, TrialError> {
        let msg = S0ArmGoal {
            header,
            step: step as u32,
            action: action.index() as u32,
            pair,
        };
        self.ask(&self.arm, msg)
    }

    fn gripper(&mut self, header: Header, op: GripperOp) -> Result<GripperStatus, TrialError> {
        let msg = GripperCommand {
            header,
            op: op as u32,
            action: 0,
        };
        self.ask(&self.gripper, msg)
    }
}

impl TrialRig for ProcessTrialRig<'_> {
    fn execute(
        &mut self,
        pair: usize,
        action: GraspAction,
        trial_seed: u64,
    ) -> Result<TrialOutcome, TrialError> {
        let Some(&coordinates) = self.pairs.get(pair) else {
            return Err(TrialError::Aborted(format!(
                "pair {pair} is not one of the {} pairs grasp planning gave",
                self.pairs.len()
            )));
        };
        let plan = TrialPlan {
            index: self.trial_index,
            seed: trial_seed,
            object: self.object,
            pair: coordinates,
            action,
            on_table_max_m: self.on_table_max_m,
        };
        let outcome = run_trial(self, &plan)?;
        self.trial_index += 1;
        Ok(outcome)
    }
}
