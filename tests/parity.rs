//! Sim-to-real parity (issue 6): the same coin experiment and the same short S0 experiment, run
//! once with the gripper driver's `sim` backend and once with its Dynamixel backend speaking
//! Protocol 1.0 over the simulator's emulated servo bus on a pseudo-terminal, give
//! byte-identical summaries. (S0's arm joints are not emulated yet: its arm stays on `sim`.)

mod common;

use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

use common::*;

const LIMIT: Duration = Duration::from_secs(600);

/// Runs `text` with the rig on `bus`; returns the output folder. For the emulated bus, checks
/// that the gripper driver really drives a Dynamixel port on a pseudo-terminal.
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
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn s0_runs_give_the_same_summary_and_trials_with_the_cyton_gripper_on_the_emulated_bus() {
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
    std::fs::remove_dir_all(&dir).unwrap();
}
