//! S1's sim backend: the arm of a simulated rig, over the simulator's arm bus (iceoryx2).

use std::time::Duration;

use temper_protocol::Header;
use temper_protocol::arm::{SimArmCommand, SimArmCommandTopic, SimArmStateTopic};
use temper_runtime::{Actor, Receiver, RuntimeError, Sender};

use crate::backend::BackendFault;
use crate::coin::backend::{ArmBackend, ToolGoal};
use crate::sim_link::{fault, open_sim_link};

/// Moves the simulator's arm: one [`SimArmCommand`] per motion, then waits for the
/// [`SimArmStateTopic`] reply with the same `seq`.
pub struct SimArm<'a> {
    actor: &'a Actor,
    tx: Sender<SimArmCommandTopic>,
    rx: Receiver<SimArmStateTopic>,
    seq: u64,
    trace_id: u64,
    reply_timeout: Duration,
}

impl<'a> SimArm<'a> {
    /// Connects to the rig's simulator, waiting up to `connect_timeout` for it to serve the arm
    /// bus (a simulator of another protocol version is refused).
    pub fn connect(
        actor: &'a Actor,
        connect_timeout: Duration,
        reply_timeout: Duration,
    ) -> Result<Self, RuntimeError> {
        let (tx, rx) =
            open_sim_link::<SimArmCommandTopic, SimArmStateTopic>(actor, connect_timeout)?;
        Ok(Self {
            actor,
            tx,
            rx,
            seq: 0,
            trace_id: 0,
            reply_timeout,
        })
    }
}

impl ArmBackend for SimArm<'_> {
    fn move_to(&mut self, goal: &ToolGoal) -> Result<[f32; 3], BackendFault> {
        self.seq += 1;
        self.tx
            .request(SimArmCommand {
                header: Header::new(self.seq, self.trace_id),
                target_m: goal.position_m,
            })
            .map_err(fault)?;
        let state = self
            .rx
            .recv_reply(self.actor, self.seq, self.reply_timeout, self.actor.spin())
            .map_err(fault)?;
        Ok(state.position_m)
    }

    fn set_trace(&mut self, trace_id: u64) {
        self.trace_id = trace_id;
    }
}
