//! One S0 trial as its sequence of requests (DESIGN "One S0 trial", steps 1–8), over any
//! [`TrialPorts`]: the process rig ([`super::process_rig`]) or a scripted test rig.
//!
//! Every request of trial `index` carries header trace = the trial seed and seq =
//! `index · 16 + k`, k its [`TrialMessage`]; so the camera's noise, a function of (trace, seq),
//! is a pure function of (run, trial), whichever rig runs it. A reply must echo both.

use temper_protocol::Header;
use temper_protocol::gripper::{GripperOp, GripperStatus};
use temper_protocol::header::Message;
use temper_protocol::percept::ScenePercept;
use temper_protocol::s0_trial::{S0ArmStatus, S0Step};
use temper_protocol::s0_world::ObjectKind;
use temper_protocol::scene::SceneReady;

use temper_graspability::{GraspAction, TrialError, TrialOutcome};

use super::measure::{AfterLift, MeasureError, TrialMeasure};
use super::reply::{ArmAnswer, ReplyError, arm_answer, arm_executed, gripper_done};

/// The requests a trial sends, one call each: the request, then its reply (any transport
/// failure, timeout or shutdown already a [`TrialError`] naming the device).
pub trait TrialPorts {
    /// Simulator: present `object` for the trial seeded by `trial_seed` (`ObjectReset`).
    fn present(
        &mut self,
        header: Header,
        trial_seed: u64,
        object: ObjectKind,
    ) -> Result<SceneReady, TrialError>;
    /// Camera then perception: one frame and its percept (`FrameRequest` → `ScenePercept`).
    fn frame(&mut self, header: Header) -> Result<ScenePercept, TrialError>;
    /// Arm driver: one S0 step on `pair` with `action` (`S0ArmGoal` → `S0ArmStatus`).
    fn arm(
        &mut self,
        header: Header,
        step: S0Step,
        action: GraspAction,
        pair: [f64; 6],
    ) -> Result<S0ArmStatus, TrialError>;
    /// Gripper driver: close or open (`GripperCommand` → `GripperStatus`).
    fn gripper(&mut self, header: Header, op: GripperOp) -> Result<GripperStatus, TrialError>;
}

/// The messages of one trial, in order; the value is k of `seq = index · 16 + k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum TrialMessage {
    /// Step 1: present the object.
    Present = 0,
    /// Step 2: the before frame.
    Before = 1,
    /// Step 3: reach the grasp.
    Reach = 2,
    /// Step 4: close the gripper.
    Close = 3,
    /// Step 5: lift.
    Lift = 4,
    /// Step 6: the after-lift frame.
    AfterLift = 5,
    /// Step 7: open the gripper.
    Open = 6,
    /// Step 7: retreat and home.
    Home = 7,
    /// Step 8: the after-release frame (successes only).
    AfterRelease = 8,
}

/// Seq numbers reserved per trial.
pub const SEQS_PER_TRIAL: u64 = 16;

impl TrialMessage {
    /// The header of this message in trial `index` with seed `trial_seed`.
    pub fn header(self, index: u64, trial_seed: u64) -> Header {
        Header::new(
            index.wrapping_mul(SEQS_PER_TRIAL).wrapping_add(self as u64),
            trial_seed,
        )
    }
}

/// Everything one trial needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialPlan {
    /// 0-based trial index (trial number − 1).
    pub index: u64,
    /// The trial seed (every header's trace id).
    pub seed: u64,
    /// The object presented.
    pub object: ObjectKind,
    /// The grasp pair (p₁, p₂), table frame, m.
    pub pair: [f64; 6],
    /// The action.
    pub action: GraspAction,
    /// The on-table height limit, m.
    pub on_table_max_m: f64,
}

fn aborted(what: String) -> TrialError {
    TrialError::Aborted(what)
}

/// A reply that ends the trial aborts it (it is rerun, not learned from).
impl From<ReplyError> for TrialError {
    fn from(e: ReplyError) -> Self {
        aborted(e.to_string())
    }
}

/// Frames that cannot be measured abort the trial (it is rerun, not learned from).
impl From<MeasureError> for TrialError {
    fn from(e: MeasureError) -> Self {
        aborted(e.to_string())
    }
}

/// Checks that `reply` answers `request` (same seq and trace); a stray reply would be read
/// as this trial's, with another trial's camera noise or physics.
pub(crate) fn echoes<M: Message>(
    reply: M,
    request: &Header,
    device: &str,
) -> Result<M, TrialError> {
    let h = reply.header();
    if h.seq != request.seq || h.trace_id != request.trace_id {
        return Err(aborted(format!(
            "{device} answered request {} of trace {} with seq {} of trace {}",
            request.seq, request.trace_id, h.seq, h.trace_id
        )));
    }
    Ok(reply)
}

struct Trial<'a, P: TrialPorts> {
    ports: &'a mut P,
    plan: &'a TrialPlan,
}

impl<P: TrialPorts> Trial<'_, P> {
    fn header(&self, k: TrialMessage) -> Header {
        k.header(self.plan.index, self.plan.seed)
    }

    fn frame(&mut self, k: TrialMessage) -> Result<ScenePercept, TrialError> {
        let h = self.header(k);
        echoes(self.ports.frame(h)?, &h, "perception")
    }

    fn arm(&mut self, k: TrialMessage, step: S0Step) -> Result<S0ArmStatus, TrialError> {
        let h = self.header(k);
        let status = self.ports.arm(h, step, self.plan.action, self.plan.pair)?;
        echoes(status, &h, "arm")
    }

    fn gripper(&mut self, k: TrialMessage, op: GripperOp) -> Result<(), TrialError> {
        let h = self.header(k);
        let status = echoes(self.ports.gripper(h, op)?, &h, "gripper")?;
        Ok(gripper_done(&status, op)?)
    }

    fn run(&mut self) -> Result<TrialOutcome, TrialError> {
        let plan = *self.plan;
        // 1. The object on the table, tool home, gripper open.
        let h = self.header(TrialMessage::Present);
        echoes(
            self.ports.present(h, plan.seed, plan.object)?,
            &h,
            "simulator",
        )?;
        // 2. Before.
        let before = self.frame(TrialMessage::Before)?;
        let measure = TrialMeasure::before(&before, plan.on_table_max_m)?;
        // 3.–6.
        let reach = self.arm(TrialMessage::Reach, S0Step::Reach)?;
        let after_lift = match arm_answer(&reach, S0Step::Reach)? {
            ArmAnswer::Reached => {
                self.gripper(TrialMessage::Close, GripperOp::Close)?;
                let lift = self.arm(TrialMessage::Lift, S0Step::Lift)?;
                arm_executed(&lift, S0Step::Lift)?;
                let after = self.frame(TrialMessage::AfterLift)?;
                measure.after_lift(&after)?
            }
            // A refused Reach is a failed trial: nothing was grasped, ‖O_v‖ still measured.
            ArmAnswer::Refused(why) => {
                tracing::debug!("reach refused, a failed trial: {why}");
                let after = self.frame(TrialMessage::AfterLift)?;
                AfterLift::Failed(measure.after_refusal(&after)?)
            }
        };
        // 7. Release and home, whatever happened.
        self.gripper(TrialMessage::Open, GripperOp::Open)?;
        let home = self.arm(TrialMessage::Home, S0Step::Home)?;
        arm_executed(&home, S0Step::Home)?;
        // 8. A success is measured where the released object stands.
        match after_lift {
            AfterLift::Failed(outcome) => Ok(outcome),
            AfterLift::Lifted => {
                let after = self.frame(TrialMessage::AfterRelease)?;
                Ok(measure.after_release(&after)?)
            }
        }
    }
}

/// Runs one trial through `ports` and reads its outcome from the percepts alone.
pub fn run_trial<P: TrialPorts>(
    ports: &mut P,
    plan: &TrialPlan,
) -> Result<TrialOutcome, TrialError> {
    Trial { ports, plan }.run()
}

#[cfg(test)]
mod tests;
