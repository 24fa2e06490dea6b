//! The orchestrator's iceoryx2 endpoint: a dedicated thread that receives learner reports and
//! heartbeats and forwards them to the async supervisor (iceoryx2 ports are `!Send`, so they
//! stay on this thread).

use std::thread::JoinHandle;

use temper_protocol::control::{ActorKind, Heartbeat, HeartbeatTopic, Report, ReportTopic};
use temper_runtime::ControlReceiver;
use temper_runtime::channel::Role;
use temper_runtime::shutdown::Shutdown;
use temper_runtime::{Actor, ActorArgs, Flow, RuntimeError};
use tokio::sync::mpsc::UnboundedSender;

/// A message from the data plane's processes, on this host or (in a lab of several hosts)
/// through their agents.
#[derive(Debug)]
pub enum Inbound {
    /// A learner's report.
    Report(Report),
    /// An actor's heartbeat.
    Heartbeat(Heartbeat),
    /// A control message that did not decode (named, never dropped silently).
    Malformed(String),
    /// A report of a process on another host, with the learner's checkpoint as it stood.
    Remote {
        /// The host.
        host: String,
        /// The process-table id of the learner that sent it, when its agent knows it.
        from: Option<usize>,
        /// The report.
        report: Report,
        /// The learner's checkpoint file.
        checkpoint: Option<Vec<u8>>,
    },
    /// Process `id` (on another host) sent a heartbeat.
    Beat(usize),
    /// Hosts joining, refused, lost; answers to start requests.
    Cluster(crate::cluster::ClusterEvent),
}

/// The running control-plane thread.
pub struct ControlPlane {
    shutdown: Shutdown,
    handle: Option<JoinHandle<Result<(), RuntimeError>>>,
}

impl ControlPlane {
    /// Creates the deployment's control services in `domain` and starts forwarding to `tx`.
    /// Returns once the services exist, so learners can connect.
    pub fn start(domain: &str, tx: UnboundedSender<Inbound>) -> anyhow::Result<Self> {
        let shutdown = Shutdown::never();
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let args = ActorArgs::new(domain, "deployment");
        let flag = shutdown.clone();
        let handle = std::thread::Builder::new()
            .name("control-plane".into())
            .spawn(move || {
                let setup = (|| {
                    let actor = Actor::with_shutdown(ActorKind::Orchestrator, &args, flag)?;
                    let reports = ControlReceiver::<ReportTopic>::open(&actor, Role::Serve)?;
                    let beats = ControlReceiver::<HeartbeatTopic>::open(&actor, Role::Serve)?;
                    Ok::<_, RuntimeError>((actor, reports, beats))
                })();
                let (actor, reports, beats) = match setup {
                    Ok(v) => {
                        let _ = ready_tx.send(Ok(()));
                        v
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e.to_string()));
                        return Err(e);
                    }
                };
                let mut forward = || {
                    while let Some(msg) = reports.try_recv()? {
                        let _ = tx.send(
                            msg.map_or_else(|e| Inbound::Malformed(e.to_string()), Inbound::Report),
                        );
                    }
                    while let Some(msg) = beats.try_recv()? {
                        let _ = tx.send(msg.map_or_else(
                            |e| Inbound::Malformed(e.to_string()),
                            Inbound::Heartbeat,
                        ));
                    }
                    Ok::<_, RuntimeError>(Flow::Continue)
                };
                actor.serve(&[&reports, &beats], &mut forward)?;
                // What arrived between the last wake-up and the stop is forwarded too.
                forward().map(|_| ())
            })?;
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(Self {
                shutdown,
                handle: Some(handle),
            }),
            Ok(Err(e)) => anyhow::bail!("cannot create the control plane: {e}"),
            Err(_) => anyhow::bail!("the control-plane thread died while starting"),
        }
    }

    /// Drains what is queued, stops the thread and drops its iceoryx2 node.
    pub fn stop(mut self) -> anyhow::Result<()> {
        self.shutdown.request();
        match self.handle.take().map(JoinHandle::join) {
            Some(Ok(Err(e))) => Err(e.into()),
            Some(Err(_)) => anyhow::bail!("the control-plane thread panicked"),
            _ => Ok(()),
        }
    }
}

impl Drop for ControlPlane {
    fn drop(&mut self) {
        self.shutdown.request();
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
