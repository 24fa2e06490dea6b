//! The camera actor: serves coin requests from the smart-camera link over iceoryx2.

use anyhow::Context as _;
use temper_protocol::camera::{CoinDetectionTopic, CoinRequestTopic};
use temper_protocol::control::ActorKind;
use temper_runtime::channel::Role;
use temper_runtime::{Actor, ActorArgs, Flow, Receiver, Sender};

use crate::config::Config;
use crate::detection::detection;
use crate::link::SmartCameraLink;

/// Runs the camera actor until shutdown: binds the smart-camera socket, then answers every
/// [`CoinRequestTopic`] request with a [`CoinDetectionTopic`] reply.
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    let cfg: Config = args.parse_config()?;
    let settings = cfg.udp.validate().context("camera configuration")?;
    let actor = Actor::start(ActorKind::Camera, args)?;
    let link = SmartCameraLink::open(&settings)?;
    tracing::info!(
        "smart camera: listening on udp {} ({}, answer timeout {:?})",
        link.local_addr(),
        link.mode(),
        settings.answer_timeout
    );
    let rx = Receiver::<CoinRequestTopic>::open(&actor, Role::Serve)?;
    let tx = Sender::<CoinDetectionTopic>::open(&actor, Role::Serve)?;
    actor.serve(&[&rx], || {
        while let Some(req) = rx.try_recv()? {
            let h = req.header;
            let _span = tracing::debug_span!("coin", trace = h.trace_id, seq = h.seq).entered();
            let answer = link.read(|| {
                actor.heartbeat();
                !actor.shutdown_requested()
            });
            match &answer {
                Ok(r) => tracing::debug!("smart camera: {r:?}"),
                Err(e) => tracing::warn!("smart camera: {e}"),
            }
            tx.send(detection(&h, &answer, link.malformed()))?;
        }
        Ok::<_, anyhow::Error>(Flow::Continue)
    })?;
    Ok(())
}
