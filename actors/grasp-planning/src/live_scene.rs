//! What a live request plans on: perception's latest edge cloud and the percept of the same
//! frame, joined by the frame's header.
//!
//! Perception publishes, per frame, the edge clouds H of the percept's objects (concatenated in
//! the percept's order, each `objects[i].edges` points, in the percept's table frame) with the
//! frame's [`FrameHeader`], and then the [`ScenePercept`] itself; both echo the frame's `seq` and
//! trace id. Only the newest edge cloud is kept ("the latest frame"), and the last few percepts,
//! so the one of the same frame is found whichever of the two arrives first.

use std::collections::VecDeque;

use nalgebra::Point3;
use temper_protocol::frame::FrameHeader;
use temper_protocol::percept::ScenePercept;

/// Percepts kept for the join (the percept topic's queue depth).
const PERCEPTS_KEPT: usize = 8;

/// One frame's edge points, as perception sent them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EdgeCloud {
    /// The frame's header (seq, trace id, camera pose).
    pub frame: FrameHeader,
    /// The carried objects' edge points, concatenated, table frame, m.
    pub points: Vec<Point3<f64>>,
}

/// The newest edge cloud and the latest percepts.
#[derive(Debug, Default)]
pub struct LiveScene {
    edges: Option<EdgeCloud>,
    percepts: VecDeque<ScenePercept>,
}

impl LiveScene {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// Keeps this edge cloud as the newest (the previous one's buffer is reused).
    pub fn store_edges(&mut self, frame: &FrameHeader, points: &[[f32; 3]]) {
        let cloud = self.edges.get_or_insert_with(EdgeCloud::default);
        cloud.frame = *frame;
        cloud.points.clear();
        cloud.points.extend(
            points
                .iter()
                .map(|p| Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))),
        );
    }

    /// Keeps this percept (the oldest kept one goes when the cache is full).
    pub fn store_percept(&mut self, percept: &ScenePercept) {
        if self.percepts.len() == PERCEPTS_KEPT {
            self.percepts.pop_front();
        }
        self.percepts.push_back(*percept);
    }

    /// The newest edge cloud, if it belongs to trace `trace_id`, with the percept of its frame.
    pub fn matching(&self, trace_id: u64) -> Option<(&EdgeCloud, &ScenePercept)> {
        let cloud = self.edges.as_ref()?;
        let frame = &cloud.frame.header;
        if frame.trace_id != trace_id {
            return None;
        }
        let percept = self
            .percepts
            .iter()
            .rev()
            .find(|p| p.header.seq == frame.seq && p.header.trace_id == frame.trace_id)?;
        Some((cloud, percept))
    }

    /// The (seq, trace id) of the newest edge cloud, for a timeout's reason.
    pub fn newest_frame(&self) -> Option<(u64, u64)> {
        self.edges
            .as_ref()
            .map(|c| (c.frame.header.seq, c.frame.header.trace_id))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use temper_protocol::Header;
    use temper_protocol::percept::{MAX_OBJECTS, ObjectSummary, PerceptOutcome};

    use super::*;

    /// A frame header of request `seq` in trace `trace`, camera at the world origin.
    pub(crate) fn frame(seq: u64, trace: u64) -> FrameHeader {
        FrameHeader {
            header: Header::new(seq, trace),
            width: 640,
            height: 480,
            camera_pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            ..FrameHeader::default()
        }
    }

    /// A `Seen` percept of frame (seq, trace) with these objects, identity camera → table.
    pub(crate) fn percept(seq: u64, trace: u64, objects: &[ObjectSummary]) -> ScenePercept {
        let mut carried = [ObjectSummary::default(); MAX_OBJECTS];
        carried[..objects.len()].copy_from_slice(objects);
        ScenePercept {
            header: Header::new(seq, trace),
            outcome: PerceptOutcome::Seen as u32,
            table: [0.0, 0.0, 1.0, 0.0],
            camera_to_table: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            count: objects.len() as u32,
            objects_total: objects.len() as u32,
            objects: carried,
            reason: temper_protocol::Reason::EMPTY,
        }
    }

    #[test]
    fn the_newest_cloud_joins_the_percept_of_its_frame() {
        let mut scene = LiveScene::new();
        assert!(scene.matching(5).is_none());
        scene.store_edges(&frame(16, 5), &[[0.3, 0.0, 0.02]]);
        // The percept of the frame has not come yet.
        assert!(scene.matching(5).is_none());
        scene.store_percept(&percept(15, 5, &[]));
        assert!(scene.matching(5).is_none());
        scene.store_percept(&percept(16, 5, &[]));
        let (cloud, p) = scene.matching(5).unwrap();
        assert_eq!((cloud.frame.header.seq, p.header.seq), (16, 16));
        assert_eq!(
            cloud.points,
            vec![Point3::new(0.3f32 as f64, 0.0, 0.02f32 as f64)]
        );
        // Another trial's request does not take it.
        assert!(scene.matching(6).is_none());
        // A newer frame replaces the cloud; its percept may come first.
        scene.store_percept(&percept(17, 5, &[]));
        scene.store_edges(&frame(17, 5), &[]);
        assert_eq!(scene.matching(5).unwrap().0.frame.header.seq, 17);
        assert_eq!(scene.newest_frame(), Some((17, 5)));
    }

    #[test]
    fn old_percepts_are_let_go() {
        let mut scene = LiveScene::new();
        scene.store_edges(&frame(0, 1), &[]);
        for seq in 0..(PERCEPTS_KEPT as u64 + 1) {
            scene.store_percept(&percept(seq, 1, &[]));
        }
        assert!(scene.matching(1).is_none());
    }
}
