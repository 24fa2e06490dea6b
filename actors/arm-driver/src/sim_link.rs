//! The link of both papers' sim backends to the rig's simulator: a command/state pair of
//! services opened as a client, and the transport errors as the faults they mean.

use std::time::Duration;

use temper_runtime::channel::Role;
use temper_runtime::{Actor, Receiver, RuntimeError, Sender};

use crate::backend::BackendFault;

/// Opens a command/state link to the rig's simulator as a client and waits until the
/// simulator receives commands (a simulator of another protocol version is refused).
pub(crate) fn open_sim_link<C: temper_protocol::Topic, S: temper_protocol::Topic>(
    actor: &Actor,
    connect_timeout: Duration,
) -> Result<(Sender<C>, Receiver<S>), RuntimeError> {
    let rx = Receiver::<S>::open(actor, Role::Connect(connect_timeout))?;
    let tx = Sender::<C>::open(actor, Role::Connect(connect_timeout))?;
    tx.wait_for_receiver(actor, connect_timeout)?;
    Ok((tx, rx))
}

/// A transport error as the backend fault it means.
pub(crate) fn fault(e: RuntimeError) -> BackendFault {
    match e {
        RuntimeError::NoReply { waited, .. } => BackendFault::NoReply { waited },
        RuntimeError::PeerMissing { service, .. } => BackendFault::NotListening(service),
        RuntimeError::Shutdown => BackendFault::Shutdown,
        other => BackendFault::Link(other.to_string()),
    }
}
