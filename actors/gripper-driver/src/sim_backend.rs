//! The `sim` backends: the simulator's gripper servo bus over iceoryx2, with S1's two finger
//! servos or the Cyton gripper's one.
//!
//! An S1 step is one bus exchange, not a read and then a write: [`SimBackend`] plans the step
//! on the state of the last reply and writes on condition that the simulator's servos are
//! still in it ([`ServoBusWrite::if_unchanged`]). If anything changed them since (a scene
//! reset, an arm move), the simulator moves nothing and replies with the present state, and
//! the step is planned again on that. So the driver's decisions are the same as with a read
//! first, at half the round trips.

use std::time::Duration;

use temper_kinematics::cyton;
use temper_protocol::Header;
use temper_protocol::servo::{
    GripperBusStateTopic, GripperBusWriteTopic, ServoBusState, ServoBusWrite,
};
use temper_runtime::channel::{Receiver, Role, Sender};
use temper_runtime::{Actor, RuntimeError};

use crate::{BackendFault, FingerReadings, GripperBackend, ServoBackend, ServoReading};

/// How many exchanges one step may take: a read when no state is known, a conditional write,
/// and a second one if the first found the state changed. More means the simulator's state
/// keeps changing under the driver: a fault, not a retry storm.
const STEP_EXCHANGES: usize = 4;

/// One exchange with a simulated servo bus: a message out, its reply back.
pub trait BusLink {
    /// Sends `msg` and returns the simulator's reply to it.
    fn exchange(&mut self, msg: &ServoBusWrite) -> Result<ServoBusState, BackendFault>;
}

/// The simulator's servo bus of the actor's rig over iceoryx2: one request, one matching reply.
pub struct SimBus<'a> {
    actor: &'a Actor,
    tx: Sender<GripperBusWriteTopic>,
    rx: Receiver<GripperBusStateTopic>,
    reply_timeout: Duration,
}

impl<'a> SimBus<'a> {
    /// Connects to the simulator's bus of the actor's rig, waiting up to `connect_timeout`.
    pub fn connect(
        actor: &'a Actor,
        connect_timeout: Duration,
        reply_timeout: Duration,
    ) -> Result<Self, RuntimeError> {
        // The state service is created after the simulator's write subscriber, so once it
        // exists a request reaches the simulator.
        let rx = Receiver::<GripperBusStateTopic>::open(actor, Role::Connect(connect_timeout))?;
        let tx = Sender::<GripperBusWriteTopic>::open(actor, Role::Connect(connect_timeout))?;
        tx.wait_for_receiver(actor, connect_timeout)?;
        Ok(Self {
            actor,
            tx,
            rx,
            reply_timeout,
        })
    }
}

impl BusLink for SimBus<'_> {
    fn exchange(&mut self, msg: &ServoBusWrite) -> Result<ServoBusState, BackendFault> {
        self.tx.request(*msg).map_err(transport)?;
        // The driver waits as the actor was started: spin for its budget, then block.
        self.rx
            .recv_reply(
                self.actor,
                msg.header.seq,
                self.reply_timeout,
                self.actor.spin(),
            )
            .map_err(|e| match e {
                RuntimeError::NoReply { seq, waited, .. } => BackendFault::Timeout { seq, waited },
                other => transport(other),
            })
    }
}

/// Numbers the messages of a bus and tags them with the command being served.
#[derive(Debug, Default)]
struct Messages {
    seq: u64,
    trace_id: u64,
}

impl Messages {
    /// A read of `ids`, or a sync-write of `goals` (one per id) to them.
    fn next(&mut self, ids: &[u8], goals: Option<&[u16]>) -> ServoBusWrite {
        self.seq += 1;
        ServoBusWrite::new(Header::new(self.seq, self.trace_id), ids, goals)
    }
}

/// A simulated servo bus with S1's two finger servos, addressed like a Dynamixel bus
/// (sync-write goals, read state), over any [`BusLink`]: the simulator process's
/// ([`SimBus`]), or a simulator in the same process.
pub struct SimBackend<L> {
    link: L,
    ids: [u8; 2],
    messages: Messages,
    /// The last reply's readings and the simulator's state id they were read in.
    known: Option<(FingerReadings, u64)>,
}

impl<'a> SimBackend<SimBus<'a>> {
    /// Connects to the simulator's bus of the actor's rig, waiting up to `connect_timeout`.
    pub fn connect(
        actor: &'a Actor,
        ids: [u8; 2],
        connect_timeout: Duration,
        reply_timeout: Duration,
    ) -> Result<Self, RuntimeError> {
        Ok(Self::new(
            SimBus::connect(actor, connect_timeout, reply_timeout)?,
            ids,
        ))
    }
}

impl<L: BusLink> SimBackend<L> {
    /// The finger servos `ids` on `link`.
    pub fn new(link: L, ids: [u8; 2]) -> Self {
        Self {
            link,
            ids,
            messages: Messages::default(),
            known: None,
        }
    }

    /// One exchange: a read (`goals` None) or a write, conditional on `if_state` unless 0.
    /// Returns the readings and whether a conditional write found the state changed.
    fn exchange(
        &mut self,
        goals: Option<[u16; 2]>,
        if_state: u64,
    ) -> Result<(FingerReadings, bool), BackendFault> {
        self.known = None;
        let msg = self
            .messages
            .next(&self.ids, goals.as_ref().map(|g| g.as_slice()))
            .if_unchanged(if_state);
        let reply = self.link.exchange(&msg)?;
        let readings = readings_from(&reply, self.ids)?;
        self.known = Some((readings, reply.state_id));
        Ok((readings, reply.stale != 0))
    }
}

/// The simulator's servo bus with the Cyton gripper's one servo
/// ([`temper_kinematics::cyton::GRIPPER_SERVO_ID`]).
pub struct SimCytonBackend<'a> {
    bus: SimBus<'a>,
    messages: Messages,
    id: u8,
}

impl<'a> SimCytonBackend<'a> {
    /// Connects to the simulator's bus of the actor's rig, waiting up to `connect_timeout`.
    pub fn connect(
        actor: &'a Actor,
        connect_timeout: Duration,
        reply_timeout: Duration,
    ) -> Result<Self, RuntimeError> {
        Ok(Self {
            bus: SimBus::connect(actor, connect_timeout, reply_timeout)?,
            messages: Messages::default(),
            id: cyton::GRIPPER_SERVO_ID,
        })
    }

    fn exchange(&mut self, goal: Option<u16>) -> Result<ServoReading, BackendFault> {
        let msg = self
            .messages
            .next(&[self.id], goal.as_ref().map(std::slice::from_ref));
        let reply = self.bus.exchange(&msg)?;
        reading_from(&reply, self.id)
    }
}

fn transport(e: RuntimeError) -> BackendFault {
    BackendFault::Transport(e.to_string())
}

/// Checks a bus reply for the two addressed servos and turns it into readings.
pub fn readings_from(reply: &ServoBusState, ids: [u8; 2]) -> Result<FingerReadings, BackendFault> {
    if reply.count != 2 {
        return Err(BackendFault::BadReply(format!(
            "expected 2 servos, the reply has {}",
            reply.count
        )));
    }
    for (k, id) in ids.iter().enumerate() {
        if reply.error[k] != 0 {
            return Err(BackendFault::ServoError {
                id: *id,
                bits: reply.error[k],
            });
        }
    }
    Ok(FingerReadings {
        position: [reply.position[0], reply.position[1]],
        load: [reply.load[0], reply.load[1]],
        device_time_ns: reply.sim_time_ns,
    })
}

/// Checks a bus reply for the one addressed servo `id` and turns it into its reading.
pub fn reading_from(reply: &ServoBusState, id: u8) -> Result<ServoReading, BackendFault> {
    if reply.count != 1 {
        return Err(BackendFault::BadReply(format!(
            "expected 1 servo, the reply has {}",
            reply.count
        )));
    }
    if reply.error[0] != 0 {
        return Err(BackendFault::ServoError {
            id,
            bits: reply.error[0],
        });
    }
    Ok(ServoReading {
        position: reply.position[0],
        load: reply.load[0],
        device_time_ns: reply.sim_time_ns,
    })
}

impl<L: BusLink> GripperBackend for SimBackend<L> {
    fn read(&mut self) -> Result<FingerReadings, BackendFault> {
        self.exchange(None, 0).map(|(r, _)| r)
    }

    fn write_goals(&mut self, goals: [u16; 2]) -> Result<FingerReadings, BackendFault> {
        self.exchange(Some(goals), 0).map(|(r, _)| r)
    }

    fn step(
        &mut self,
        plan: &mut dyn FnMut(&FingerReadings) -> Option<[u16; 2]>,
    ) -> Result<FingerReadings, BackendFault> {
        // `fresh`: the known state came from this step's own exchange.
        let mut fresh = false;
        for _ in 0..STEP_EXCHANGES {
            let Some((now, state)) = self.known else {
                self.exchange(None, 0)?;
                fresh = true;
                continue;
            };
            match plan(&now) {
                Some(goals) => match self.exchange(Some(goals), state)? {
                    (readings, false) => return Ok(readings),
                    // The state changed since: plan again on the reply's present state.
                    (_, true) => fresh = true,
                },
                // Nothing moves, on a state read just now: done. On a remembered one, the
                // state may have changed (a reset opens the fingers): read it first.
                None if fresh => return Ok(now),
                None => self.known = None,
            }
        }
        Err(BackendFault::BadReply(format!(
            "the simulator's servo state changed under {STEP_EXCHANGES} exchanges of one step"
        )))
    }

    fn set_trace(&mut self, trace_id: u64) {
        self.messages.trace_id = trace_id;
    }
}

impl ServoBackend for SimCytonBackend<'_> {
    fn read(&mut self) -> Result<ServoReading, BackendFault> {
        self.exchange(None)
    }

    fn write_goal(&mut self, goal: u16) -> Result<ServoReading, BackendFault> {
        self.exchange(Some(goal))
    }

    fn set_trace(&mut self, trace_id: u64) {
        self.messages.trace_id = trace_id;
    }
}

#[cfg(test)]
mod tests {
    use temper_protocol::servo::MAX_SERVOS;

    use super::*;

    fn reply(count: u8, error: [u8; 2]) -> ServoBusState {
        let mut s = ServoBusState {
            header: Header::new(1, 0),
            count,
            error: [0; MAX_SERVOS],
            position: [0; MAX_SERVOS],
            load: [0; MAX_SERVOS],
            sim_time_ns: 42,
            state_id: 1,
            stale: 0,
        };
        s.error[..2].copy_from_slice(&error);
        s.position[..2].copy_from_slice(&[1500, 1350]);
        s.load[..2].copy_from_slice(&[0, 400]);
        s
    }

    #[test]
    fn replies_are_checked() {
        let r = readings_from(&reply(2, [0, 0]), [1, 2]).expect("a good reply");
        assert_eq!(r.position, [1500, 1350]);
        assert_eq!(r.load, [0, 400]);
        assert_eq!(r.device_time_ns, 42);
        assert_eq!(
            readings_from(&reply(2, [0, 0x40]), [1, 2]),
            Err(BackendFault::ServoError { id: 2, bits: 0x40 })
        );
        assert!(matches!(
            readings_from(&reply(0, [0, 0]), [1, 2]),
            Err(BackendFault::BadReply(_))
        ));
        // The Cyton's one servo.
        let r = reading_from(&reply(1, [0, 0]), 7).expect("a good reply");
        assert_eq!((r.position, r.load, r.device_time_ns), (1500, 0, 42));
        assert_eq!(
            reading_from(&reply(1, [0x20, 0]), 7),
            Err(BackendFault::ServoError { id: 7, bits: 0x20 })
        );
        assert_eq!(
            reading_from(&reply(2, [0, 0]), 7),
            Err(BackendFault::BadReply(
                "expected 1 servo, the reply has 2".into()
            ))
        );
    }

    /// A simulator's bus in miniature: servos jump to their goals; every write and every
    /// `reset` changes the state id; a conditional write on an old id moves nothing.
    struct FakeSim {
        position: [u16; 2],
        state_id: u64,
        /// (write?, if_state) of every message, in order.
        log: Vec<(bool, u64)>,
        /// Make every conditional write stale (a state that keeps changing).
        churn: bool,
    }

    impl FakeSim {
        fn new(position: [u16; 2]) -> Self {
            Self {
                position,
                state_id: 1,
                log: Vec::new(),
                churn: false,
            }
        }

        /// A scene reset behind the driver's back: the fingers open.
        fn reset(&mut self, open: [u16; 2]) {
            self.position = open;
            self.state_id += 1;
        }
    }

    /// The test keeps a handle to play the simulator's side between steps.
    type Shared = std::rc::Rc<std::cell::RefCell<FakeSim>>;

    impl BusLink for Shared {
        fn exchange(&mut self, msg: &ServoBusWrite) -> Result<ServoBusState, BackendFault> {
            self.borrow_mut().serve(msg)
        }
    }

    impl FakeSim {
        fn shared(position: [u16; 2]) -> Shared {
            Shared::new(std::cell::RefCell::new(Self::new(position)))
        }

        fn serve(&mut self, msg: &ServoBusWrite) -> Result<ServoBusState, BackendFault> {
            let write = msg.write == 1;
            self.log.push((write, msg.if_state));
            if self.churn {
                self.state_id += 1;
            }
            let stale = write && msg.if_state != 0 && msg.if_state != self.state_id;
            if write && !stale {
                self.position = [msg.goal_position[0], msg.goal_position[1]];
                self.state_id += 1;
            }
            let mut r = reply(2, [0, 0]);
            r.header = msg.header.reply();
            r.position[..2].copy_from_slice(&self.position);
            r.state_id = self.state_id;
            r.stale = u8::from(stale);
            Ok(r)
        }
    }

    /// Closes each finger by 50 counts, down to 1000.
    fn close_by_50(now: &FingerReadings) -> Option<[u16; 2]> {
        let goals = now.position.map(|p| p.saturating_sub(50).max(1000));
        (goals != now.position).then_some(goals)
    }

    #[test]
    fn a_step_on_a_known_state_is_one_conditional_write() {
        let sim = FakeSim::shared([1500, 1400]);
        let mut bus = SimBackend::new(sim.clone(), [1, 2]);
        // The first step knows nothing yet: a read, then a write on the state it read.
        assert_eq!(bus.step(&mut close_by_50).unwrap().position, [1450, 1350]);
        assert_eq!(bus.step(&mut close_by_50).unwrap().position, [1400, 1300]);
        assert_eq!(sim.borrow().log, [(false, 0), (true, 1), (true, 2)]);
    }

    #[test]
    fn a_state_changed_behind_the_driver_is_planned_again_from_the_reply() {
        let sim = FakeSim::shared([1500, 1400]);
        let mut bus = SimBackend::new(sim.clone(), [1, 2]);
        bus.step(&mut close_by_50).unwrap();
        sim.borrow_mut().reset([2000, 1900]);
        // Planned on the remembered [1450, 1350], refused as stale, planned again on the
        // reply's [2000, 1900]: the same goals a read first would have given.
        assert_eq!(bus.step(&mut close_by_50).unwrap().position, [1950, 1850]);
        assert_eq!(
            sim.borrow().log,
            [(false, 0), (true, 1), (true, 2), (true, 3)]
        );
    }

    #[test]
    fn nothing_to_move_on_a_remembered_state_reads_before_it_says_so() {
        let sim = FakeSim::shared([1000, 1000]);
        let mut bus = SimBackend::new(sim.clone(), [1, 2]);
        // Closed on a fresh read: no write.
        assert_eq!(bus.step(&mut close_by_50).unwrap().position, [1000, 1000]);
        // Closed on the remembered state: read again (a reset may have opened the fingers).
        sim.borrow_mut().reset([1600, 1600]);
        assert_eq!(bus.step(&mut close_by_50).unwrap().position, [1550, 1550]);
        assert_eq!(sim.borrow().log, [(false, 0), (false, 0), (true, 2)]);
    }

    #[test]
    fn a_state_that_keeps_changing_is_a_fault_not_a_retry_storm() {
        let sim = FakeSim::shared([1500, 1400]);
        sim.borrow_mut().churn = true;
        let mut bus = SimBackend::new(sim.clone(), [1, 2]);
        let err = bus.step(&mut close_by_50).unwrap_err();
        assert!(
            matches!(&err, BackendFault::BadReply(m) if m.contains("changed under 4 exchanges")),
            "{err}"
        );
        assert_eq!(sim.borrow().log.len(), STEP_EXCHANGES);
    }
}
