//! End to end: bad input gets a clear error and nothing crashes.

mod common;

use std::net::UdpSocket;
use std::process::Stdio;
use std::time::{Duration, Instant};

use common::*;
use temper_protocol::Header;
use temper_protocol::arm::{ArmGoal, ArmGoalTopic, ArmMotion, ArmOutcome, ArmStatusTopic};
use temper_protocol::control::ActorKind;
use temper_runtime::channel::{Receiver, Role, Sender};
use temper_runtime::{Actor, ActorArgs, SpinBudget};

#[test]
fn an_unknown_field_in_the_experiment_file_is_named_and_nothing_starts() {
    let dir = scratch("bad-field");
    let exp = coin_experiment(&dir, "bad", 5, "[1.0]", "colour = \"red\"\n");
    let mut cmd = temper();
    cmd.arg("run").arg(&exp).arg("--out").arg(dir.join("out"));
    let (status, _out, err) = run(cmd, Duration::from_secs(30));
    assert_eq!(status.code(), Some(1));
    assert!(err.contains("unknown field `colour`"), "{err}");
    assert!(err.contains("bad.toml"), "{err}");
    assert!(
        !dir.join("out").exists(),
        "nothing may be started or written"
    );
}

#[test]
fn a_learner_of_another_protocol_version_is_refused_naming_both_versions() {
    let rig = HandRig::start(
        "proto",
        &[
            ("simulator", "{}"),
            ("gripper-driver", "{}"),
            ("arm-driver", "{}"),
            ("camera", "{}"),
        ],
    );
    // A build of the next protocol version, whatever this one's is.
    let theirs = temper_protocol::PROTOCOL_VERSION + 1;
    let mut cmd = temper();
    cmd.args([
        "actor",
        "learner",
        "--domain",
        &rig.domain,
        "--rig",
        "rig0",
        "--as-protocol-version",
        &theirs.to_string(),
    ]);
    let (status, _out, err) = run(cmd, Duration::from_secs(60));
    assert!(!status.success());
    let v = temper_protocol::PROTOCOL_VERSION;
    assert!(
        err.contains(&format!("protocol {v}")) && err.contains(&format!("protocol {theirs}")),
        "{err}"
    );
    assert!(err.contains("mismatch"), "{err}");
    rig.stop();
}

#[test]
fn a_goal_outside_the_arm_envelope_is_refused_and_the_driver_keeps_serving() {
    let rig = HandRig::start("arm", &[("simulator", "{}"), ("arm-driver", "{}")]);
    let args = ActorArgs::new(&rig.domain, "rig0");
    let actor = Actor::with_shutdown(
        ActorKind::Learner,
        &args,
        temper_runtime::shutdown::Shutdown::never(),
    )
    .unwrap();
    let wait = Role::Connect(Duration::from_secs(30));
    let goals = Sender::<ArmGoalTopic>::open(&actor, wait).unwrap();
    let status = Receiver::<ArmStatusTopic>::open(&actor, wait).unwrap();
    goals
        .wait_for_receiver(&actor, Duration::from_secs(30))
        .unwrap();
    let ask = |seq: u64, motion: ArmMotion, target_mm: [f32; 2]| {
        goals
            .request(ArmGoal {
                header: Header::new(seq, 1),
                motion: motion as u32,
                target_mm,
            })
            .unwrap();
        status
            .recv_reply(&actor, seq, Duration::from_secs(10), SpinBudget::default())
            .unwrap()
    };
    let refused = ask(1, ArmMotion::OverTarget, [900.0, 0.0]);
    assert_eq!(
        ArmOutcome::from_wire(refused.outcome),
        Some(ArmOutcome::Refused)
    );
    assert!(
        refused.reason.as_str().contains("envelope"),
        "{:?}",
        refused.reason
    );
    let nan = ask(2, ArmMotion::OverTarget, [f32::NAN, 0.0]);
    assert_eq!(
        ArmOutcome::from_wire(nan.outcome),
        Some(ArmOutcome::Refused)
    );
    let ok = ask(3, ArmMotion::OverTarget, [10.0, -20.0]);
    assert_eq!(
        ArmOutcome::from_wire(ok.outcome),
        Some(ArmOutcome::Reached),
        "{:?}",
        ok.reason
    );
    drop((goals, status, actor));
    rig.stop();
}

#[test]
fn a_garbage_flood_on_the_camera_port_is_counted_and_the_run_completes() {
    let dir = scratch("flood");
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let exp = coin_experiment(
        &dir,
        "flood",
        40,
        "[0.3]",
        &format!("camera_bind = \"127.0.0.1:{port}\"\n"),
    );
    let mut cmd = temper();
    cmd.arg("run")
        .arg(&exp)
        .arg("--out")
        .arg(dir.join("out"))
        .stdout(Stdio::null());
    let mut orch = Guard::spawn(cmd);
    let flooder = UdpSocket::bind("127.0.0.1:0").unwrap();
    let garbage: [&[u8]; 5] = [
        b"\xff\xfe\x00garbage",
        b"1,2",
        b"NaN,1,2\n",
        b"1,2,3,4,5",
        &[b'9'; 400],
    ];
    let start = Instant::now();
    let mut sent = 0u64;
    // Bounded: at most 20 s or 200k datagrams, stopping as soon as the run ends.
    while orch.child.try_wait().unwrap().is_none()
        && start.elapsed() < Duration::from_secs(20)
        && sent < 200_000
    {
        for g in garbage {
            let _ = flooder.send_to(g, ("127.0.0.1", port));
            sent += 1;
        }
        if sent.is_multiple_of(500) {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    let status = orch.wait_for(Duration::from_secs(300));
    assert!(
        status.success(),
        "the run must survive the flood: {status:?}"
    );
    let events = journal(&dir.join("out"));
    let malformed = events
        .iter()
        .filter(|e| e["event"] == "episode")
        .filter_map(|e| e["malformed_datagrams"].as_u64())
        .max()
        .unwrap();
    assert!(malformed > 0, "the camera counted no malformed datagram");
    assert_eq!(
        events.iter().filter(|e| e["event"] == "episode").count(),
        43
    );
}

#[test]
fn a_duration_out_of_bounds_is_refused_at_load_naming_field_and_bound_and_nothing_starts() {
    let dir = scratch("bad-seconds");
    let exp = coin_experiment(&dir, "late", 5, "[1.0]", "");
    let mut text = std::fs::read_to_string(&exp).unwrap();
    // Once this passed validation, and the run panicked after its last run (exit 101, no
    // summary, shared memory left behind).
    text.push_str("\n[timeouts]\nstop_s = 1e20\n");
    std::fs::write(&exp, text).unwrap();
    let mut cmd = temper();
    cmd.arg("run").arg(&exp).arg("--out").arg(dir.join("out"));
    let (status, _out, err) = run(cmd, Duration::from_secs(30));
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("`timeouts.stop_s`"), "{err}");
    assert!(err.contains("beyond the bound of 1000000 s"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        !dir.join("out").exists(),
        "nothing may be started or written"
    );
}

#[test]
fn a_folder_given_as_the_experiment_file_names_its_cause_once() {
    let dir = scratch("dir-as-file");
    let mut cmd = temper();
    cmd.arg("run").arg(&dir);
    let (status, _out, err) = run(cmd, Duration::from_secs(30));
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("cannot read experiment file"), "{err}");
    assert_eq!(err.matches("Is a directory").count(), 1, "{err}");
}

#[test]
fn run_help_says_the_default_runs_both_papers() {
    let mut cmd = temper();
    cmd.args(["run", "--help"]);
    let (status, out, _err) = run(cmd, Duration::from_secs(30));
    assert!(status.success());
    assert!(out.contains("both papers, S0 then S1"), "{out}");
    assert!(!out.contains("the S1 paper experiment"), "{out}");
}

#[test]
fn a_run_that_fails_after_it_started_writes_its_report_and_leaves_no_shared_memory() {
    let dir = scratch("fails-after-start");
    let exp = coin_experiment(&dir, "broken", 3, "[1.0]", "");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // The learners' checkpoints cannot be kept: the first lease fails once the rig is up.
    std::fs::write(out.join("checkpoints"), "not a folder").unwrap();
    let mut cmd = temper();
    cmd.arg("run")
        .arg(&exp)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut orch = Guard::spawn(cmd);
    let domain = orchestrator_domain(orch.pid());
    let status = orch.wait_for(Duration::from_secs(120));
    let mut err = String::new();
    std::io::Read::read_to_string(orch.child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("the experiment failed"), "{err}");
    // What it has: the report, the (empty) summary, and a journal that says how it ended.
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("# temper report: broken"), "{report}");
    assert!(out.join("coin_summary.csv").exists());
    let events = journal(&out);
    let last = events.last().unwrap();
    assert_eq!(last["event"], "experiment-ended", "{last}");
    assert!(
        last["status"].as_str().unwrap().starts_with("failed: "),
        "{last}"
    );
    // Nothing of the run is left: no process, no shared memory of its domain.
    assert_eq!(processes_with_arg(&domain), Vec::new());
    assert_eq!(shm_left(&domain), Vec::<String>::new());
    remove_global_mgmt(&domain);
}

#[test]
fn an_agent_with_a_bad_endpoint_name_or_lease_is_refused_naming_it() {
    let agent = |args: &[&str]| {
        let mut cmd = temper();
        cmd.arg("agent").args(args);
        let (status, _out, err) = run(cmd, Duration::from_secs(30));
        assert!(!status.success(), "{args:?} was accepted");
        err
    };
    let err = agent(&["--connect", "quic/10.0.0.1:7447", "--name", "A"]);
    assert!(
        err.contains("`quic/10.0.0.1:7447` is not `tcp/<ip>:<port>`"),
        "{err}"
    );
    let err = agent(&["--connect", "tcp/lab-pc:7447", "--name", "A"]);
    assert!(err.contains("give its address"), "{err}");
    let err = agent(&["--connect", "tcp/0.0.0.0:7447", "--name", "A"]);
    assert!(err.contains("not 0.0.0.0"), "{err}");
    let err = agent(&["--connect", "tcp/127.0.0.1:7447", "--name", "lab pc"]);
    assert!(
        err.contains("--name `lab pc` must be 1-32 characters"),
        "{err}"
    );
    let err = agent(&[
        "--connect",
        "tcp/127.0.0.1:7447",
        "--name",
        "A",
        "--lease-s",
        "0",
    ]);
    assert!(
        err.contains("--lease-s: 0 s must be more than 0 s"),
        "{err}"
    );
}
