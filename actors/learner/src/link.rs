//! One rig part as a learner's client: a request channel, its reply channel, and the call that
//! sends one request and waits for the reply echoing its seq. Shared by the coin rig
//! ([`crate::process_rig`]) and the S0 rig ([`crate::s0_process_rig`]).

use std::time::Duration;

use temper_protocol::header::Message;
use temper_protocol::topic::Topic;
use temper_runtime::channel::{Receiver, Role, Sender, SpinBudget};
use temper_runtime::{Actor, RuntimeError};

use crate::rig::{Device, RigError};

/// How long to wait for the rig.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Timing {
    /// For each service at connect, and for its receiver.
    pub connect: Duration,
    /// For each reply.
    pub reply: Duration,
    /// Spin before a reply wait blocks.
    pub spin: Duration,
}

/// The request and reply channel of one rig part.
pub(crate) struct Link<Q: Topic, P: Topic> {
    pub(crate) device: Device,
    pub(crate) tx: Sender<Q>,
    pub(crate) rx: Receiver<P>,
}

impl<Q: Topic, P: Topic> Link<Q, P> {
    /// Opens both channels as a client: waits for the peer's services, and refuses a peer of
    /// another protocol version with [`RuntimeError::ProtocolMismatch`].
    pub(crate) fn open(
        actor: &Actor,
        device: Device,
        connect: Duration,
    ) -> Result<Self, RuntimeError> {
        Ok(Self {
            device,
            tx: Sender::open(actor, Role::Connect(connect))?,
            rx: Receiver::open(actor, Role::Connect(connect))?,
        })
    }
}

/// A runtime error of `device` as a rig error (shutdown is [`RigError::Interrupted`]).
pub(crate) fn transport(device: Device, error: RuntimeError) -> RigError {
    match error {
        RuntimeError::Shutdown => RigError::Interrupted,
        error => RigError::Transport { device, error },
    }
}

/// Sends `msg` on `link` and waits for the reply that echoes its seq.
pub(crate) fn call<Q: Topic, P: Topic>(
    actor: &Actor,
    link: &Link<Q, P>,
    msg: Q::Payload,
    timing: Timing,
) -> Result<P::Payload, RigError> {
    let h = *msg.header();
    let _span = tracing::debug_span!("req", device = %link.device, seq = h.seq).entered();
    link.tx
        .request(msg)
        .map_err(|e| transport(link.device, e))?;
    let reply = link
        .rx
        .recv_reply(actor, h.seq, timing.reply, SpinBudget(timing.spin))
        .map_err(|e| transport(link.device, e))?;
    if reply.header().trace_id != h.trace_id {
        tracing::warn!(
            "{} replied to request {} with trace {} instead of {}",
            link.device,
            h.seq,
            reply.header().trace_id,
            h.trace_id
        );
    }
    Ok(reply)
}
