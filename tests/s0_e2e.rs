//! End to end: a short S0 graspability experiment through real `temper` processes (simulator,
//! camera, perception, grasp planning, arm and gripper drivers, one learner per run): every
//! trial journaled once, and the same experiment twice, or on two rigs, gives byte-identical
//! `summary.csv` and `trials.csv`.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::time::Duration;

use common::*;

const LIMIT: Duration = Duration::from_secs(600);

fn s0_experiment(dir: &Path, rigs: usize) -> std::path::PathBuf {
    let mut text = String::from(
        "name = \"s0-e2e\"\nkind = \"graspability\"\nseed = 11\n\n[graspability]\n\
         objects = [\"cube\", \"ball\"]\nseeds = 2\nresolution = [160, 120]\nmin_cluster_points = 250\n\n\
         [[graspability.methods]]\nmethod = \"M3\"\n\n\
         [[graspability.methods]]\nmethod = \"M4\"\ngamma = [100.0]\n",
    );
    for r in 0..rigs {
        text.push_str(&format!("\n[[rigs]]\nid = \"rig{r}\"\nkind = \"sim\"\n"));
    }
    let path = dir.join(format!("s0-{rigs}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Every run's trials are 1..=n once each, its last trial decides, and it finished.
fn check_journal(dir: &Path, runs: usize) -> usize {
    let events = journal(dir);
    let mut per_run: BTreeMap<String, BTreeSet<u64>> = BTreeMap::new();
    let mut last_decision: BTreeMap<String, String> = BTreeMap::new();
    for e in events.iter().filter(|e| e["event"] == "trial") {
        let run = e["run_id"].as_str().unwrap().to_string();
        let ov = e["ov_cm"].as_f64().unwrap();
        assert!(ov.is_finite() && ov >= 0.0, "{e}");
        assert!(
            per_run
                .entry(run.clone())
                .or_default()
                .insert(e["trial"].as_u64().unwrap()),
            "duplicate trial {e}"
        );
        last_decision.insert(run, e["decision"].as_str().unwrap().to_string());
    }
    assert_eq!(per_run.len(), runs, "runs with trials");
    let mut total = 0;
    for (run, trials) in &per_run {
        let n = trials.len() as u64;
        assert_eq!(trials, &(1..=n).collect::<BTreeSet<_>>(), "run {run}");
        assert!(
            ["graspable", "not-graspable", "exhausted"].contains(&last_decision[run].as_str()),
            "run {run} ended with {}",
            last_decision[run]
        );
        total += trials.len();
    }
    let finished: Vec<_> = events
        .iter()
        .filter(|e| e["event"] == "run-finished")
        .collect();
    assert_eq!(finished.len(), runs);
    for f in finished {
        let run = f["run_id"].as_str().unwrap();
        assert_eq!(
            f["episodes"].as_u64().unwrap() as usize,
            per_run[run].len(),
            "run {run}: Finished counts its records"
        );
    }
    let last = events.last().unwrap();
    assert_eq!(last["event"], "experiment-ended");
    assert_eq!(last["status"], "complete");
    total
}

#[test]
fn a_short_s0_experiment_runs_through_every_actor_and_reproduces_bit_for_bit() {
    let dir = scratch("s0-e2e");
    let one = s0_experiment(&dir, 1);
    let mut outputs = Vec::new();
    for out in ["a", "b"] {
        let mut cmd = temper();
        cmd.arg("run").arg(&one).arg("--out").arg(dir.join(out));
        let (status, stdout, stderr) = run(cmd, LIMIT);
        assert!(status.success(), "temper run failed: {stdout}\n{stderr}");
        let trials = check_journal(&dir.join(out), 2 * 2 * 2);
        assert!(trials >= 8, "{trials} trials");
        for f in [
            "summary.csv",
            "trials.csv",
            "report.md",
            "fig4_cube.svg",
            "fig6_ball.svg",
            "fig7_trials.svg",
            "experiment.toml",
            "fixtures/cube.pairs.json",
        ] {
            assert!(dir.join(out).join(f).exists(), "{f} missing");
        }
        let summary = std::fs::read_to_string(dir.join(out).join("summary.csv")).unwrap();
        assert_eq!(summary.lines().count(), 1 + 2 * 2, "{summary}");
        outputs.push((
            summary,
            std::fs::read(dir.join(out).join("trials.csv")).unwrap(),
        ));
    }
    assert_eq!(
        outputs[0].0, outputs[1].0,
        "summary.csv differs between two runs"
    );
    assert!(
        outputs[0].1 == outputs[1].1,
        "trials.csv differs between two runs"
    );
    // Every actor of the rig ran as its own process: the journal's trials came through them.
    let report = std::fs::read_to_string(dir.join("a/report.md")).unwrap();
    assert!(report.contains("## S0: graspability"), "{report}");

    // Two rigs: scheduled differently, the same bytes.
    let two = s0_experiment(&dir, 2);
    let mut cmd = temper();
    cmd.arg("run").arg(&two).arg("--out").arg(dir.join("two"));
    let (status, stdout, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "{stdout}\n{stderr}");
    check_journal(&dir.join("two"), 8);
    let rigs: BTreeSet<String> = journal(&dir.join("two"))
        .iter()
        .filter(|e| e["event"] == "run-started")
        .map(|e| e["rig"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(rigs.len(), 2, "both rigs used: {rigs:?}");
    assert_eq!(
        std::fs::read_to_string(dir.join("two/summary.csv")).unwrap(),
        outputs[0].0
    );
    assert!(std::fs::read(dir.join("two/trials.csv")).unwrap() == outputs[0].1);
}

#[test]
fn every_s0_rig_actor_is_its_own_process_and_ctrl_c_leaves_nothing() {
    let dir = scratch("s0-procs");
    let exp = s0_experiment(&dir, 1);
    let (orch, domain, _) = start_run_until(
        &exp,
        &dir.join("out"),
        "learner",
        std::process::Stdio::null(),
    );
    let kinds: BTreeSet<String> = processes_with_arg(&domain)
        .into_iter()
        .filter_map(|(_, args)| {
            let i = args.iter().position(|a| a == "actor")?;
            args.get(i + 1).cloned()
        })
        .collect();
    for k in [
        "simulator",
        "gripper-driver",
        "arm-driver",
        "camera",
        "perception",
        "grasp-planning",
        "learner",
    ] {
        assert!(kinds.contains(k), "{k} not running: {kinds:?}");
    }
    orch.signal_group(libc::SIGINT);
    let mut orch = orch;
    let status = orch.wait_for(Duration::from_secs(60));
    assert_eq!(status.code(), Some(130));
    assert!(processes_with_arg(&domain).is_empty());
    assert_eq!(shm_left(&domain), Vec::<String>::new());
}

#[test]
fn live_pairs_come_from_algorithm_1_on_what_perception_sees() {
    // pair_source = "live": grasp planning runs Algorithm 1 and the feasibility filter on the
    // edge cloud perception publishes for the run's first frame; the run learns on those pairs.
    // The planner waits half the reply timeout for that first edge cloud: the default 5 s is
    // short for a debug build on a loaded two-core machine running three rigs at once.
    let dir = scratch("s0-live");
    let exp = dir.join("live.toml");
    std::fs::write(
        &exp,
        "name = \"s0-live\"\nkind = \"graspability\"\nseed = 5\n\n[graspability]\n\
         objects = [\"cube\"]\nseeds = 1\npair_source = \"live\"\nresolution = [320, 240]\n\n\
         [[graspability.methods]]\nmethod = \"M3\"\n\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n\n\
         [timeouts]\nreply_s = 30.0\n",
    )
    .unwrap();
    let mut cmd = temper();
    cmd.arg("run").arg(&exp).arg("--out").arg(dir.join("out"));
    let (status, stdout, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "{stdout}\n{stderr}");
    let trials = check_journal(&dir.join("out"), 1);
    assert!(trials >= 1);
    let pairs: BTreeSet<u64> = journal(&dir.join("out"))
        .iter()
        .filter(|e| e["event"] == "trial")
        .map(|e| e["pair"].as_u64().unwrap())
        .collect();
    assert!(!pairs.is_empty(), "trials name the live pairs they used");
    // No fixture was used: the output holds no copy of one.
    assert!(!dir.join("out/fixtures").exists());
}
