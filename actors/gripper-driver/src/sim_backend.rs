//! The `sim` backends: the simulator's gripper servo bus over iceoryx2, with S1's two finger
//! servos or the Cyton gripper's one.

use std::time::Duration;

use temper_protocol::Header;
use temper_protocol::cyton;
use temper_protocol::servo::{
    GripperBusStateTopic, GripperBusWriteTopic, ServoBusState, ServoBusWrite,
};
use temper_runtime::channel::{Receiver, Role, Sender, SpinBudget};
use temper_runtime::{Actor, RuntimeError};

use crate::{BackendFault, FingerReadings, GripperBackend, ServoBackend, ServoReading};

/// The simulator's servo bus of the actor's rig: one request, one matching reply.
struct SimBus<'a> {
    actor: &'a Actor,
    tx: Sender<GripperBusWriteTopic>,
    rx: Receiver<GripperBusStateTopic>,
    reply_timeout: Duration,
    seq: u64,
    trace_id: u64,
}

impl<'a> SimBus<'a> {
    fn connect(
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
            seq: 0,
            trace_id: 0,
        })
    }

    /// Reads the servos `ids`, or writes `goals` (one per id) to them, and waits for the reply.
    fn exchange<const N: usize>(
        &mut self,
        ids: &[u8; N],
        goals: Option<&[u16; N]>,
    ) -> Result<ServoBusState, BackendFault> {
        self.seq += 1;
        let seq = self.seq;
        let msg = ServoBusWrite::new(
            Header::new(seq, self.trace_id),
            ids,
            goals.map(|g| g.as_slice()),
        );
        self.tx.request(msg).map_err(transport)?;
        self.rx
            .recv_reply(self.actor, seq, self.reply_timeout, SpinBudget::default())
            .map_err(|e| match e {
                RuntimeError::NoReply { seq, waited, .. } => BackendFault::Timeout { seq, waited },
                other => transport(other),
            })
    }
}

/// The simulator's servo bus with S1's two finger servos, addressed like a Dynamixel bus
/// (sync-write goals, read state).
pub struct SimBackend<'a> {
    bus: SimBus<'a>,
    ids: [u8; 2],
}

impl<'a> SimBackend<'a> {
    /// Connects to the simulator's bus of the actor's rig, waiting up to `connect_timeout`.
    pub fn connect(
        actor: &'a Actor,
        ids: [u8; 2],
        connect_timeout: Duration,
        reply_timeout: Duration,
    ) -> Result<Self, RuntimeError> {
        Ok(Self {
            bus: SimBus::connect(actor, connect_timeout, reply_timeout)?,
            ids,
        })
    }

    fn exchange(&mut self, goals: Option<[u16; 2]>) -> Result<FingerReadings, BackendFault> {
        let reply = self.bus.exchange(&self.ids, goals.as_ref())?;
        readings_from(&reply, self.ids)
    }
}

/// The simulator's servo bus with the Cyton gripper's one servo
/// ([`temper_protocol::cyton::GRIPPER_SERVO_ID`]).
pub struct SimCytonBackend<'a> {
    bus: SimBus<'a>,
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
            id: cyton::GRIPPER_SERVO_ID,
        })
    }

    fn exchange(&mut self, goal: Option<u16>) -> Result<ServoReading, BackendFault> {
        let reply = self.bus.exchange(&[self.id], goal.map(|g| [g]).as_ref())?;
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

impl GripperBackend for SimBackend<'_> {
    fn read(&mut self) -> Result<FingerReadings, BackendFault> {
        self.exchange(None)
    }

    fn write_goals(&mut self, goals: [u16; 2]) -> Result<FingerReadings, BackendFault> {
        self.exchange(Some(goals))
    }

    fn set_trace(&mut self, trace_id: u64) {
        self.bus.trace_id = trace_id;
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
        self.bus.trace_id = trace_id;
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
}
