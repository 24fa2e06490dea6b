//! Sim-to-real parity: the same coin experiment and the same short S0 experiment, run
//! once with the drivers' `sim` backends and once with their Dynamixel backends speaking
//! Protocol 1.0 over the simulator's emulated servo buses on pseudo-terminals, give
//! byte-identical summaries (and, for S0, trials). S1: the gripper driver on the fingers' bus.
//! S0: the whole rig on the Cyton's bus (joints 0–6 and gripper 7, one bus), the arm driver and
//! the gripper driver each on its own port onto it. The arm's joint goals are servo counts
//! (0.088° steps) on both backends: the arm driver snaps every goal onto them whatever its
//! backend, so the quantisation moves the simulated tool alike and changes no outcome.

mod common;

use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

use common::*;

const LIMIT: Duration = Duration::from_secs(600);

/// The arguments of the run's `kind` process, waiting up to a minute for it to start.
fn argv_of(domain: &str, kind: &str) -> String {
    let start = std::time::Instant::now();
    while start.elapsed() < Duration::from_secs(60) {
        if let Some((_, a)) = processes_with_arg(domain)
            .into_iter()
            .find(|(_, a)| a.iter().any(|x| x == kind))
        {
            return a.join(" ");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!("no {kind} started");
}

/// The pty a driver's arguments name.
fn pty_of(argv: &str) -> &str {
    let at = argv.find("/dev/pts/").unwrap_or(argv.len());
    let rest = &argv[at..];
    &rest[..rest.find('"').unwrap_or(rest.len())]
}

/// Runs `text` with the rig on `bus`; returns the output folder. For the emulated bus, checks
/// that the gripper driver (and for S0 the arm driver, on a port of its own) really drives a
/// Dynamixel port on a pseudo-terminal.
fn run_with(dir: &Path, name: &str, text: &str, bus: &str) -> std::path::PathBuf {
    let exp = dir.join(format!("{name}.toml"));
    std::fs::write(
        &exp,
        text.replace(
            "kind = \"sim\"\n",
            &format!("kind = \"sim\"\nservo_bus = \"{bus}\"\n"),
        ),
    )
    .unwrap();
    let out = dir.join(name);
    let (mut orch, domain, driver) = start_run_until(&exp, &out, "gripper-driver", Stdio::null());
    let argv = processes_with_arg(&domain)
        .into_iter()
        .find(|(p, _)| *p == driver)
        .map(|(_, a)| a.join(" "))
        .unwrap_or_default();
    if bus == "emulated-dynamixel" {
        assert!(
            argv.contains("\"backend\":\"dynamixel\"") && argv.contains("/dev/pts/"),
            "the driver drives a pty: {argv}"
        );
        if text.contains("graspability") {
            let arm = argv_of(&domain, "arm-driver");
            assert!(
                arm.contains("\"backend\":\"dynamixel\"") && arm.contains("/dev/pts/"),
                "the arm driver drives a pty: {arm}"
            );
            assert_ne!(pty_of(&arm), pty_of(&argv), "one port per driver");
        }
    }
    let status = orch.wait_for(LIMIT);
    assert!(status.success(), "{name} failed");
    assert!(processes_with_arg(&domain).is_empty());
    assert_eq!(shm_left(&domain), Vec::<String>::new());
    out
}

#[test]
fn coin_runs_give_the_same_summary_through_the_sim_bus_and_the_emulated_dynamixel_bus() {
    let dir = scratch("parity-coin");
    let text = "name = \"parity\"\nkind = \"coin\"\nseed = 7\n\n[coin]\nepsilon = [0.3, 1.0]\n\
                seeds = 2\nepisodes = 25\ngreedy_episodes = 3\n\n[[rigs]]\nid = \"rig0\"\n\
                kind = \"sim\"\n";
    let sim = run_with(&dir, "sim", text, "sim");
    let dxl = run_with(&dir, "dxl", text, "emulated-dynamixel");
    assert_eq!(
        std::fs::read(sim.join("coin_summary.csv")).unwrap(),
        std::fs::read(dxl.join("coin_summary.csv")).unwrap()
    );
}

#[test]
fn s0_runs_give_the_same_summary_and_trials_with_the_whole_cyton_on_the_emulated_bus() {
    let dir = scratch("parity-s0");
    let text = "name = \"parity\"\nkind = \"graspability\"\nseed = 3\n\n[graspability]\n\
                objects = [\"cube\", \"ball\"]\nseeds = 2\nresolution = [160, 120]\n\n\
                [[graspability.methods]]\nmethod = \"M4\"\ngamma = [100.0]\n\n[[rigs]]\n\
                id = \"rig0\"\nkind = \"sim\"\n";
    let sim = run_with(&dir, "sim", text, "sim");
    let dxl = run_with(&dir, "dxl", text, "emulated-dynamixel");
    for file in ["summary.csv", "trials.csv"] {
        assert_eq!(
            std::fs::read(sim.join(file)).unwrap(),
            std::fs::read(dxl.join(file)).unwrap(),
            "{file}"
        );
    }
}
