//! temper's S1 epoch step: learner → gripper-driver → simulator → gripper-driver → learner,
//! through temper_runtime's channels, as the coin learner does it (`actors/learner`'s
//! `ProcessRig::step`). The simulator and the gripper driver are real `temper actor …`
//! processes in the run's domain; this process is the learner.
//!
//! Each timed sample is one `Step` (close both fingers) and its status reply. The driver
//! serves it with one bus exchange with the simulator (a write conditional on the state it
//! last saw, see `temper_gripper_driver::SimBackend`). The wait mode is the control loop's:
//! the learner's [`SpinBudget`] and the driver's (`temper actor --spin-us`), in its serving
//! loop and on the simulator's reply. The simulator, standing in for the servos, always
//! blocks. With `--pin` the driver and the simulator share the peer core and the learner has
//! its own. When a finger reaches its limit, an untimed `Open` resets the fingers, as the end
//! of an S1 episode does, so every timed step moves.
//!
//! The same epochs in one process ([`crate::s1_inprocess`]) run the gripper driver's
//! `GripperService` and the simulator's world through [`Epochs`] too.

use std::path::Path;
use std::time::Duration;

use temper_protocol::Header;
use temper_protocol::control::ActorKind;
use temper_protocol::gripper::{
    FingerAction, GripperCommand, GripperCommandTopic, GripperOp, GripperOutcome, GripperStatus,
    GripperStatusTopic,
};
use temper_runtime::channel::{Receiver, Role, Sender, SpinBudget};
use temper_runtime::shutdown::Shutdown;
use temper_runtime::{Actor, ActorArgs};

use crate::actor_process::ActorProcess;
use crate::measure::{RoundTrip, Summary, measure};
use crate::path::{PathSpec, WaitMode};
use crate::{BenchError, Context};

/// How long the rig's actors may take to start and serve.
pub(crate) const CONNECT_TIMEOUT: Duration = Duration::from_secs(30);
/// How long one request may take.
pub(crate) const REPLY_TIMEOUT: Duration = Duration::from_secs(10);

/// The learner's and the driver's spin budget for a wait mode: busy-poll spins through the
/// whole timeout (the driver's serving loop in slices between heartbeats).
pub(crate) fn spin_budget(mode: WaitMode) -> SpinBudget {
    SpinBudget(match mode {
        WaitMode::BusyPoll => REPLY_TIMEOUT,
        WaitMode::SpinThenBlock(d) => d,
        WaitMode::Blocking => Duration::ZERO,
    })
}

/// S1 epochs over any way of serving a gripper command (`serve`: the command in, its status
/// out): one `Step` per round trip, an untimed `Open` before it when a finger reached its limit.
pub struct Epochs<F> {
    serve: F,
    needs_open: bool,
    name: String,
    /// The `Open`s sent so far, the first one included.
    opens: u32,
}

impl<F: FnMut(GripperCommand) -> Result<GripperStatus, BenchError>> Epochs<F> {
    /// Epochs through `serve`, named `name` in errors; the first one opens the fingers.
    pub fn new(name: String, serve: F) -> Self {
        Self {
            serve,
            needs_open: true,
            name,
            opens: 0,
        }
    }

    /// How often the fingers were opened so far: the first epoch's, then one each time a
    /// finger reached its limit.
    pub fn opens(&self) -> u32 {
        self.opens
    }

    fn call(&mut self, seq: u64, op: GripperOp) -> Result<GripperStatus, BenchError> {
        let cmd = GripperCommand {
            header: Header::new(seq, 1),
            op: op as u32,
            action: FingerAction::CloseBoth as u32,
        };
        let status = (self.serve)(cmd)?;
        if status.header.seq != seq || status.outcome != GripperOutcome::Done as u32 {
            return Err(BenchError::Corrupt {
                path: self.name.clone(),
                seq,
                detail: format!(
                    "gripper status of request {}: outcome {} ({})",
                    status.header.seq,
                    status.outcome,
                    status.reason.as_str()
                ),
            });
        }
        Ok(status)
    }
}

impl<F: FnMut(GripperCommand) -> Result<GripperStatus, BenchError>> RoundTrip for Epochs<F> {
    fn prepare(&mut self, seq: u64) -> Result<(), BenchError> {
        if self.needs_open {
            // Seqs of the resets are above every step's, so replies never mix.
            self.call(u64::MAX / 2 + seq, GripperOp::Open)?;
            self.needs_open = false;
            self.opens += 1;
        }
        Ok(())
    }

    fn round_trip(&mut self, seq: u64) -> Result<(), BenchError> {
        let status = self.call(seq, GripperOp::Step)?;
        self.needs_open = status.clamped.iter().chain(&status.closed).any(|&f| f != 0);
        Ok(())
    }
}

/// Starts a simulator and a gripper driver from `temper` on rig `bench<ctx.index>`, connects
/// as the learner spinning as `mode` says, and hands `f` the epochs through them.
pub fn with_process_epochs<R>(
    ctx: &Context,
    temper: &Path,
    mode: WaitMode,
    name: String,
    f: impl FnOnce(&mut dyn RoundTrip) -> Result<R, BenchError>,
) -> Result<R, BenchError> {
    let rig = format!("bench{}", ctx.index);
    let domain = ctx.domain.prefix();
    let spin = spin_budget(mode);
    let _sim = ActorProcess::spawn(
        temper,
        ActorKind::Simulator,
        domain,
        &rig,
        Some(r#"{"realtime":false}"#),
        Duration::ZERO,
        ctx.peer_cpu,
    )?;
    let _gripper = ActorProcess::spawn(
        temper,
        ActorKind::GripperDriver,
        domain,
        &rig,
        None,
        spin.0,
        ctx.peer_cpu,
    )?;
    let actor = Actor::with_shutdown(
        ActorKind::Learner,
        &ActorArgs::new(domain, &rig),
        Shutdown::never(),
    )?;
    let tx = Sender::<GripperCommandTopic>::open(&actor, Role::Connect(CONNECT_TIMEOUT))?;
    let rx = Receiver::<GripperStatusTopic>::open(&actor, Role::Connect(CONNECT_TIMEOUT))?;
    tx.wait_for_receiver(&actor, CONNECT_TIMEOUT)?;
    let mut epochs = Epochs::new(name, |cmd: GripperCommand| {
        tx.request(cmd)?;
        Ok(rx.recv_reply(&actor, cmd.header.seq, REPLY_TIMEOUT, spin)?)
    });
    f(&mut epochs)
}

/// Measures the S1 step against a simulator and a gripper driver started from `temper`.
pub fn measure_step(spec: &PathSpec, ctx: &Context, temper: &Path) -> Result<Summary, BenchError> {
    with_process_epochs(ctx, temper, spec.mode, spec.name(), |rt| {
        measure(rt, ctx.warmup, spec.samples)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_learner_spins_as_the_wait_mode_says() {
        assert_eq!(spin_budget(WaitMode::Blocking), SpinBudget(Duration::ZERO));
        let spin = Duration::from_micros(50);
        assert_eq!(spin_budget(WaitMode::SpinThenBlock(spin)), SpinBudget(spin));
        // Busy-poll: the spin outlasts any reply, so the learner never blocks.
        assert!(spin_budget(WaitMode::BusyPoll).0 >= REPLY_TIMEOUT);
    }

    fn done(header: Header) -> GripperStatus {
        GripperStatus {
            header,
            outcome: GripperOutcome::Done as u32,
            position: [0; 2],
            load: [0; 2],
            step: [0; 2],
            closed: [0; 2],
            clamped: [0; 2],
            device_time_ns: 0,
            reason: temper_protocol::Reason::default(),
        }
    }

    #[test]
    fn epochs_open_first_and_after_a_finger_reaches_its_limit() {
        let mut ops = Vec::new();
        let mut steps = 0;
        let mut epochs = Epochs::new("test".into(), |cmd: GripperCommand| {
            ops.push(cmd.op);
            let mut status = done(cmd.header);
            if cmd.op == GripperOp::Step as u32 {
                steps += 1;
                // The second step reaches the limit.
                status.closed[0] = u8::from(steps == 2);
            }
            Ok(status)
        });
        crate::measure::measure(&mut epochs, 0, 3).unwrap();
        let (open, step) = (GripperOp::Open as u32, GripperOp::Step as u32);
        assert_eq!(ops, [open, step, step, open, step]);
    }

    #[test]
    fn a_status_that_is_not_done_or_not_ours_fails_the_epoch() {
        let mut epochs = Epochs::new("test".into(), |cmd: GripperCommand| {
            Ok(done(Header::new(cmd.header.seq + 1, 1)))
        });
        assert!(epochs.prepare(1).is_err());
    }
}
