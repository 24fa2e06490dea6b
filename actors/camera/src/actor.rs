//! The camera actor: serves coin requests from the smart-camera link over iceoryx2.

use anyhow::Context as _;
use temper_protocol::camera::{CoinDetectionTopic, CoinRequestTopic};
use temper_protocol::control::ActorKind;
use temper_protocol::frame::FrameRequestTopic;
use temper_runtime::channel::Role;
use temper_runtime::frame_channel::FrameSender;
use temper_runtime::{Actor, ActorArgs, Flow, Receiver, Sender};

use crate::coin::SmartCameraLink;
use crate::coin::detection::detection;
use crate::config::Config;
use crate::graspability::DepthSource;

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
    // S0: depth frames on request, rendered from the simulator's world or replayed from PCD.
    let frame_rx = Receiver::<FrameRequestTopic>::open(&actor, Role::Serve)?;
    let mut depth = match DepthSource::open(&actor, &cfg)? {
        Some(source) => {
            let frames = FrameSender::open(&actor, source.points())?;
            Some((source, frames))
        }
        None => None,
    };
    actor.serve(&[&rx, &frame_rx], || {
        while let Some(req) = frame_rx.try_recv()? {
            let _span =
                tracing::debug_span!("frame", trace = req.header.trace_id, seq = req.header.seq)
                    .entered();
            match depth.as_mut() {
                Some((source, frames)) => {
                    if let Err(e) = source.capture(&actor, &req, frames) {
                        tracing::warn!("depth frame {} not taken: {e}", req.header.seq);
                    }
                }
                None => tracing::warn!(
                    "frame request {} refused: this camera has no depth source",
                    req.header.seq
                ),
            }
        }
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
