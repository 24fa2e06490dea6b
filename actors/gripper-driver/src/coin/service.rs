//! Serving S1's two-finger gripper commands: decode, plan, drive the backend, report (no IPC
//! here).

use temper_protocol::Reason;
use temper_protocol::gripper::{GripperCommand, GripperOutcome, GripperStatus};

use crate::{CommandError, FingerReadings, Fingers, GripperBackend, GripperRequest, decode};

/// The S1 two-finger gripper driver's logic around one backend.
pub struct GripperService<B: GripperBackend> {
    fingers: Fingers,
    backend: B,
    last: FingerReadings,
}

impl<B: GripperBackend> GripperService<B> {
    /// A service planning with `fingers` and driving `backend`.
    pub fn new(fingers: Fingers, backend: B) -> Self {
        Self {
            fingers,
            backend,
            last: FingerReadings::default(),
        }
    }

    /// The readings of the last successful bus exchange.
    pub fn last_readings(&self) -> FingerReadings {
        self.last
    }

    /// The backend (for an initial read at start).
    pub fn backend_mut(&mut self) -> &mut B {
        &mut self.backend
    }

    /// Serves one command and builds its status. Never panics on peer input: a malformed command
    /// is `Rejected`, a backend failure `Fault`, each with a reason (and the last known state).
    /// [`GripperOp::Close`](temper_protocol::gripper::GripperOp::Close) is S0's and rejected:
    /// S1 closes by steps.
    pub fn handle(&mut self, cmd: &GripperCommand) -> GripperStatus {
        let _span = tracing::debug_span!("gripper_cmd", trace = cmd.header.trace_id).entered();
        let request = match decode(cmd) {
            Ok(r) => r,
            Err(e) => return self.reject(cmd, e),
        };
        self.backend.set_trace(cmd.header.trace_id);
        let mut clamped = [false; 2];
        let result = match request {
            GripperRequest::Close => return self.reject(cmd, CommandError::CloseOnTwoFinger),
            GripperRequest::Query => self.backend.read(),
            GripperRequest::Open => self.backend.write_goals(self.fingers.open_goals()),
            GripperRequest::Step(action) => {
                let fingers = &self.fingers;
                self.backend.step(&mut |now| {
                    let plan = fingers.plan_step(action, now);
                    clamped = plan.clamped;
                    // A step that moves nothing costs no bus time: the fingers stay at their
                    // limits.
                    plan.moves_any(now).then_some(plan.goals)
                })
            }
        };
        match result {
            Ok(readings) => {
                self.last = readings;
                tracing::debug!(?request, ?readings, ?clamped, "gripper command done");
                self.status(cmd, GripperOutcome::Done, clamped, "")
            }
            Err(e) => {
                tracing::warn!("gripper command {} faulted: {e}", cmd.header.seq);
                self.status(cmd, GripperOutcome::Fault, [false; 2], &e.to_string())
            }
        }
    }

    fn reject(&self, cmd: &GripperCommand, e: CommandError) -> GripperStatus {
        tracing::warn!("gripper command {} rejected: {e}", cmd.header.seq);
        self.status(cmd, GripperOutcome::Rejected, [false; 2], &e.to_string())
    }

    fn status(
        &self,
        cmd: &GripperCommand,
        outcome: GripperOutcome,
        clamped: [bool; 2],
        reason: &str,
    ) -> GripperStatus {
        let r = &self.last;
        let closed = self.fingers.closed(r.position, r.load);
        GripperStatus {
            header: cmd.header.reply(),
            outcome: outcome as u32,
            position: r.position,
            load: r.load,
            step: self.fingers.step_indices(r.position),
            closed: closed.map(u8::from),
            clamped: clamped.map(u8::from),
            device_time_ns: r.device_time_ns,
            reason: Reason::new(reason),
        }
    }
}

#[cfg(test)]
mod tests {
    use temper_protocol::Header;
    use temper_protocol::gripper::{FingerAction, GripperOp};

    use super::*;
    use crate::BackendFault;

    /// A bus whose servos jump to their goals, optionally failing.
    struct FakeBus {
        readings: FingerReadings,
        writes: Vec<[u16; 2]>,
        fail: Option<BackendFault>,
    }

    impl GripperBackend for FakeBus {
        fn read(&mut self) -> Result<FingerReadings, BackendFault> {
            match &self.fail {
                Some(f) => Err(f.clone()),
                None => Ok(self.readings),
            }
        }
        fn write_goals(&mut self, goals: [u16; 2]) -> Result<FingerReadings, BackendFault> {
            self.read()?;
            self.writes.push(goals);
            self.readings.position = goals;
            self.readings.device_time_ns += 210_000_000;
            Ok(self.readings)
        }
    }

    fn service(position: [u16; 2], load: [u16; 2]) -> GripperService<FakeBus> {
        let bus = FakeBus {
            readings: FingerReadings {
                position,
                load,
                device_time_ns: 0,
            },
            writes: Vec::new(),
            fail: None,
        };
        GripperService::new(Fingers::default(), bus)
    }

    fn cmd(seq: u64, op: u32, action: u32) -> GripperCommand {
        GripperCommand {
            header: Header::new(seq, 77),
            op,
            action,
        }
    }

    #[test]
    fn step_reports_the_new_state_and_echoes_the_header() {
        let mut s = service([2000, 1850], [0, 0]);
        let st = s.handle(&cmd(5, GripperOp::Step as u32, 2));
        assert_eq!(st.header.seq, 5);
        assert_eq!(st.header.trace_id, 77);
        assert_eq!(
            GripperOutcome::from_wire(st.outcome),
            Some(GripperOutcome::Done)
        );
        assert_eq!(st.position, [1950, 1800]);
        assert_eq!(st.step, [1, 1]);
        assert_eq!(st.closed, [0, 0]);
        assert_eq!(st.clamped, [0, 0]);
        assert_eq!(st.device_time_ns, 210_000_000);
        assert!(st.reason.is_empty());
    }

    #[test]
    fn a_step_on_closed_fingers_is_clamped_without_a_write() {
        let mut s = service([800, 650], [140, 380]);
        let st = s.handle(&cmd(1, GripperOp::Step as u32, 2));
        assert_eq!(st.clamped, [1, 1]);
        assert_eq!(st.closed, [1, 1]);
        assert_eq!(st.step, [24, 24]);
        assert!(s.backend_mut().writes.is_empty());
    }

    #[test]
    fn open_and_query() {
        let mut s = service([1200, 1000], [0, 0]);
        let st = s.handle(&cmd(2, GripperOp::Query as u32, 0));
        assert_eq!(st.position, [1200, 1000]);
        assert_eq!(st.step, [16, 17]);
        let st = s.handle(&cmd(3, GripperOp::Open as u32, 0));
        assert_eq!(st.position, [2000, 1850]);
        assert_eq!(st.step, [0, 0]);
        assert_eq!(s.backend_mut().writes, vec![[2000, 1850]]);
    }

    #[test]
    fn unknown_op_or_action_is_rejected_with_a_reason() {
        let mut s = service([2000, 1850], [0, 0]);
        let st = s.handle(&cmd(9, GripperOp::Step as u32, 3));
        assert_eq!(
            GripperOutcome::from_wire(st.outcome),
            Some(GripperOutcome::Rejected)
        );
        assert!(st.reason.as_str().contains("unknown finger action 3"));
        assert_eq!(st.header.seq, 9);
        let st = s.handle(&cmd(10, 42, 0));
        assert_eq!(
            GripperOutcome::from_wire(st.outcome),
            Some(GripperOutcome::Rejected)
        );
        assert!(st.reason.as_str().contains("unknown gripper op 42"));
        assert!(s.backend_mut().writes.is_empty());
        assert_eq!(
            decode(&cmd(0, 2, 1)),
            Ok(GripperRequest::Step(FingerAction::CloseFinger2))
        );
        // S0's close is not a two-finger command.
        let st = s.handle(&cmd(11, GripperOp::Close as u32, 0));
        assert_eq!(
            GripperOutcome::from_wire(st.outcome),
            Some(GripperOutcome::Rejected)
        );
        assert!(
            st.reason
                .as_str()
                .starts_with("close (op 4) is the S0 Cyton"),
            "{:?}",
            st.reason
        );
        assert_eq!(st.header.seq, 11);
        assert!(s.backend_mut().writes.is_empty());
    }

    #[test]
    fn backend_faults_are_reported_as_fault() {
        let mut s = service([2000, 1850], [0, 0]);
        s.backend_mut().fail = Some(BackendFault::ServoError { id: 2, bits: 0x20 });
        let st = s.handle(&cmd(4, GripperOp::Step as u32, 0));
        assert_eq!(
            GripperOutcome::from_wire(st.outcome),
            Some(GripperOutcome::Fault)
        );
        assert!(
            st.reason
                .as_str()
                .contains("servo 2 reported error bits 0x20")
        );
    }
}
