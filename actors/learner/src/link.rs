//! One rig part as a learner's client: a request channel, its reply channel, and the call that
//! sends one request and waits for the reply echoing its seq and trace. Shared by the coin rig
//! ([`crate::coin::process_rig`]) and the S0 rig ([`crate::graspability::process_rig`]).

use std::time::Duration;

use temper_protocol::Header;
use temper_protocol::header::Message;
use temper_protocol::topic::Topic;
use temper_runtime::channel::{Receiver, Role, Sender, SpinBudget};
use temper_runtime::{Actor, RuntimeError};

use crate::rig_error::{Device, RigError};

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

/// Checks that a reply to `request` (its seq already matched) carries the request's trace id: a
/// stray reply of another episode or trial is refused, never read as this one's.
pub(crate) fn same_trace(device: Device, request: &Header, reply: &Header) -> Result<(), RigError> {
    if reply.trace_id == request.trace_id {
        Ok(())
    } else {
        Err(RigError::StrayReply {
            device,
            seq: request.seq,
            request_trace: request.trace_id,
            reply_trace: reply.trace_id,
        })
    }
}

/// Sends `msg` on `link` and waits for the reply that echoes its seq; a reply with another
/// trace id is refused ([`RigError::StrayReply`]).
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
    same_trace(link.device, &h, reply.header())?;
    Ok(reply)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reply_with_another_trace_is_refused_naming_both_ids() {
        let request = Header::new(7, 1111);
        assert!(same_trace(Device::Gripper, &request, &request.reply()).is_ok());
        let stray = Header::new(7, 2222);
        let e = same_trace(Device::Gripper, &request, &stray).unwrap_err();
        assert!(
            matches!(
                e,
                RigError::StrayReply {
                    device: Device::Gripper,
                    seq: 7,
                    request_trace: 1111,
                    reply_trace: 2222,
                }
            ),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "gripper answered request 7 of trace 1111 with trace 2222"
        );
    }
}
