//! The grasp-planning actor: serves `GraspPairsRequest` → `GraspPairs` on its rig, from the
//! stored fixtures or live from perception's edge clouds ([`PairsService`] holds the logic).

use std::time::{Duration, Instant};

use temper_protocol::control::ActorKind;
use temper_protocol::frame::FrameHeader;
use temper_protocol::percept::ScenePerceptTopic;
use temper_protocol::s0_trial::{GraspPairsRequestTopic, GraspPairsTopic};
use temper_runtime::channel::Role;
use temper_runtime::slice_channel::{EDGES_PATH, SliceReceiver};
use temper_runtime::{Actor, ActorArgs, Flow, Receiver, RuntimeError, Sender};

use crate::config::Config;
use crate::pairs_service::PairsService;

/// Runs the grasp-planning actor of one rig until shutdown.
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    let cfg: Config = args.parse_config()?;
    cfg.validate()?;
    let actor = Actor::start(ActorKind::GraspPlanning, args)?;
    serve_pairs(&actor, &cfg)
}

/// Serves pair requests as `actor` (a grasp-planning actor, started by the caller; embedded
/// tests give it their own shutdown flag) with a validated `cfg`, until shutdown.
pub fn serve_pairs(actor: &Actor, cfg: &Config) -> anyhow::Result<()> {
    // Requests first, so a learner that asks while perception is awaited is queued, not lost.
    let requests = Receiver::<GraspPairsRequestTopic>::open(actor, Role::Serve)?;
    let replies = Sender::<GraspPairsTopic>::open(actor, Role::Serve)?;
    let percepts = match open_percepts(actor, cfg.connect_timeout_s.duration()) {
        Err(RuntimeError::Shutdown) => return Ok(()),
        other => other?,
    };
    // Perception opens its edge clouds before its percepts: they exist by now, or are created
    // here with the same settings and found by perception when it starts.
    let edges = SliceReceiver::<FrameHeader>::open(actor, EDGES_PATH, Role::Serve)?;
    let mut service = PairsService::new(cfg);
    tracing::info!(
        fixtures = %cfg.fixtures_dir.display(),
        "grasp planning serving"
    );
    actor.serve(&[&requests, &percepts, &edges], || {
        // Edge clouds before percepts: perception sends a frame's cloud first.
        while let Some(slice) = edges.try_recv()? {
            service.on_edges(slice.header(), slice.points());
        }
        while let Some(p) = percepts.try_recv()? {
            service.on_percept(&p);
        }
        while let Some(req) = requests.try_recv()? {
            let _span =
                tracing::debug_span!("pairs", trace = req.header.trace_id, seq = req.header.seq)
                    .entered();
            if let Some(reply) = service.on_request(&req, Instant::now()) {
                replies.send(reply)?;
            }
        }
        // The tick wakes this loop at least every 100 ms, so waits end on time.
        for reply in service.poll(Instant::now()) {
            replies.send(reply)?;
        }
        Ok::<_, anyhow::Error>(Flow::Continue)
    })?;
    Ok(())
}

/// Perception's percepts: waits up to `timeout` for perception (refusing one of another
/// protocol version); if it does not come, opens the topic anyway, so fixture requests are
/// served and perception is picked up whenever it starts.
fn open_percepts(
    actor: &Actor,
    timeout: Duration,
) -> Result<Receiver<ScenePerceptTopic>, RuntimeError> {
    match Receiver::<ScenePerceptTopic>::open(actor, Role::Connect(timeout)) {
        Err(RuntimeError::PeerMissing { service, waited }) => {
            tracing::warn!(
                "perception's `{service}` not served after {waited:?}; live requests wait for it"
            );
            Receiver::<ScenePerceptTopic>::open(actor, Role::Serve)
        }
        other => other,
    }
}
