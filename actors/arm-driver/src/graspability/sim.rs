//! The S0 sim backend: the Cyton of a simulated rig, over the simulator's tool link (iceoryx2).

use std::time::Duration;

use temper_protocol::Header;
use temper_protocol::s0_trial::{SimToolCommand, SimToolCommandTopic, SimToolStateTopic};
use temper_runtime::{Actor, Receiver, RuntimeError, Sender};

use crate::backend::BackendFault;
use crate::graspability::backend::{ToolBackend, ToolMove, ToolState, approach_wire};
use crate::sim_link::fault;

/// Moves the simulator's tool: one [`SimToolCommand`] per planned step, then waits for the
/// [`SimToolStateTopic`] reply with the same `seq`.
pub struct SimTool<'a> {
    actor: &'a Actor,
    tx: Sender<SimToolCommandTopic>,
    rx: Receiver<SimToolStateTopic>,
    seq: u64,
    trace_id: u64,
    reply_timeout: Duration,
}

impl<'a> SimTool<'a> {
    /// Connects to the rig's simulator, waiting up to `connect_timeout` for it to serve the tool
    /// link (a simulator of another protocol version is refused).
    pub fn connect(
        actor: &'a Actor,
        connect_timeout: Duration,
        reply_timeout: Duration,
    ) -> Result<Self, RuntimeError> {
        let (tx, rx) = crate::sim_link::open_sim_link::<SimToolCommandTopic, SimToolStateTopic>(
            actor,
            connect_timeout,
        )?;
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

impl ToolBackend for SimTool<'_> {
    fn move_tool(&mut self, m: &ToolMove) -> Result<ToolState, BackendFault> {
        self.seq += 1;
        self.tx
            .request(SimToolCommand {
                header: Header::new(self.seq, self.trace_id),
                tool_pose: m.tool_pose,
                joints: m.joints,
                duration_s: m.duration_s,
                step: m.step as u32,
                approach: approach_wire(m.approach),
            })
            .map_err(fault)?;
        let state = self
            .rx
            .recv_reply(self.actor, self.seq, self.reply_timeout, self.actor.spin())
            .map_err(fault)?;
        Ok(ToolState {
            tool_pose: state.tool_pose,
            holding: state.holding != 0,
            device_time_ns: state.sim_time_ns,
        })
    }

    fn set_trace(&mut self, trace_id: u64) {
        self.trace_id = trace_id;
    }
}
