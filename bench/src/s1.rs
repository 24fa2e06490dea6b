//! temper's S1 epoch step: learner → gripper-driver → simulator → gripper-driver → learner,
//! through temper_runtime's channels, as the coin learner does it (`actors/learner`'s
//! `ProcessRig::step`). The simulator and the gripper driver are real `temper actor …`
//! processes in the run's domain; this process is the learner.
//!
//! Each timed sample is one `Step` (close both fingers) and its status reply. The driver
//! serves it with a bus read and a bus write to the simulator (two hops each way), always
//! blocking on its WaitSet and on the simulator's reply; the wait mode is the learner's
//! [`SpinBudget`]. When a finger reaches its limit, an untimed `Open` resets the fingers, as
//! the end of an S1 episode does, so every timed step moves.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use temper_protocol::Header;
use temper_protocol::control::ActorKind;
use temper_protocol::gripper::{
    FingerAction, GripperCommand, GripperCommandTopic, GripperOp, GripperOutcome, GripperStatus,
    GripperStatusTopic,
};
use temper_runtime::channel::{Receiver, Role, Sender, SpinBudget};
use temper_runtime::shutdown::Shutdown;
use temper_runtime::{Actor, ActorArgs};

use crate::measure::{RoundTrip, Summary, measure};
use crate::path::{PathSpec, WaitMode};
use crate::{BenchError, Context};

/// How long the rig's actors may take to start and serve.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(30);
/// How long one step may take.
const REPLY_TIMEOUT: Duration = Duration::from_secs(10);

/// A `temper actor …` process; stopped with SIGTERM (then SIGKILL) and reaped when dropped.
struct ActorProcess {
    child: Child,
}

impl ActorProcess {
    fn spawn(
        temper: &Path,
        kind: ActorKind,
        domain: &str,
        rig: &str,
        config: Option<&str>,
    ) -> Result<Self, BenchError> {
        let mut cmd = Command::new(temper);
        cmd.args(["actor", kind.name(), "--domain", domain, "--rig", rig])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit());
        if let Some(c) = config {
            cmd.args(["--config", c]);
        }
        let child = cmd.spawn().map_err(BenchError::io(format!(
            "starting {} actor {kind}",
            temper.display()
        )))?;
        Ok(Self { child })
    }
}

impl Drop for ActorProcess {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            if let Ok(pid) = i32::try_from(self.child.id()) {
                // SAFETY: kill(2) with our own child's pid and a signal number.
                unsafe { libc::kill(pid, libc::SIGTERM) };
            }
            let start = Instant::now();
            while let Ok(None) = self.child.try_wait() {
                if start.elapsed() > Duration::from_secs(3) {
                    let _ = self.child.kill();
                    break;
                }
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        let _ = self.child.wait();
    }
}

/// The learner's spin budget for a wait mode: busy-poll spins through the whole timeout.
fn spin_budget(mode: WaitMode) -> SpinBudget {
    SpinBudget(match mode {
        WaitMode::BusyPoll => REPLY_TIMEOUT,
        WaitMode::SpinThenBlock(d) => d,
        WaitMode::Blocking => Duration::ZERO,
    })
}

struct Step<'a> {
    actor: &'a Actor,
    tx: Sender<GripperCommandTopic>,
    rx: Receiver<GripperStatusTopic>,
    spin: SpinBudget,
    needs_open: bool,
    name: String,
}

impl Step<'_> {
    fn call(&self, seq: u64, op: GripperOp) -> Result<GripperStatus, BenchError> {
        let cmd = GripperCommand {
            header: Header::new(seq, 1),
            op: op as u32,
            action: FingerAction::CloseBoth as u32,
        };
        self.tx.request(cmd)?;
        let status = self
            .rx
            .recv_reply(self.actor, seq, REPLY_TIMEOUT, self.spin)?;
        if status.outcome != GripperOutcome::Done as u32 {
            return Err(BenchError::Corrupt {
                path: self.name.clone(),
                seq,
                detail: format!(
                    "gripper outcome {} ({})",
                    status.outcome,
                    status.reason.as_str()
                ),
            });
        }
        Ok(status)
    }
}

impl RoundTrip for Step<'_> {
    fn prepare(&mut self, seq: u64) -> Result<(), BenchError> {
        if self.needs_open {
            // Seqs of the resets are above every step's, so replies never mix.
            self.call(u64::MAX / 2 + seq, GripperOp::Open)?;
            self.needs_open = false;
        }
        Ok(())
    }

    fn round_trip(&mut self, seq: u64) -> Result<(), BenchError> {
        let status = self.call(seq, GripperOp::Step)?;
        self.needs_open = status.clamped.iter().chain(&status.closed).any(|&f| f != 0);
        Ok(())
    }
}

/// Measures the S1 step against a simulator and a gripper driver started from `temper`.
pub fn measure_step(spec: &PathSpec, ctx: &Context, temper: &Path) -> Result<Summary, BenchError> {
    let rig = format!("bench{}", ctx.index);
    let domain = ctx.domain.prefix();
    let _sim = ActorProcess::spawn(
        temper,
        ActorKind::Simulator,
        domain,
        &rig,
        Some(r#"{"realtime":false}"#),
    )?;
    let _gripper = ActorProcess::spawn(temper, ActorKind::GripperDriver, domain, &rig, None)?;
    let actor = Actor::with_shutdown(
        ActorKind::Learner,
        &ActorArgs::new(domain, &rig),
        Shutdown::never(),
    )?;
    let tx = Sender::<GripperCommandTopic>::open(&actor, Role::Connect(CONNECT_TIMEOUT))?;
    let rx = Receiver::<GripperStatusTopic>::open(&actor, Role::Connect(CONNECT_TIMEOUT))?;
    tx.wait_for_receiver(&actor, CONNECT_TIMEOUT)?;
    let mut step = Step {
        actor: &actor,
        tx,
        rx,
        spin: spin_budget(spec.mode),
        needs_open: true,
        name: spec.name(),
    };
    measure(&mut step, ctx.warmup, spec.samples)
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
}
