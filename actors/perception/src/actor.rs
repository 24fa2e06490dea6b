//! The perception actor: reads each depth frame in place from shared memory, perceives it
//! (SPEC §1) and publishes a [`ScenePercept`] that echoes the frame's request.

use std::time::Duration;

use serde::{Deserialize, Serialize};
use temper_protocol::Reason;
use temper_protocol::control::ActorKind;
use temper_protocol::percept::{
    MAX_OBJECTS, ObjectSummary, PerceptOutcome, ScenePercept, ScenePerceptTopic,
};
use temper_protocol::s0_scene::pose_to_wire;
use temper_runtime::channel::Role;
use temper_runtime::frame_channel::FrameReceiver;
use temper_runtime::{Actor, ActorArgs, Flow, Sender};

use crate::{ObjectPercept, PerceptionConfig, Scene, perceive};

/// The actor's configuration (JSON from `--config`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ActorConfig {
    /// SPEC §1's pipeline settings.
    pub scene: PerceptionConfig,
    /// How long to wait for the camera at start, s.
    pub connect_timeout_s: f64,
}

impl Default for ActorConfig {
    fn default() -> Self {
        Self {
            scene: PerceptionConfig::default(),
            connect_timeout_s: 20.0,
        }
    }
}

fn summary(o: &ObjectPercept) -> ObjectSummary {
    ObjectSummary {
        centroid: o.centroid.coords.into(),
        centroid_camera: o.centroid_camera.coords.into(),
        min: o.min.coords.into(),
        max: o.max.coords.into(),
        points: o.point_count as u32,
        edges: o.edge_count() as u32,
    }
}

/// The percept of a perceived scene (objects past [`MAX_OBJECTS`] are counted, not carried).
pub fn percept(header: temper_protocol::Header, scene: &Scene) -> ScenePercept {
    let mut objects = [ObjectSummary::default(); MAX_OBJECTS];
    for (slot, o) in objects.iter_mut().zip(&scene.objects) {
        *slot = summary(o);
    }
    let n = &scene.table.normal;
    ScenePercept {
        header,
        outcome: PerceptOutcome::Seen as u32,
        table: [n.x, n.y, n.z, scene.table.d],
        camera_to_table: pose_to_wire(&scene.camera_to_table),
        count: scene.objects.len().min(MAX_OBJECTS) as u32,
        objects_total: scene.objects.len() as u32,
        objects,
        reason: Reason::EMPTY,
    }
}

/// The percept of a frame that could not be perceived.
pub fn failed(header: temper_protocol::Header, why: &str) -> ScenePercept {
    ScenePercept {
        header,
        outcome: PerceptOutcome::Failed as u32,
        table: [0.0; 4],
        camera_to_table: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        count: 0,
        objects_total: 0,
        objects: [ObjectSummary::default(); MAX_OBJECTS],
        reason: Reason::new(why),
    }
}

/// Runs the perception actor of one rig until shutdown.
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    let cfg: ActorConfig = args.parse_config()?;
    cfg.scene.validate()?;
    if !(cfg.connect_timeout_s.is_finite() && cfg.connect_timeout_s > 0.0) {
        anyhow::bail!(
            "`connect_timeout_s` = {} must be positive seconds",
            cfg.connect_timeout_s
        );
    }
    let actor = Actor::start(ActorKind::Perception, args)?;
    let frames = FrameReceiver::open(
        &actor,
        Role::Connect(Duration::from_secs_f64(cfg.connect_timeout_s)),
    )?;
    let out = Sender::<ScenePerceptTopic>::open(&actor, Role::Serve)?;
    actor.serve(&[&frames], || {
        while let Some(frame) = frames.try_recv()? {
            let h = *frame.header();
            let _span =
                tracing::debug_span!("frame", trace = h.header.trace_id, seq = h.header.seq)
                    .entered();
            // Perceived in place: the points stay in the camera's shared memory.
            let reply = match perceive(
                frame.points(),
                h.width as usize,
                h.height as usize,
                &cfg.scene,
            ) {
                Ok(scene) => percept(h.header, &scene),
                Err(e) => {
                    tracing::warn!("frame {} not perceived: {e}", h.header.seq);
                    failed(h.header, &e.to_string())
                }
            };
            drop(frame);
            out.send(reply)?;
        }
        Ok::<_, anyhow::Error>(Flow::Continue)
    })?;
    Ok(())
}
