//! The perception actor: reads each depth frame in place from shared memory, perceives it
//! (science §1) and publishes a [`ScenePercept`] that echoes the frame's request, preceded by the
//! edge clouds H of its objects on [`EDGES_PATH`] (for live grasp planning).

use serde::{Deserialize, Serialize};
use temper_protocol::control::ActorKind;
use temper_protocol::percept::{
    MAX_OBJECTS, ObjectSummary, PerceptOutcome, ScenePercept, ScenePerceptTopic,
};
use temper_protocol::s0_scene::pose_to_wire;
use temper_protocol::{Reason, Seconds};
use temper_runtime::channel::Role;
use temper_runtime::frame_channel::{FrameReceiver, Point};
use temper_runtime::slice_channel::{EDGES_PATH, SliceSender};
use temper_runtime::{Actor, ActorArgs, Flow, Sender};

use crate::{ObjectPercept, Perceiver, PerceptionConfig, Scene};

/// The actor's configuration (JSON from `--config`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ActorConfig {
    /// science §1's pipeline settings.
    pub scene: PerceptionConfig,
    /// How long to wait for the camera at start, s.
    pub connect_timeout_s: Seconds,
}

impl Default for ActorConfig {
    fn default() -> Self {
        Self {
            scene: PerceptionConfig::default(),
            connect_timeout_s: Seconds::lit(20.0),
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

/// Room for this many edge points at first; a larger H grows the shared memory.
const INITIAL_EDGE_POINTS: usize = 8192;

/// How many edge points the percept's carried objects (the first [`MAX_OBJECTS`]) have.
pub fn carried_edge_count(scene: &Scene) -> usize {
    scene
        .objects
        .iter()
        .take(MAX_OBJECTS)
        .map(|o| o.edges.len())
        .sum()
}

/// Point `i` of the carried objects' edge clouds concatenated in the percept's order, table
/// frame (the [`EDGES_PATH`] layout); `i` < [`carried_edge_count`].
pub fn carried_edge_point(scene: &Scene, mut i: usize) -> Point {
    for o in scene.objects.iter().take(MAX_OBJECTS) {
        if let Some(p) = o.edges.get(i) {
            return [p.x as f32, p.y as f32, p.z as f32];
        }
        i -= o.edges.len();
    }
    [f32::NAN; 3]
}

/// Runs the perception actor of one rig until shutdown.
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    let cfg: ActorConfig = args.parse_config()?;
    cfg.scene.validate()?;
    let actor = Actor::start(ActorKind::Perception, args)?;
    let frames = FrameReceiver::open(&actor, Role::Connect(cfg.connect_timeout_s.duration()))?;
    // The edge clouds before the percepts: a client that found the percepts finds them too.
    let edges = SliceSender::open(&actor, EDGES_PATH, INITIAL_EDGE_POINTS)?;
    let out = Sender::<ScenePerceptTopic>::open(&actor, Role::Serve)?;
    // The frame's working buffers, kept across frames: no per-frame scratch allocation.
    let mut perceiver = Perceiver::new();
    actor.serve(&[&frames], || {
        while let Some(frame) = frames.try_recv()? {
            let h = *frame.header();
            let _span =
                tracing::debug_span!("frame", trace = h.header.trace_id, seq = h.header.seq)
                    .entered();
            // Perceived in place: the points stay in the camera's shared memory.
            let perceived = perceiver.perceive(
                frame.points(),
                h.width as usize,
                h.height as usize,
                &cfg.scene,
            );
            drop(frame);
            // The frame's edge clouds first (none if it failed), so they are there for
            // whoever acts on the percept.
            let reply = match perceived {
                Ok(scene) => {
                    edges.send_with(h, carried_edge_count(&scene), |i| {
                        carried_edge_point(&scene, i)
                    })?;
                    percept(h.header, &scene)
                }
                Err(e) => {
                    tracing::warn!("frame {} not perceived: {e}", h.header.seq);
                    edges.send_with(h, 0, |_| [f32::NAN; 3])?;
                    failed(h.header, &e.to_string())
                }
            };
            out.send(reply)?;
        }
        Ok::<_, anyhow::Error>(Flow::Continue)
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use nalgebra::{Isometry3, Point3, Vector3};

    use super::*;
    use crate::TablePlane;

    fn object(edges: &[[f64; 3]]) -> ObjectPercept {
        ObjectPercept {
            centroid: Point3::origin(),
            centroid_camera: Point3::origin(),
            min: Point3::origin(),
            max: Point3::origin(),
            point_count: 100,
            edges: edges.iter().map(|&p| Point3::from(p)).collect(),
            occluding_edges: edges.len(),
        }
    }

    #[test]
    fn edge_clouds_are_concatenated_in_the_percepts_order_and_count() {
        let mut objects = vec![
            object(&[[0.1, 0.0, 0.0], [0.2, 0.0, 0.0]]),
            object(&[]),
            object(&[[0.3, 0.0, 0.01]]),
        ];
        // Objects past MAX_OBJECTS are not carried by the percept, nor are their edges.
        objects.extend((0..MAX_OBJECTS).map(|_| object(&[[9.0, 9.0, 9.0]])));
        let scene = Scene {
            table: TablePlane {
                normal: Vector3::z(),
                d: 1.0,
                inliers: 1000,
            },
            camera_to_table: Isometry3::identity(),
            objects,
            valid_points: 2000,
        };
        let p = percept(temper_protocol::Header::new(1, 2), &scene);
        let counted: u32 = p.objects[..p.count as usize].iter().map(|o| o.edges).sum();
        assert_eq!(carried_edge_count(&scene), 4);
        assert_eq!(counted, 4);
        let points: Vec<Point> = (0..4).map(|i| carried_edge_point(&scene, i)).collect();
        assert_eq!(
            points,
            vec![
                [0.1, 0.0, 0.0],
                [0.2, 0.0, 0.0],
                [0.3, 0.0, 0.01],
                [9.0, 9.0, 9.0]
            ]
        );
    }

    #[test]
    fn the_config_parses_strictly_and_refuses_seconds_out_of_range_naming_the_bound() {
        let c: ActorConfig = serde_json::from_str("{}").unwrap();
        assert_eq!(c, ActorConfig::default());
        assert_eq!(c.connect_timeout_s.get(), 20.0);
        let c: ActorConfig =
            serde_json::from_str(r#"{"connect_timeout_s":2.5,"scene":{"table":{"seed":7}}}"#)
                .unwrap();
        assert_eq!((c.connect_timeout_s.get(), c.scene.table.seed), (2.5, 7));
        assert_eq!(
            temper_protocol::seconds::out_of_bounds_accepted::<ActorConfig>(&["connect_timeout_s"]),
            Vec::<String>::new()
        );
        assert!(serde_json::from_str::<ActorConfig>(r#"{"connect_timeout":1}"#).is_err());
    }

    #[test]
    fn the_actor_refuses_a_bad_seconds_field_before_it_starts() {
        let mut args = temper_runtime::ActorArgs::new("temper-unused-domain", "rig0");
        args.config = Some(r#"{"connect_timeout_s":1e20}"#.into());
        let e = format!("{:#}", run(&args).unwrap_err());
        assert!(
            e.contains("`connect_timeout_s`") && e.contains("beyond the bound of 1000000 s"),
            "{e}"
        );
    }
}
