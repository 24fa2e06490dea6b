//! The grasp-planning actor's per-message logic, with no IPC: a [`GraspPairsRequest`] in, a
//! [`GraspPairs`] reply out, now (fixture source, bad requests) or once perception's edge cloud
//! of the request's trial is there (live source; see [`crate::live_scene`]).

use std::time::{Duration, Instant};

use temper_protocol::Header;
use temper_protocol::frame::FrameHeader;
use temper_protocol::percept::ScenePercept;
use temper_protocol::s0_trial::{GraspPairs, GraspPairsRequest, PairSource};
use temper_protocol::s0_world::ObjectKind;

use crate::config::{Config, LiveConfig};
use crate::fixture_source::FixtureSource;
use crate::live_plan::plan_live;
use crate::live_scene::LiveScene;
use crate::pairs_reply::{failed, planned};

/// Live requests that may wait at once (one learner drives a rig; more means a stuck peer).
pub const MAX_PENDING: usize = 8;

/// A live request waiting for its edge cloud.
#[derive(Debug, Clone, Copy)]
struct Pending {
    header: Header,
    object: ObjectKind,
    deadline: Instant,
}

/// Answers pair requests: fixtures at once, live requests when their frame is perceived.
#[derive(Debug)]
pub struct PairsService {
    fixtures: FixtureSource,
    live: LiveConfig,
    reply_timeout: Duration,
    scene: LiveScene,
    pending: Vec<Pending>,
}

impl PairsService {
    /// A service with this configuration (validated by the caller).
    pub fn new(cfg: &Config) -> Self {
        Self {
            fixtures: FixtureSource::new(&cfg.fixtures_dir),
            live: cfg.live.clone(),
            reply_timeout: cfg.reply_timeout_s.duration(),
            scene: LiveScene::new(),
            pending: Vec::with_capacity(MAX_PENDING),
        }
    }

    /// Handles one request: `Some(reply)` to send now, or `None` when a live request waits for
    /// its frame (answered by a later [`PairsService::poll`]).
    pub fn on_request(&mut self, req: &GraspPairsRequest, now: Instant) -> Option<GraspPairs> {
        let header = req.header.reply();
        let Some(object) = ObjectKind::from_wire(req.object) else {
            return Some(refuse(header, &format!("unknown object {}", req.object)));
        };
        match PairSource::from_wire(req.source) {
            Some(PairSource::Fixture) => Some(self.answer_fixture(header, object)),
            Some(PairSource::Live) => {
                let p = Pending {
                    header,
                    object,
                    deadline: now + self.reply_timeout,
                };
                // The frame may be here already.
                if let Some((cloud, percept)) = self.scene.matching(header.trace_id) {
                    return Some(self.answer_live(p, cloud, percept));
                }
                if self.pending.len() >= MAX_PENDING {
                    return Some(refuse(
                        header,
                        &format!("{MAX_PENDING} live requests already wait for their frames"),
                    ));
                }
                self.pending.push(p);
                None
            }
            None => Some(refuse(
                header,
                &format!("unknown pair source {}", req.source),
            )),
        }
    }

    /// Keeps perception's newest edge cloud.
    pub fn on_edges(&mut self, frame: &FrameHeader, points: &[[f32; 3]]) {
        self.scene.store_edges(frame, points);
    }

    /// Keeps one of perception's percepts.
    pub fn on_percept(&mut self, percept: &ScenePercept) {
        self.scene.store_percept(percept);
    }

    /// The replies of live requests whose frame has come (planned or failed), and of those
    /// whose wait ran out, in request order.
    pub fn poll(&mut self, now: Instant) -> Vec<GraspPairs> {
        let mut replies = Vec::new();
        let mut k = 0;
        while k < self.pending.len() {
            let p = self.pending[k];
            let reply = if let Some((cloud, percept)) = self.scene.matching(p.header.trace_id) {
                Some(self.answer_live(p, cloud, percept))
            } else if now >= p.deadline {
                Some(refuse(p.header, &self.timeout_reason(p.header.trace_id)))
            } else {
                None
            };
            match reply {
                Some(r) => {
                    replies.push(r);
                    self.pending.remove(k);
                }
                None => k += 1,
            }
        }
        replies
    }

    /// Live requests still waiting.
    pub fn pending(&self) -> usize {
        self.pending.len()
    }

    fn answer_fixture(&mut self, header: Header, object: ObjectKind) -> GraspPairs {
        match self.fixtures.pairs(object) {
            Ok(fixture) => {
                tracing::debug!(
                    object = object.name(),
                    pairs = fixture.count,
                    "fixture pairs"
                );
                planned(header, &fixture.pairs)
            }
            Err(why) => refuse(header, &why.to_string()),
        }
    }

    fn answer_live(
        &self,
        p: Pending,
        cloud: &crate::live_scene::EdgeCloud,
        percept: &ScenePercept,
    ) -> GraspPairs {
        match plan_live(cloud, percept, &self.live) {
            Ok(plan) => {
                tracing::info!(
                    object = p.object.name(),
                    frame = percept.header.seq,
                    edges = plan.edge_points,
                    generated = plan.generated,
                    feasible = plan.pairs.len(),
                    "live pairs"
                );
                planned(p.header, &plan.pairs)
            }
            Err(why) => refuse(p.header, &why.to_string()),
        }
    }

    fn timeout_reason(&self, trace_id: u64) -> String {
        let waited = self.reply_timeout.as_secs_f64();
        match self.scene.newest_frame() {
            Some((seq, trace)) => format!(
                "no perceived frame of trace {trace_id} within {waited} s (newest: frame {seq} of trace {trace})"
            ),
            None => format!("no edge cloud from perception within {waited} s"),
        }
    }
}

/// A `Failed` reply, logged.
fn refuse(header: Header, why: &str) -> GraspPairs {
    tracing::warn!(
        seq = header.seq,
        trace = header.trace_id,
        "pairs refused: {why}"
    );
    failed(header, why)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use nalgebra::Point3;
    use temper_protocol::percept::ObjectSummary;
    use temper_protocol::s0_trial::{MAX_PAIRS, PairsOutcome};

    use super::*;
    use crate::fixture_source::tests::{fixture, temp_dir};
    use crate::live_scene::tests::{frame, percept};

    fn request(seq: u64, trace: u64, object: u32, source: u32) -> GraspPairsRequest {
        GraspPairsRequest {
            header: Header::new(seq, trace),
            object,
            source,
        }
    }

    fn service(dir: &std::path::Path) -> PairsService {
        PairsService::new(&Config {
            fixtures_dir: dir.to_path_buf(),
            reply_timeout_s: temper_protocol::Seconds::lit(1.0),
            ..Config::default()
        })
    }

    const FIXTURE: u32 = PairSource::Fixture as u32;
    const LIVE: u32 = PairSource::Live as u32;

    #[test]
    fn a_fixture_request_gets_the_stored_pairs_in_order() {
        let dir = temp_dir("service-fixture");
        let stored = fixture(ObjectKind::Cube, 4);
        stored.save(&dir.join("cube.pairs.json")).unwrap();
        let mut s = service(&dir);
        let cube = ObjectKind::Cube.to_wire();
        let reply = s
            .on_request(&request(5, 99, cube, FIXTURE), Instant::now())
            .unwrap();
        assert_eq!(reply.header.seq, 5);
        assert_eq!(reply.header.trace_id, 99);
        assert_eq!(reply.outcome, PairsOutcome::Planned as u32);
        assert_eq!((reply.count, reply.total), (4, 4));
        let p = &stored.pairs[3];
        assert_eq!(
            reply.pairs[3],
            [p.p1.x, p.p1.y, p.p1.z, p.p2.x, p.p2.y, p.p2.z]
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_large_fixture_is_cut_at_max_pairs() {
        let dir = temp_dir("service-large");
        fixture(ObjectKind::Ball, MAX_PAIRS + 10)
            .save(&dir.join("ball.pairs.json"))
            .unwrap();
        let mut s = service(&dir);
        let req = request(1, 1, ObjectKind::Ball.to_wire(), FIXTURE);
        let reply = s.on_request(&req, Instant::now()).unwrap();
        assert_eq!(reply.count as usize, MAX_PAIRS);
        assert_eq!(reply.total as usize, MAX_PAIRS + 10);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn bad_requests_and_missing_fixtures_fail_with_a_reason() {
        let dir = temp_dir("service-bad");
        std::fs::write(dir.join("pin.pairs.json"), "[]").unwrap();
        let mut s = service(&dir);
        let now = Instant::now();
        let reason = |r: GraspPairs| {
            assert_eq!(r.outcome, PairsOutcome::Failed as u32);
            assert_eq!(r.count, 0);
            r.reason.as_str().to_string()
        };
        let r = s.on_request(&request(1, 1, 0, FIXTURE), now).unwrap();
        assert_eq!(reason(r), "unknown object 0");
        let r = s.on_request(&request(2, 1, 9, LIVE), now).unwrap();
        assert_eq!(reason(r), "unknown object 9");
        let r = s.on_request(&request(3, 1, 1, 0), now).unwrap();
        assert_eq!(reason(r), "unknown pair source 0");
        let r = s.on_request(&request(4, 1, ObjectKind::Cube.to_wire(), FIXTURE), now);
        assert!(reason(r.unwrap()).starts_with("fixture cube.pairs.json: No such file"));
        let r = s.on_request(&request(5, 1, ObjectKind::Pin.to_wire(), FIXTURE), now);
        assert!(reason(r.unwrap()).starts_with("fixture pin.pairs.json: fixture JSON"));
        assert_eq!(s.pending(), 0);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A 5 cm cube's section outlines at world (0.30, 0), every 5 mm.
    fn cube() -> (Vec<[f32; 3]>, ObjectSummary) {
        let mut h = Vec::new();
        for layer in 0..=10 {
            let z = layer as f64 * 0.005;
            for k in 0..10 {
                let t = -0.025 + k as f64 * 0.005;
                for (x, y) in [(0.025, t), (-t, 0.025), (-0.025, -t), (t, -0.025)] {
                    h.push([(0.30 + x) as f32, y as f32, z as f32]);
                }
            }
        }
        let summary = ObjectSummary {
            centroid: [0.30, 0.0, 0.025],
            min: [0.275, -0.025, 0.0],
            max: [0.325, 0.025, 0.05],
            points: 1000,
            edges: h.len() as u32,
            ..ObjectSummary::default()
        };
        (h, summary)
    }

    #[test]
    fn a_live_request_waits_for_its_frame_and_plans_on_it() {
        let mut s = service(Path::new("/nonexistent"));
        let t0 = Instant::now();
        let req = request(40, 7, ObjectKind::Cube.to_wire(), LIVE);
        // An older trial's frame is here: not this one's.
        let (h, summary) = cube();
        s.on_edges(&frame(3, 6), &h);
        s.on_percept(&percept(3, 6, &[summary]));
        assert!(s.on_request(&req, t0).is_none());
        assert!(s.poll(t0 + Duration::from_millis(100)).is_empty());
        s.on_edges(&frame(16, 7), &h);
        assert!(s.poll(t0 + Duration::from_millis(200)).is_empty());
        s.on_percept(&percept(16, 7, &[summary]));
        let replies = s.poll(t0 + Duration::from_millis(300));
        assert_eq!(replies.len(), 1);
        let r = &replies[0];
        assert_eq!((r.header.seq, r.header.trace_id), (40, 7));
        assert_eq!(r.outcome, PairsOutcome::Planned as u32, "{:?}", r.reason);
        assert!(r.count > 0 && r.count == r.total.min(MAX_PAIRS as u32));
        let mid = |w: &[f64; 6]| Point3::new(0.5 * (w[0] + w[3]), 0.5 * (w[1] + w[4]), 0.0);
        assert!((mid(&r.pairs[0]) - Point3::new(0.30, 0.0, 0.0)).norm() < 0.03);
        assert_eq!(s.pending(), 0);
        // A second request of the same trial is answered at once from the kept frame.
        let again = s.on_request(&request(41, 7, 1, LIVE), t0).unwrap();
        assert_eq!((again.header.seq, again.count), (41, r.count));
    }

    #[test]
    fn a_live_request_without_its_frame_times_out_with_a_reason() {
        let mut s = service(Path::new("/nonexistent"));
        let t0 = Instant::now();
        assert!(s.on_request(&request(1, 5, 2, LIVE), t0).is_none());
        assert!(s.poll(t0 + Duration::from_millis(999)).is_empty());
        let r = s.poll(t0 + Duration::from_secs(1)).pop().unwrap();
        assert_eq!(r.outcome, PairsOutcome::Failed as u32);
        assert_eq!(
            r.reason.as_str(),
            "no edge cloud from perception within 1 s"
        );
        s.on_edges(&frame(3, 4), &[]);
        assert!(s.on_request(&request(2, 5, 2, LIVE), t0).is_none());
        let r = s.poll(t0 + Duration::from_secs(2)).pop().unwrap();
        assert_eq!(
            r.reason.as_str(),
            "no perceived frame of trace 5 within 1 s (newest: frame 3 of trace 4)"
        );
        for k in 0..MAX_PENDING as u64 {
            assert!(s.on_request(&request(10 + k, 5, 2, LIVE), t0).is_none());
        }
        let r = s.on_request(&request(99, 5, 2, LIVE), t0).unwrap();
        assert!(r.reason.as_str().contains("already wait"), "{:?}", r.reason);
    }
}
