//! The grasp-planning actor over real iceoryx2 channels, in one process: a learner asks for
//! fixture and live pairs while a stand-in perception publishes an edge cloud and its percept.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use nalgebra::Point3;
use temper_grasp_planning::{Config, GraspPair, PairFixture, Reference, serve_pairs};
use temper_protocol::control::ActorKind;
use temper_protocol::frame::FrameHeader;
use temper_protocol::percept::{
    MAX_OBJECTS, ObjectSummary, PerceptOutcome, ScenePercept, ScenePerceptTopic,
};
use temper_protocol::s0_trial::{
    GraspPairs, GraspPairsRequest, GraspPairsRequestTopic, GraspPairsTopic, PairSource,
    PairsOutcome,
};
use temper_protocol::s0_world::ObjectKind;
use temper_protocol::{Header, Reason, Seconds};
use temper_runtime::channel::Role;
use temper_runtime::shutdown::Shutdown;
use temper_runtime::slice_channel::{EDGES_PATH, SliceSender};
use temper_runtime::{Actor, ActorArgs, Domain, Receiver, Sender, SpinBudget};

fn fixtures_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("temper-gp-ipc-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let pairs = (0..3)
        .map(|k| {
            let y = k as f64 * 0.01 - 0.01;
            GraspPair::new(
                Point3::new(0.28, y, 0.025),
                Point3::new(0.32, y, 0.025),
                Reference::Centre,
            )
        })
        .collect();
    PairFixture::new(ObjectKind::Cube, pairs, "test")
        .save(&dir.join("cube.pairs.json"))
        .unwrap();
    std::fs::write(dir.join("pin.pairs.json"), "{\"object\": \"pin\"").unwrap();
    dir
}

/// A 5 cm cube's section outlines standing at world (0.30, 0), every 5 mm.
fn cube_edges() -> Vec<[f32; 3]> {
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
    h
}

fn percept(header: Header, edges: usize) -> ScenePercept {
    let mut objects = [ObjectSummary::default(); MAX_OBJECTS];
    objects[0] = ObjectSummary {
        centroid: [0.30, 0.0, 0.025],
        min: [0.275, -0.025, 0.0],
        max: [0.325, 0.025, 0.05],
        points: 1000,
        edges: edges as u32,
        ..ObjectSummary::default()
    };
    ScenePercept {
        header,
        outcome: PerceptOutcome::Seen as u32,
        table: [0.0, 0.0, 1.0, 0.0],
        // Camera = table = world frame, so the pairs come back where H is.
        camera_to_table: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        count: 1,
        objects_total: 1,
        objects,
        reason: Reason::EMPTY,
    }
}

#[test]
fn fixture_and_live_requests_are_answered_over_iceoryx2() {
    let domain = Domain::for_this_process("gp_ipc").unwrap();
    let args = ActorArgs::new(domain.prefix(), "rig0");
    let dir = fixtures_dir();
    {
        // The stand-in perception, serving before grasp planning starts.
        let perception =
            Actor::with_shutdown(ActorKind::Perception, &args, Shutdown::never()).unwrap();
        // Room for 16 points at first: the cube's 440 make the memory grow.
        let edges = SliceSender::<FrameHeader>::open(&perception, EDGES_PATH, 16).unwrap();
        let percepts = Sender::<ScenePerceptTopic>::open(&perception, Role::Serve).unwrap();

        let stop = Shutdown::never();
        let planner = {
            let (args, stop) = (args.clone(), stop.clone());
            let cfg = Config {
                fixtures_dir: dir.clone(),
                connect_timeout_s: Seconds::lit(10.0),
                reply_timeout_s: Seconds::lit(1.0),
                ..Config::default()
            };
            std::thread::spawn(move || {
                let actor = Actor::with_shutdown(ActorKind::GraspPlanning, &args, stop)?;
                serve_pairs(&actor, &cfg)
            })
        };

        let learner = Actor::with_shutdown(ActorKind::Learner, &args, Shutdown::never()).unwrap();
        let wait = Role::Connect(Duration::from_secs(20));
        let requests = Sender::<GraspPairsRequestTopic>::open(&learner, wait).unwrap();
        let replies = Receiver::<GraspPairsTopic>::open(&learner, wait).unwrap();
        requests
            .wait_for_receiver(&learner, Duration::from_secs(20))
            .unwrap();
        let t = Duration::from_secs(20);
        let ask = |seq: u64, trace: u64, object: u32, source: PairSource| -> GraspPairs {
            requests
                .request(GraspPairsRequest {
                    header: Header::new(seq, trace),
                    object,
                    source: source as u32,
                })
                .unwrap();
            replies
                .recv_reply(&learner, seq, t, SpinBudget::default())
                .unwrap()
        };
        let cube = ObjectKind::Cube.to_wire();

        let r = ask(1, 5, cube, PairSource::Fixture);
        assert_eq!(r.outcome, PairsOutcome::Planned as u32, "{:?}", r.reason);
        assert_eq!((r.count, r.total), (3, 3));
        assert_eq!(r.header.trace_id, 5);
        assert_eq!(r.pairs[0], [0.28, -0.01, 0.025, 0.32, -0.01, 0.025]);

        let r = ask(2, 5, ObjectKind::Pin.to_wire(), PairSource::Fixture);
        assert_eq!(r.outcome, PairsOutcome::Failed as u32);
        assert!(
            r.reason.as_str().starts_with("fixture pin.pairs.json: "),
            "{:?}",
            r.reason
        );
        let r = ask(3, 5, 0, PairSource::Fixture);
        assert_eq!(r.reason.as_str(), "unknown object 0");

        // The serve loop runs (it answered), so its subscribers exist: perceive one frame.
        let h = cube_edges();
        let frame = FrameHeader {
            header: Header::new(16, 7),
            width: 640,
            height: 480,
            camera_pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            ..FrameHeader::default()
        };
        assert_eq!(edges.send_with(frame, h.len(), |i| h[i]).unwrap(), 1);
        percepts.send(percept(frame.header, h.len())).unwrap();
        let r = ask(4, 7, cube, PairSource::Live);
        assert_eq!(r.outcome, PairsOutcome::Planned as u32, "{:?}", r.reason);
        assert!(r.count > 0);
        for w in &r.pairs[..r.count as usize] {
            let mid = [0.5 * (w[0] + w[3]), 0.5 * (w[1] + w[4])];
            assert!((mid[0] - 0.30).abs() < 0.03 && mid[1].abs() < 0.03, "{w:?}");
        }

        // Another trial's request finds no frame of its own and says so when its wait ends.
        let asked = Instant::now();
        let r = ask(5, 8, cube, PairSource::Live);
        assert!(asked.elapsed() >= Duration::from_millis(900));
        assert_eq!(r.outcome, PairsOutcome::Failed as u32);
        assert_eq!(
            r.reason.as_str(),
            "no perceived frame of trace 8 within 1 s (newest: frame 16 of trace 7)"
        );

        // A frame perception could not read: an empty cloud, then the failed percept.
        let frame = FrameHeader {
            header: Header::new(32, 9),
            ..frame
        };
        edges.send_with(frame, 0, |_| [f32::NAN; 3]).unwrap();
        let mut failed = percept(frame.header, 0);
        failed.outcome = PerceptOutcome::Failed as u32;
        failed.count = 0;
        failed.reason = Reason::new("no table");
        percepts.send(failed).unwrap();
        let r = ask(6, 9, cube, PairSource::Live);
        assert_eq!(r.reason.as_str(), "perception failed on frame 32: no table");

        stop.request();
        planner.join().unwrap().unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        domain.shm_segments().is_empty(),
        "shared memory left: {:?}",
        domain.shm_segments()
    );
}
