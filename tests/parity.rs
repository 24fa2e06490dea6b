//! Sim-to-real parity: the same coin experiment and the same short S0 experiment, run
//! once with the drivers' `sim` backends and once with their Dynamixel backends speaking
//! Protocol 1.0 over the simulator's emulated servo buses on pseudo-terminals, give
//! byte-identical summaries (and, for S0, trials). The default S1 experiment gives the same
//! summary with its arm over EGM (the arm driver's ABB backend, UDP to the simulator's
//! emulated IRB 140 controller) and its gripper over the emulated Dynamixel bus, and with
//! controller faults injected mid-motion each attempt they strike is aborted, journaled with
//! the fault's name, and rerun to the same bytes. S1: the gripper driver on the fingers' bus.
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

/// Runs `text` as it is; returns the output folder.
fn run_text(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let exp = dir.join(format!("{name}.toml"));
    std::fs::write(&exp, text).unwrap();
    let out = dir.join(name);
    let (mut orch, domain, driver) = start_run_until(&exp, &out, "arm-driver", Stdio::null());
    if text.contains("emulated-egm") {
        let argv = processes_with_arg(&domain)
            .into_iter()
            .find(|(p, _)| *p == driver)
            .map(|(_, a)| a.join(" "))
            .unwrap_or_default();
        assert!(
            argv.contains("\"backend\":\"abb-egm\""),
            "the arm driver speaks EGM: {argv}"
        );
    }
    let status = orch.wait_for(LIMIT);
    assert!(status.success(), "{name} failed");
    assert!(processes_with_arg(&domain).is_empty());
    assert_eq!(shm_left(&domain), Vec::<String>::new());
    out
}

/// The embedded default experiment's S1 part (its `[coin]` section and rigs, `kind = "coin"`),
/// each rig with `extra`.
fn default_s1(extra: &str) -> String {
    let text = temper_orchestrator::experiment::DEFAULT_EXPERIMENT;
    let (head, s0) = text.split_once("[graspability]").unwrap();
    let (_, s1) = s0.split_once("[coin]").unwrap();
    format!("{head}[coin]{s1}")
        .replace("kind = [\"graspability\", \"coin\"]", "kind = \"coin\"")
        .replace("kind = \"sim\"\n", &format!("kind = \"sim\"\n{extra}"))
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

#[test]
fn the_default_s1_experiment_gives_the_same_summary_with_its_arm_over_emulated_egm() {
    let dir = scratch("parity-egm");
    let sim = run_text(&dir, "sim", &default_s1(""));
    let egm = run_text(
        &dir,
        "egm",
        &default_s1("arm_bus = \"emulated-egm\"\nservo_bus = \"emulated-dynamixel\"\n"),
    );
    assert_eq!(
        std::fs::read(sim.join("coin_summary.csv")).unwrap(),
        std::fs::read(egm.join("coin_summary.csv")).unwrap()
    );
}

#[test]
fn each_injected_controller_fault_aborts_its_attempt_by_name_and_the_rerun_gives_the_same_bytes() {
    let dir = scratch("parity-egm-faults");
    let text = "name = \"parity\"\nkind = \"coin\"\nseed = 7\n\n[coin]\nepsilon = [0.3, 1.0]\n\
                seeds = 2\nepisodes = 25\ngreedy_episodes = 3\n\n[[rigs]]\nid = \"rig0\"\n\
                kind = \"sim\"\n";
    let sim = run_text(&dir, "sim", text);
    // Each fault strikes mid-motion and lasts 0.2–0.4 s of controller time (the operator
    // clears it); "lost" for 60 cycles outlasts the driver's 25 cycles without feedback.
    let faults = "arm_bus = \"emulated-egm\"\nservo_bus = \"emulated-dynamixel\"\negm_faults = [\n\
        { kind = \"e-stop\", motion = 5, after_cycles = 10, cycles = 100 },\n\
        { kind = \"collision\", motion = 40, after_cycles = 30, cycles = 100 },\n\
        { kind = \"motors-off\", motion = 80, after_cycles = 5, cycles = 100 },\n\
        { kind = \"lost\", motion = 120, after_cycles = 20, cycles = 60 },\n\
        { kind = \"rapid-stop\", motion = 160, after_cycles = 20, cycles = 60 },\n\
        { kind = \"egm-stop\", motion = 200, after_cycles = 20, cycles = 60 },\n\
        { kind = \"late\", motion = 240, after_cycles = 20, cycles = 5 },\n]\n";
    let faulty = run_text(
        &dir,
        "faulty",
        &text.replace("kind = \"sim\"\n", &format!("kind = \"sim\"\n{faults}")),
    );
    assert_eq!(
        std::fs::read(sim.join("coin_summary.csv")).unwrap(),
        std::fs::read(faulty.join("coin_summary.csv")).unwrap()
    );
    let aborted: Vec<String> = journal(&faulty)
        .iter()
        .filter(|e| e["event"] == "run-aborted")
        .map(|e| e["reason"].as_str().unwrap_or_default().to_string())
        .collect();
    for name in [
        "arm faulted: emergency stop",
        "arm faulted: collision stop",
        "arm faulted: the controller's motors are off",
        "arm faulted: no feedback from the controller for 25 cycles",
        "arm faulted: the controller's RAPID program has stopped",
        "arm faulted: EGM is not running on the controller",
    ] {
        assert_eq!(
            aborted.iter().filter(|r| r.contains(name)).count(),
            1,
            "{name}: {aborted:#?}"
        );
    }
    // A late burst of feedback only slows a motion down: six aborts, not seven.
    assert_eq!(aborted.len(), 6, "{aborted:#?}");
}
