//! A real rig's scene presenter: with no simulator on the rig, the orchestrator serves
//! its scene resets. `fixed` answers at once; `operator` answers only once the operator has
//! confirmed (the confirmation file), and every reset is recorded in `present.jsonl`. Driven
//! here over iceoryx2 as a learner would, in one process.

mod common;

use std::time::Duration;

use common::cyton::Cyton;
use common::*;
use temper_orchestrator::deployment::presenter::{
    Presenter, PresenterSpec, RECORD_FILE, confirmation_file,
};
use temper_orchestrator::experiment::real_rig::Present;
use temper_protocol::Header;
use temper_protocol::control::ActorKind;
use temper_protocol::s0_scene::{ObjectReset, ObjectResetTopic};
use temper_protocol::s0_world::ObjectKind;
use temper_protocol::scene::{SceneReadyTopic, SceneReset, SceneResetTopic};
use temper_runtime::channel::{Receiver, Role, Sender, SpinBudget};
use temper_runtime::shutdown::Shutdown;
use temper_runtime::{Actor, ActorArgs, RuntimeError};

const WAIT: Duration = Duration::from_secs(20);

/// A learner's side of the rig's scene services.
struct Client {
    actor: Actor,
    scene: Sender<SceneResetTopic>,
    object: Sender<ObjectResetTopic>,
    ready: Receiver<SceneReadyTopic>,
}

impl Client {
    fn connect(domain: &str, rig: &str) -> Self {
        let args = ActorArgs::new(domain, rig);
        let actor = Actor::with_shutdown(ActorKind::Learner, &args, Shutdown::never()).unwrap();
        let scene = Sender::open(&actor, Role::Connect(WAIT)).unwrap();
        let object = Sender::open(&actor, Role::Connect(WAIT)).unwrap();
        let ready = Receiver::open(&actor, Role::Connect(WAIT)).unwrap();
        Self {
            actor,
            scene,
            object,
            ready,
        }
    }

    fn reset(&self, seq: u64) {
        let msg = SceneReset {
            header: Header::new(seq, 7),
            episode_seed: 7,
        };
        self.scene.request(msg).unwrap();
    }

    fn wait(&self, seq: u64, limit: Duration) -> Result<u64, RuntimeError> {
        self.ready
            .recv_reply(&self.actor, seq, limit, SpinBudget(Duration::ZERO))
            .map(|r| r.header.seq)
    }
}

fn records(out: &std::path::Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(out.join(RECORD_FILE))
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn a_fixed_rig_is_ready_at_once_and_an_operator_rig_waits_for_the_operator() {
    let out = scratch("real-rig-present");
    let domain = format!("temper_{}_present_", std::process::id());
    let spec = |rig: &str, present| PresenterSpec {
        domain: domain.clone(),
        rig: rig.into(),
        instance: rig.into(),
        present,
        object: None,
        out: out.to_path_buf(),
    };

    let fixed = Presenter::start(spec("fixed0", Present::Fixed)).unwrap();
    let c = Client::connect(&domain, "fixed0");
    c.reset(1);
    assert_eq!(c.wait(1, WAIT).unwrap(), 1);
    let msg = ObjectReset {
        header: Header::new(2, 9),
        trial_seed: 9,
        object: ObjectKind::Pin.to_wire(),
    };
    c.object.request(msg).unwrap();
    assert_eq!(c.wait(2, WAIT).unwrap(), 2);
    let r = records(&out);
    assert_eq!(r.len(), 2, "{r:?}");
    assert_eq!(
        (&r[0]["scene"], &r[0]["present"]),
        (&"coin".into(), &"fixed".into())
    );
    assert_eq!(r[1]["scene"], "pin");
    drop(c);
    drop(fixed);

    let operator = Presenter::start(spec("hand0", Present::Operator)).unwrap();
    let c = Client::connect(&domain, "hand0");
    let confirm = confirmation_file(&out, "hand0");
    // Touched before the request: it does not confirm the reset to come.
    std::fs::write(&confirm, "").unwrap();
    c.reset(3);
    assert!(
        matches!(
            c.wait(3, Duration::from_millis(300)),
            Err(RuntimeError::NoReply { .. })
        ),
        "no reply before the operator confirms"
    );
    // The presenter took the request once it has removed the stale file.
    let start = std::time::Instant::now();
    while confirm.exists() {
        assert!(
            start.elapsed() < WAIT,
            "the presenter never took the request"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    std::fs::write(&confirm, "").unwrap();
    assert_eq!(c.wait(3, WAIT).unwrap(), 3);
    assert!(!confirm.exists(), "the confirmation is used up");
    let r = records(&out);
    assert_eq!(r.len(), 3, "{r:?}");
    assert_eq!(
        (&r[2]["rig"], &r[2]["present"]),
        (&"hand0".into(), &"operator".into())
    );

    // Stopped while it waits for the operator: it ends, it does not hang.
    c.reset(4);
    drop(c);
    drop(operator);
    assert_eq!(
        records(&out).len(),
        3,
        "an unconfirmed reset is not recorded"
    );
    assert_eq!(shm_left(&domain), Vec::<String>::new());
    remove_global_mgmt(&domain);
}

/// `temper run` on a real S0 rig, whose robot is the simulator's emulated Cyton bus (the arm
/// driver's and the gripper driver's own ports onto it) and whose depth camera replays a
/// recorded frame of the pin: the orchestrator starts no simulator, the drivers run their
/// Dynamixel backends, the presenter answers each reset, and the run reaches its decision.
/// The replayed pin never leaves the table, so every trial fails and M4 (Γ = 100) decides
/// "not graspable" at trial 4 (science §3.8 golden values). When the run ends, the drivers
/// leave the rig safe.
#[test]
fn an_s0_experiment_runs_on_a_real_rig_of_dynamixel_drivers_and_pcd_replay() {
    let dir = scratch("real-rig-s0");
    let cyton = Cyton::start(&dir, "realcyton", &dir.join("recordings"));
    let exp = dir.join("lab.toml");
    std::fs::write(
        &exp,
        format!(
            "name = \"lab-s0\"\nkind = \"graspability\"\nseed = 3\n[graspability]\n\
             objects = [\"pin\"]\nseeds = 1\nresolution = [320, 240]\n\
             [[graspability.methods]]\nmethod = \"M4\"\ngamma = [100.0]\n{}",
            cyton.rig_table(&cyton.recordings, "")
        ),
    )
    .unwrap();
    let out_dir = dir.join("out");
    let mut cmd = temper();
    cmd.arg("run").arg(&exp).arg("--out").arg(&out_dir);
    let (status, out, err) = run(cmd, Duration::from_secs(300));
    assert!(status.success(), "{out}\n{err}");
    let events = journal(&out_dir);
    let trials: Vec<_> = events.iter().filter(|e| e["event"] == "trial").collect();
    assert_eq!(trials.len(), 4, "{events:?}");
    assert!(trials.iter().all(|t| t["rig"] == "cyton0"));
    assert!(
        events
            .iter()
            .any(|e| e["event"] == "self-test" && e["passed"] == true),
        "{events:?}"
    );
    let presented = records(&out_dir);
    // The self-test's reset and each trial's, all of the rig's own object.
    assert_eq!(presented.len(), 5, "{presented:?}");
    assert!(
        presented
            .iter()
            .all(|p| p["present"] == "fixed" && p["scene"] == "pin" && p["rig"] == "cyton0"),
        "{presented:?}"
    );
    let summary = std::fs::read_to_string(out_dir.join("summary.csv")).unwrap();
    let row = summary.lines().find(|l| l.starts_with("pin,M4")).unwrap();
    // One run, decided in 4 trials, not graspable.
    assert!(
        row.starts_with("pin,M4 Γ=100,1,1,4,4,4,4,0,1,0,"),
        "{summary}"
    );
    // The drivers stopped with the run and left the rig safe: gripper open, torque off.
    cyton.assert_left_safe();
    cyton.robot.stop();
}

/// S1's real rig played by a simulator of its own domain (the "robot"): its fingers on an
/// emulated Dynamixel bus (a pty) and its smart camera answering triggers on UDP, and, with
/// `egm`, its arm as an emulated IRB 140 controller streaming EGM to the arm driver's port.
struct S1Robot {
    robot: HandRig,
    pty: String,
    egm_port: std::net::SocketAddr,
    camera_port: std::net::SocketAddr,
    smart_camera: std::net::SocketAddr,
}

impl S1Robot {
    fn start(dir: &std::path::Path, tag: &str, egm: bool) -> Self {
        let link = dir.join("fingers.pty");
        let (egm_port, camera_port, smart_camera) =
            (free_udp_port(), free_udp_port(), free_udp_port());
        let mut config = serde_json::json!({
            "servo_bus": { "pty_link": link },
            "smart_camera": { "bind": smart_camera.to_string() },
        });
        if egm {
            config["egm"] = serde_json::json!({ "sensor": egm_port.to_string() });
        }
        let robot = HandRig::start(tag, &[("simulator", &config.to_string())]);
        let start = std::time::Instant::now();
        let pty = loop {
            if let Ok(text) = std::fs::read_to_string(&link)
                && text.ends_with('\n')
            {
                break text.trim().to_string();
            }
            assert!(start.elapsed() < Duration::from_secs(30), "no pty link");
            std::thread::sleep(Duration::from_millis(10));
        };
        Self {
            robot,
            pty,
            egm_port,
            camera_port,
            smart_camera,
        }
    }

    /// An S1 experiment of `episodes` (+ `greedy` greedy ones) on real rig `hand0`: these
    /// devices, as a lab names its own.
    fn experiment(&self, dir: &std::path::Path, episodes: u32, greedy: u32) -> std::path::PathBuf {
        let exp = dir.join("lab.toml");
        std::fs::write(
            &exp,
            format!(
                "name = \"lab-s1\"\nkind = \"coin\"\nseed = 5\n[coin]\nepsilon = [0.3]\nseeds = 1\n\
                 episodes = {episodes}\ngreedy_episodes = {greedy}\n\n[[rigs]]\nid = \"hand0\"\n\
                 kind = \"real\"\npresent = \"fixed\"\n\
                 [rigs.gripper.bus]\nport = \"{}\"\nbaud = 57600\nprotocol = 1\n\
                 reply_timeout_ms = 50\nretries = 1\naddresses = {{ clock = 248 }}\n\
                 [rigs.camera.udp]\nbind = \"{}\"\ntrigger = \"{}\"\n\
                 [rigs.arm]\nkind = \"abb-egm\"\nbind = \"{}\"\ncontroller = \"127.0.0.1\"\n",
                self.pty, self.camera_port, self.smart_camera, self.egm_port
            ),
        )
        .unwrap();
        exp
    }
}

/// S1's whole real rig, played by a simulator of its own domain (the "robot"): its fingers on
/// an emulated Dynamixel bus (a pty), its arm as an emulated IRB 140 controller streaming EGM
/// to the arm driver's port, its smart camera answering triggers on UDP. The experiment's
/// real rig names those devices as a lab names its own; `temper run` drives it end to end.
#[test]
fn an_s1_experiment_runs_on_a_real_rig_of_egm_arm_dynamixel_gripper_and_udp_camera() {
    let dir = scratch("real-rig-s1");
    let robot = S1Robot::start(&dir, "reals1", true);
    let exp = robot.experiment(&dir, 6, 2);
    let out_dir = dir.join("out");
    let mut cmd = temper();
    cmd.arg("run").arg(&exp).arg("--out").arg(&out_dir);
    let (status, out, err) = run(cmd, Duration::from_secs(300));
    assert!(status.success(), "{out}\n{err}");
    let events = journal(&out_dir);
    assert!(
        events
            .iter()
            .any(|e| e["event"] == "self-test" && e["passed"] == true),
        "{events:?}"
    );
    let episodes: Vec<_> = events.iter().filter(|e| e["event"] == "episode").collect();
    assert_eq!(episodes.len(), 8, "{events:?}");
    assert!(episodes.iter().all(|e| e["rig"] == "hand0"));
    // The first episode found the coin where the robot's world put it, and took actions.
    assert!(
        episodes[0]["actions"].as_u64().unwrap_or(0) > 0,
        "{:?}",
        episodes[0]
    );
    assert!(std::fs::read_to_string(out_dir.join("coin_summary.csv")).is_ok());
    robot.robot.stop();
}

/// Ctrl-C of `temper run` while a real S1 rig's arm moves: the arm driver's last setpoint
/// holds the axes where a feedback had them (never a point of a motion), then its stream stops,
/// and the controller's EGM times out and holds there. The test plays the controller itself.
#[test]
fn ctrl_c_mid_motion_leaves_the_irb_140_holding_and_its_stream_stopped() {
    stop_mid_motion("reals1int", libc::SIGINT);
}

/// The same when the orchestrator dies (kill -9): its actors get SIGTERM from the kernel (their
/// parent-death signal) and stop as on Ctrl-C.
#[test]
fn a_killed_orchestrator_mid_motion_leaves_the_irb_140_holding_and_its_stream_stopped() {
    stop_mid_motion("reals1kill", libc::SIGKILL);
}

fn stop_mid_motion(tag: &str, signal: i32) {
    let dir = scratch(tag);
    let robot = S1Robot::start(&dir, tag, false);
    // The controller at its 4 ms cycle, as a real one runs: a motion takes its time.
    let controller = temper_egm::EmulatedController::spawn(
        temper_egm::ControllerConfig::default(),
        temper_egm::EmulatorLink {
            bind: "127.0.0.1:0".parse().unwrap(),
            sensor: robot.egm_port,
            lockstep: false,
            timing: false,
        },
        |_| {},
    )
    .unwrap();
    let exp = robot.experiment(&dir, 500, 10);
    let mut cmd = temper();
    cmd.arg("run")
        .arg(&exp)
        .arg("--out")
        .arg(dir.join("out"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
    let mut orch = Guard::spawn(cmd);
    let domain = orchestrator_domain(orch.pid());
    // A few motions in (the self-test's and the first episodes'), just as one starts.
    let start = std::time::Instant::now();
    let mut motions = controller.counts().motions;
    loop {
        let now = controller.counts().motions;
        if now >= 4 && now > motions {
            break;
        }
        motions = now;
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the arm never moved"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(Duration::from_millis(60));
    orch.signal(signal);
    orch.wait_for(Duration::from_secs(60));
    let start = std::time::Instant::now();
    while !processes_with_arg(&domain).is_empty() && start.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        processes_with_arg(&domain).is_empty(),
        "a process of the run is left"
    );
    let stopped = controller.counts();
    assert!(
        stopped.last_was_hold,
        "the last setpoint {:?} is no feedback's position: a motion",
        stopped.last_setpoint
    );
    std::thread::sleep(Duration::from_millis(300));
    let later = controller.counts();
    assert_eq!(later.setpoints, stopped.setpoints, "the stream has stopped");
    // Past the controller's communication timeout (1 s), EGM has stopped and the axes hold
    // at the last setpoint.
    std::thread::sleep(Duration::from_millis(1200));
    let held = controller.counts();
    let last = stopped.last_setpoint.unwrap();
    assert!(
        held.joints
            .iter()
            .zip(last)
            .all(|(q, s)| (q - s).abs() < 0.1),
        "{:?} vs {last:?}",
        held.joints
    );
    drop(controller);
    robot.robot.stop();
    if signal == libc::SIGINT {
        assert_eq!(shm_left(&domain), Vec::<String>::new());
    }
    // A killed orchestrator's own files are the next start's to clean; the test's, here.
    remove_global_mgmt(&domain);
}
