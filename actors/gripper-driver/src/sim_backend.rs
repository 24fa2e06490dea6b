//! The `sim` backend: the simulator's gripper servo bus over iceoryx2.

use std::time::Duration;

use temper_protocol::Header;
use temper_protocol::servo::{
    GripperBusStateTopic, GripperBusWriteTopic, MAX_SERVOS, ServoBusState, ServoBusWrite,
};
use temper_runtime::channel::{Receiver, Role, Sender, SpinBudget};
use temper_runtime::{Actor, RuntimeError};

use crate::{BackendFault, FingerReadings, GripperBackend};

/// The simulator's servo bus, addressed like a Dynamixel bus (sync-write goals, read state).
pub struct SimBackend<'a> {
    actor: &'a Actor,
    tx: Sender<GripperBusWriteTopic>,
    rx: Receiver<GripperBusStateTopic>,
    ids: [u8; 2],
    reply_timeout: Duration,
    seq: u64,
    trace_id: u64,
}

impl<'a> SimBackend<'a> {
    /// Connects to the simulator's bus of the actor's rig, waiting up to `connect_timeout`.
    pub fn connect(
        actor: &'a Actor,
        ids: [u8; 2],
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
            ids,
            reply_timeout,
            seq: 0,
            trace_id: 0,
        })
    }

    fn exchange(&mut self, goals: Option<[u16; 2]>) -> Result<FingerReadings, BackendFault> {
        self.seq += 1;
        let seq = self.seq;
        let mut msg = ServoBusWrite {
            header: Header::new(seq, self.trace_id),
            count: 2,
            write: u8::from(goals.is_some()),
            ids: [0; MAX_SERVOS],
            goal_position: [0; MAX_SERVOS],
        };
        msg.ids[..2].copy_from_slice(&self.ids);
        if let Some(g) = goals {
            msg.goal_position[..2].copy_from_slice(&g);
        }
        self.tx.request(msg).map_err(transport)?;
        let reply = self
            .rx
            .recv_reply(self.actor, seq, self.reply_timeout, SpinBudget::default())
            .map_err(|e| match e {
                RuntimeError::NoReply { seq, waited, .. } => BackendFault::Timeout { seq, waited },
                other => transport(other),
            })?;
        readings_from(&reply, self.ids)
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

impl GripperBackend for SimBackend<'_> {
    fn read(&mut self) -> Result<FingerReadings, BackendFault> {
        self.exchange(None)
    }

    fn write_goals(&mut self, goals: [u16; 2]) -> Result<FingerReadings, BackendFault> {
        self.exchange(Some(goals))
    }

    fn set_trace(&mut self, trace_id: u64) {
        self.trace_id = trace_id;
    }
}

#[cfg(test)]
mod tests {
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
    }
}
