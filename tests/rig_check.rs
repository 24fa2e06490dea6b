//! `temper rig check` on an emulated rig (issue 6): the simulator serves S1's two finger servos
//! as Dynamixel servos on a pseudo-terminal; the check passes on a healthy bus and fails with a
//! clear report, naming the servo, when the emulator sticks one.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::*;
use temper_orchestrator::rig_check::BusCheckConfig;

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

fn check(file: &Path, port: &str) -> (std::process::ExitStatus, String) {
    let mut cmd = temper();
    cmd.args(["rig", "check"]).arg(file).args(["--port", port]);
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
    std::fs::remove_dir_all(&dir).unwrap();
}
