//! S0's gripper: the Robai Cyton Veta's one gripper servo (science §5.3, servo id 7). Open and
//! close write its goal position, query reads it (no IPC here).

use temper_kinematics::cyton::{self, GRIPPER_CLOSED_RAD, GRIPPER_OPEN_RAD};
use temper_protocol::Reason;
use temper_protocol::gripper::{GripperCommand, GripperOp, GripperOutcome, GripperStatus};

use crate::{CommandError, ServoBackend, ServoReading, load_magnitude};

/// A decoded command for the Cyton gripper.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CytonRequest {
    /// Open to [`GRIPPER_OPEN_RAD`].
    Open,
    /// Close to [`GRIPPER_CLOSED_RAD`] (the fingers stop on an object between them).
    Close,
    /// Report without moving.
    Query,
}

/// Decodes a command's op for the Cyton gripper; S1's step is refused by name.
pub fn decode_cyton(cmd: &GripperCommand) -> Result<CytonRequest, CommandError> {
    match GripperOp::from_wire(cmd.op) {
        Some(GripperOp::Open) => Ok(CytonRequest::Open),
        Some(GripperOp::Close) => Ok(CytonRequest::Close),
        Some(GripperOp::Query) => Ok(CytonRequest::Query),
        Some(GripperOp::Step) => Err(CommandError::StepOnCyton),
        None => Err(CommandError::UnknownOp(cmd.op)),
    }
}

/// The Cyton gripper driver's logic around one servo backend.
pub struct CytonGripper<B: ServoBackend> {
    backend: B,
    last: Option<ServoReading>,
}

impl<B: ServoBackend> CytonGripper<B> {
    /// The open goal, counts (`cyton::gripper_counts(GRIPPER_OPEN_RAD)`).
    pub fn open_goal() -> u16 {
        cyton::gripper_counts(GRIPPER_OPEN_RAD)
    }

    /// The close goal, counts (`cyton::gripper_counts(GRIPPER_CLOSED_RAD)`).
    pub fn close_goal() -> u16 {
        cyton::gripper_counts(GRIPPER_CLOSED_RAD)
    }

    /// A driver of the servo on `backend`.
    pub fn new(backend: B) -> Self {
        Self {
            backend,
            last: None,
        }
    }

    /// The reading of the last successful bus exchange, if any.
    pub fn last_reading(&self) -> Option<ServoReading> {
        self.last
    }

    /// The backend (for an initial read at start).
    pub fn backend_mut(&mut self) -> &mut B {
        &mut self.backend
    }

    /// Serves one command and builds its status: `position[0]`/`load[0]` are the servo's, the
    /// second finger's fields and S1's step and clamp fields are 0. Never panics on peer input:
    /// a malformed command (or S1's step) is `Rejected`, a backend failure `Fault`, each with a
    /// reason and the last known state.
    pub fn handle(&mut self, cmd: &GripperCommand) -> GripperStatus {
        let _span =
            tracing::debug_span!("cyton_gripper_cmd", trace = cmd.header.trace_id).entered();
        let request = match decode_cyton(cmd) {
            Ok(r) => r,
            Err(e) => {
                tracing::warn!("gripper command {} rejected: {e}", cmd.header.seq);
                return self.status(cmd, GripperOutcome::Rejected, &e.to_string());
            }
        };
        self.backend.set_trace(cmd.header.trace_id);
        let result = match request {
            CytonRequest::Open => self.backend.write_goal(Self::open_goal()),
            CytonRequest::Close => self.backend.write_goal(Self::close_goal()),
            CytonRequest::Query => self.backend.read(),
        };
        match result {
            Ok(reading) => {
                self.last = Some(reading);
                tracing::debug!(?request, ?reading, "gripper command done");
                self.status(cmd, GripperOutcome::Done, "")
            }
            Err(e) => {
                tracing::warn!("gripper command {} faulted: {e}", cmd.header.seq);
                self.status(cmd, GripperOutcome::Fault, &e.to_string())
            }
        }
    }

    /// \[I\] Closed: at or past the midpoint between the open and close goals, or loaded (the
    /// fingers stopped on an object they hold).
    fn is_closed(r: &ServoReading) -> bool {
        let mid = (u32::from(Self::open_goal()) + u32::from(Self::close_goal())) / 2;
        u32::from(r.position) <= mid || load_magnitude(r.load) > 0
    }

    fn status(&self, cmd: &GripperCommand, outcome: GripperOutcome, reason: &str) -> GripperStatus {
        let r = self.last.unwrap_or_default();
        GripperStatus {
            header: cmd.header.reply(),
            outcome: outcome as u32,
            position: [r.position, 0],
            load: [r.load, 0],
            step: [0; 2],
            closed: [u8::from(self.last.as_ref().is_some_and(Self::is_closed)), 0],
            clamped: [0; 2],
            device_time_ns: r.device_time_ns,
            reason: Reason::new(reason),
        }
    }
}

#[cfg(test)]
mod tests {
    use temper_protocol::Header;

    use super::*;
    use crate::BackendFault;

    /// One servo that goes to its goal, or stops on an object of `object_at` counts; loaded
    /// while it presses on the object.
    struct FakeServo {
        reading: ServoReading,
        object_at: Option<u16>,
        goals: Vec<u16>,
        reads: usize,
        fail: Option<BackendFault>,
        trace: u64,
    }

    impl ServoBackend for FakeServo {
        fn read(&mut self) -> Result<ServoReading, BackendFault> {
            self.reads += 1;
            match &self.fail {
                Some(f) => Err(f.clone()),
                None => Ok(self.reading),
            }
        }
        fn write_goal(&mut self, goal: u16) -> Result<ServoReading, BackendFault> {
            if let Some(f) = &self.fail {
                return Err(f.clone());
            }
            self.goals.push(goal);
            let (position, load) = match self.object_at {
                Some(o) if goal < o => (o, 300),
                _ => (goal, 0),
            };
            self.reading = ServoReading {
                position,
                load,
                device_time_ns: self.reading.device_time_ns + 500_000_000,
            };
            Ok(self.reading)
        }
        fn set_trace(&mut self, trace_id: u64) {
            self.trace = trace_id;
        }
    }

    fn gripper(object_at: Option<u16>) -> CytonGripper<FakeServo> {
        CytonGripper::new(FakeServo {
            reading: ServoReading {
                position: 707,
                load: 0,
                device_time_ns: 0,
            },
            object_at,
            goals: Vec::new(),
            reads: 0,
            fail: None,
            trace: 0,
        })
    }

    fn cmd(seq: u64, op: GripperOp) -> GripperCommand {
        GripperCommand {
            header: Header::new(seq, 4242),
            op: op as u32,
            action: 0,
        }
    }

    fn outcome(s: &GripperStatus) -> Option<GripperOutcome> {
        GripperOutcome::from_wire(s.outcome)
    }

    #[test]
    fn close_and_open_write_the_cyton_goals_and_report_the_servo() {
        assert_eq!(
            (
                CytonGripper::<FakeServo>::open_goal(),
                CytonGripper::<FakeServo>::close_goal()
            ),
            (707, 317)
        );
        let mut g = gripper(None);
        let st = g.handle(&cmd(1, GripperOp::Close));
        assert_eq!(outcome(&st), Some(GripperOutcome::Done));
        assert_eq!((st.header.seq, st.header.trace_id), (1, 4242));
        assert_eq!(g.backend_mut().trace, 4242);
        assert_eq!(
            (st.position, st.load, st.closed),
            ([317, 0], [0, 0], [1, 0])
        );
        assert_eq!((st.step, st.clamped), ([0, 0], [0, 0]));
        assert_eq!(st.device_time_ns, 500_000_000);
        assert!(st.reason.is_empty());
        let st = g.handle(&cmd(2, GripperOp::Open));
        assert_eq!((st.position, st.closed), ([707, 0], [0, 0]));
        assert_eq!(g.backend_mut().goals, vec![317, 707]);
        let st = g.handle(&cmd(3, GripperOp::Query));
        assert_eq!(
            (outcome(&st), st.position),
            (Some(GripperOutcome::Done), [707, 0])
        );
        assert_eq!(g.backend_mut().reads, 1);
        assert_eq!(g.backend_mut().goals.len(), 2, "a query writes nothing");
    }

    #[test]
    fn a_held_object_stops_the_fingers_and_loads_the_servo() {
        // An object as wide as 600 counts: above the midpoint, but loaded, so closed.
        let mut g = gripper(Some(600));
        let st = g.handle(&cmd(1, GripperOp::Close));
        assert_eq!(
            (st.position, st.load, st.closed),
            ([600, 0], [300, 0], [1, 0])
        );
        assert_eq!(g.last_reading().map(|r| r.load), Some(300));
    }

    #[test]
    fn step_and_unknown_ops_are_rejected_without_touching_the_servo() {
        let mut g = gripper(None);
        let mut c = cmd(5, GripperOp::Step);
        c.action = 2;
        let st = g.handle(&c);
        assert_eq!(outcome(&st), Some(GripperOutcome::Rejected));
        assert_eq!(
            st.reason.as_str(),
            "step (op 2) is an S1 two-finger action; the Cyton gripper takes open, close or query"
        );
        assert_eq!(st.header.seq, 5);
        let mut c = cmd(6, GripperOp::Open);
        c.op = 99;
        let st = g.handle(&c);
        assert!(st.reason.as_str().starts_with("unknown gripper op 99"));
        assert!(g.backend_mut().goals.is_empty() && g.backend_mut().reads == 0);
    }

    #[test]
    fn backend_faults_are_reported_as_fault() {
        let mut g = gripper(None);
        g.backend_mut().fail = Some(BackendFault::ServoError { id: 7, bits: 0x20 });
        let st = g.handle(&cmd(1, GripperOp::Close));
        assert_eq!(outcome(&st), Some(GripperOutcome::Fault));
        assert_eq!(st.reason.as_str(), "servo 7 reported error bits 0x20");
        // The last known state (none yet) is reported.
        assert_eq!((st.position, st.closed), ([0, 0], [0, 0]));
    }
}
