//! `temper rig check` on an emulated rig: the simulator serves S1's two finger servos
//! as Dynamixel servos on a pseudo-terminal; the check passes on a healthy bus and fails with a
//! clear report, naming the servo, when the emulator sticks one. Both from a bus file and from
//! an experiment file's real rig (`--rig`), whose gripper section gives the bus and limits.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::*;
use temper_orchestrator::tools::rig_check::BusCheckConfig;

/// Starts a simulator serving its fingers on a pty with `faults`; returns it and the pty path.
fn emulated(dir: &Path, tag: &str, faults: &str) -> (HandRig, String) {
    let link = dir.join(format!("{tag}.pty"));
    let config = format!(
        "{{\"servo_bus\":{{\"pty_link\":{:?},\"faults\":{faults}}}}}",
        link.display().to_string()
    );
    let rig = HandRig::start(tag, &[("simulator", &config)]);
    let start = Instant::now();
    loop {
        if let Ok(text) = std::fs::read_to_string(&link)
            && text.ends_with('\n')
        {
            return (rig, text.trim().to_string());
        }
        assert!(start.elapsed() < Duration::from_secs(30), "no pty link");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The S1 gripper's check file, as the driver's default configuration gives it.
fn rig_file(dir: &Path) -> std::path::PathBuf {
    let cfg = BusCheckConfig::gripper(&temper_gripper_driver::Config::default());
    let path = dir.join("gripper.toml");
    std::fs::write(&path, toml::to_string(&cfg).unwrap()).unwrap();
    path
}

/// An experiment whose real rig `hand0` is S1's gripper rig on a lab's adapter (the test points
/// `--port` at the emulated bus instead).
fn experiment_file(dir: &Path) -> std::path::PathBuf {
    let text = r#"
name = "lab"
kind = "coin"
seed = 1
[coin]
[[rigs]]
id = "hand0"
kind = "real"
[rigs.gripper.bus]
port = "/dev/ttyUSB0"
baud = 57600
protocol = 1
[rigs.camera.udp]
bind = "127.0.0.1:47000"
"#;
    let path = dir.join("lab.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn check(file: &Path, port: &str) -> (std::process::ExitStatus, String) {
    check_with(file, &[], port)
}

fn check_with(file: &Path, extra: &[&str], port: &str) -> (std::process::ExitStatus, String) {
    let mut cmd = temper();
    cmd.args(["rig", "check"])
        .arg(file)
        .args(extra)
        .args(["--port", port]);
    let (status, stdout, stderr) = run(cmd, Duration::from_secs(60));
    (status, format!("{stdout}{stderr}"))
}

#[test]
fn the_check_passes_on_a_healthy_emulated_bus_and_names_a_stuck_servo() {
    let dir = scratch("rig-check");
    let file = rig_file(&dir);

    let (rig, pty) = emulated(&dir, "healthy", "[]");
    let (status, text) = check(&file, &pty);
    assert!(status.success(), "{text}");
    assert!(
        text.contains("ping servo 1") && text.contains("move servo 2"),
        "{text}"
    );
    assert!(
        text.trim_end().lines().last().unwrap().starts_with("PASS"),
        "{text}"
    );
    rig.stop();

    let (rig, pty) = emulated(&dir, "stuck", "[{\"id\":2,\"kind\":\"stuck\"}]");
    let (status, text) = check(&file, &pty);
    assert_eq!(status.code(), Some(1), "{text}");
    assert!(text.contains("FAIL  move servo 2"), "{text}");
    assert!(text.contains("servo 2 did not reach"), "{text}");
    assert!(
        text.contains("torque off"),
        "the torque goes off after the failure: {text}"
    );
    assert!(
        text.trim_end().lines().last().unwrap().starts_with("FAIL"),
        "{text}"
    );
    rig.stop();
}

#[test]
fn the_check_of_an_experiments_real_rig_passes_on_a_healthy_bus_and_names_a_stuck_servo() {
    let dir = scratch("rig-check-exp");
    let file = experiment_file(&dir);

    let (rig, pty) = emulated(&dir, "exp_healthy", "[]");
    let (status, text) = check_with(&file, &["--rig", "hand0"], &pty);
    assert!(status.success(), "{text}");
    assert!(
        text.contains(&format!("rig check of {pty}")) && text.contains("servos 1, 2"),
        "{text}"
    );
    assert!(
        text.contains("ping servo 1 (finger 1)") && text.contains("move servo 2 (finger 2)"),
        "{text}"
    );
    assert!(
        text.trim_end().lines().last().unwrap().starts_with("PASS"),
        "{text}"
    );
    rig.stop();

    let (rig, pty) = emulated(&dir, "exp_stuck", "[{\"id\":1,\"kind\":\"stuck\"}]");
    let (status, text) = check_with(&file, &["--rig", "hand0"], &pty);
    assert_eq!(status.code(), Some(1), "{text}");
    assert!(text.contains("FAIL  move servo 1 (finger 1)"), "{text}");
    assert!(text.contains("servo 1 did not reach"), "{text}");
    assert!(
        text.trim_end().lines().last().unwrap().starts_with("FAIL"),
        "{text}"
    );
    rig.stop();

    // A rig the experiment does not have is named, with the ones it has.
    let (status, text) = check_with(&file, &["--rig", "hand9"], "/dev/null");
    assert_eq!(status.code(), Some(1), "{text}");
    assert!(text.contains("no rig \"hand9\"; its rigs: hand0"), "{text}");
}

/// An experiment whose real rig `hand0` is S1's whole rig: the gripper on a lab's adapter and
/// the IRB 140 over EGM, listening on `bind` for the controller at 127.0.0.1.
fn egm_experiment_file(dir: &Path, bind: std::net::SocketAddr) -> std::path::PathBuf {
    let text = std::fs::read_to_string(experiment_file(dir)).unwrap()
        + &format!(
            "[rigs.arm]\nkind = \"abb-egm\"\nbind = \"{bind}\"\ncontroller = \"127.0.0.1\"\n"
        );
    let path = dir.join("lab-egm.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn check_arm(file: &Path) -> (std::process::ExitStatus, String) {
    let mut cmd = temper();
    cmd.args(["rig", "check"])
        .arg(file)
        .args(["--rig", "hand0", "--bus", "arm"]);
    let (status, stdout, stderr) = run(cmd, Duration::from_secs(60));
    (status, format!("{stdout}{stderr}"))
}

/// An emulated IRB 140 controller streaming to `sensor`, paced at its 4 ms cycle.
fn controller(
    sensor: std::net::SocketAddr,
    faults: Vec<temper_egm::InjectedFault>,
) -> temper_egm::EmulatedController {
    temper_egm::EmulatedController::spawn(
        temper_egm::ControllerConfig {
            faults,
            ..Default::default()
        },
        temper_egm::EmulatorLink {
            bind: "127.0.0.1:0".parse().unwrap(),
            sensor,
            lockstep: false,
            timing: false,
        },
        |_| {},
    )
    .unwrap()
}

#[test]
fn the_arm_check_passes_on_the_emulated_controller_and_names_one_that_never_answers() {
    let dir = scratch("rig-check-egm");
    let sensor = free_udp_port();
    let ctl = controller(sensor, Vec::new());
    let (status, out) = check_arm(&egm_experiment_file(&dir, sensor));
    eprintln!("{out}");
    assert!(status.success(), "{out}");
    for line in [
        "ok    feedback from the controller: axes [0.00, 0.00, 0.00, 0.00, 90.00, 0.00]°",
        "ok    the controller follows: motors on, RAPID and EGM running",
        "ok    a goal outside the joint ranges is refused: refused before any setpoint: axis 1 at 190.00°",
        "ok    axis 6 moves 2°: within",
        "ok    and back: within",
        "PASS: 5 checks ok",
    ] {
        assert!(out.contains(line), "{line}\n{out}");
    }
    // The controller saw the move and the way back, and nothing of the refused goal.
    assert_eq!(ctl.counts().motions, 2);
    assert_eq!(ctl.counts().clamped, 0);
    drop(ctl);

    let sensor = free_udp_port();
    let silent = controller(
        sensor,
        vec![temper_egm::InjectedFault {
            kind: temper_egm::FaultKind::Silent,
            motion: 0,
            after_cycles: 0,
            cycles: 1,
        }],
    );
    let (status, out) = check_arm(&egm_experiment_file(&dir, sensor));
    assert!(!status.success(), "{out}");
    assert!(
        out.contains("FAIL  feedback from the controller: no feedback from the controller"),
        "{out}"
    );
    assert_eq!(silent.counts().setpoints, 0);
}
