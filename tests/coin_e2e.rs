//! End to end: S1 coin experiments through real `temper` processes.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

use common::*;

const LIMIT: Duration = Duration::from_secs(300);

/// Every episode journaled exactly once, per run: `episodes` training and 3 greedy.
fn check_journal(dir: &std::path::Path, runs: usize, episodes: u64) {
    let events = journal(dir);
    let mut per_run: BTreeMap<String, BTreeSet<(String, u64)>> = BTreeMap::new();
    let mut lines = 0;
    for e in events.iter().filter(|e| e["event"] == "episode") {
        lines += 1;
        let key = (
            e["phase"].as_str().unwrap().to_string(),
            e["episode"].as_u64().unwrap(),
        );
        assert!(
            per_run
                .entry(e["run_id"].as_str().unwrap().into())
                .or_default()
                .insert(key),
            "duplicate {e}"
        );
    }
    assert_eq!(per_run.len(), runs);
    for (run, eps) in &per_run {
        let train: Vec<u64> = eps
            .iter()
            .filter(|(p, _)| p == "train")
            .map(|(_, n)| *n)
            .collect();
        let greedy: Vec<u64> = eps
            .iter()
            .filter(|(p, _)| p == "greedy")
            .map(|(_, n)| *n)
            .collect();
        assert_eq!(train, (0..episodes).collect::<Vec<_>>(), "run {run}");
        assert_eq!(greedy, vec![0, 1, 2], "run {run}");
    }
    assert_eq!(lines, runs * (episodes as usize + 3));
    assert_eq!(
        events
            .iter()
            .filter(|e| e["event"] == "run-finished")
            .count(),
        runs
    );
    let last = events.last().unwrap();
    assert_eq!(last["event"], "experiment-ended");
    assert_eq!(last["status"], "complete");
}

#[test]
fn two_learners_share_one_rig_every_episode_journaled_once_and_results_reproduce() {
    let dir = scratch("coin-twice");
    let exp = coin_experiment(&dir, "coin-e2e", 30, "[1.0, 0.3]", "");
    let mut summaries = Vec::new();
    for out in ["a", "b"] {
        let mut cmd = temper();
        cmd.arg("run").arg(&exp).arg("--out").arg(dir.join(out));
        let mut cmd_guarded = cmd;
        cmd_guarded.stdout(std::process::Stdio::piped());
        let (status, stdout, stderr) = run(cmd_guarded, LIMIT);
        assert!(status.success(), "temper run failed: {stdout}\n{stderr}");
        assert!(stdout.contains("outputs:"), "{stdout}");
        check_journal(&dir.join(out), 2, 30);
        for f in [
            "coin_summary.csv",
            "report.md",
            "fig10_returns.svg",
            "fig9_greedy.svg",
            "experiment.toml",
        ] {
            assert!(dir.join(out).join(f).exists(), "{f} missing");
        }
        summaries.push(std::fs::read(dir.join(out).join("coin_summary.csv")).unwrap());
    }
    assert_eq!(
        summaries[0], summaries[1],
        "coin_summary.csv differs between two runs of one experiment"
    );
    assert_eq!(String::from_utf8_lossy(&summaries[0]).lines().count(), 3);

    // The same learners on a pool of two rigs: scheduled differently, the same results.
    let two = coin_experiment(
        &dir,
        "coin-e2e",
        30,
        "[1.0, 0.3]",
        "\n[[rigs]]\nid = \"rig1\"\nkind = \"sim\"\n",
    );
    let mut cmd = temper();
    cmd.arg("run")
        .arg(&two)
        .arg("--out")
        .arg(dir.join("two-rigs"));
    let (status, stdout, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "{stdout}\n{stderr}");
    check_journal(&dir.join("two-rigs"), 2, 30);
    let rigs: BTreeSet<String> = journal(&dir.join("two-rigs"))
        .iter()
        .filter(|e| e["event"] == "run-started")
        .map(|e| e["rig"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(rigs.len(), 2, "both rigs must be used: {rigs:?}");
    assert_eq!(
        std::fs::read(dir.join("two-rigs/coin_summary.csv")).unwrap(),
        summaries[0],
        "results depend on the rig count"
    );
}

#[test]
fn the_rig_runs_as_separate_processes_and_ctrl_c_leaves_nothing_behind() {
    // The embedded default's S1 part (500 episodes × 2 learners), stopped halfway.
    let dir = scratch("coin-ctrl-c");
    let exp = coin_experiment(&dir, "coin-ctrl-c", 500, "[1.0, 0.3]", "");
    let mut cmd = temper();
    cmd.arg("run")
        .arg(&exp)
        .arg("--out")
        .arg(dir.join("out"))
        .stdout(std::process::Stdio::null());
    let mut orch = Guard::spawn(cmd);
    let domain = orchestrator_domain(orch.pid());

    // Every actor kind appears as its own OS process in this run's domain.
    let kinds = [
        "simulator",
        "gripper-driver",
        "arm-driver",
        "camera",
        "learner",
    ];
    let start = Instant::now();
    let mut seen = BTreeMap::new();
    while seen.len() < kinds.len() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "only saw {seen:?}"
        );
        for (pid, argv) in processes_with_arg(&domain) {
            if let Some(k) = kinds.iter().find(|k| argv.iter().any(|a| a == *k)) {
                seen.insert(*k, pid);
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let pids: BTreeSet<u32> = seen.values().copied().collect();
    assert_eq!(
        pids.len(),
        kinds.len(),
        "actors must be distinct processes: {seen:?}"
    );
    assert!(!pids.contains(&orch.pid()));
    // The episodes flow: wait for journaled episodes, then press Ctrl-C (SIGINT to the group).
    let journal_path = dir.join("out").join("journal.jsonl");
    while std::fs::read_to_string(&journal_path)
        .map(|j| j.matches("\"episode\"").count())
        .unwrap_or(0)
        < 1
    {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no episode journaled"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    orch.signal_group(libc::SIGINT);
    let status = orch.wait_for(Duration::from_secs(30));
    assert_eq!(status.code(), Some(130), "Ctrl-C exit status");
    assert!(
        processes_with_arg(&domain).is_empty(),
        "processes left: {:?}",
        processes_with_arg(&domain)
    );
    assert_eq!(
        shm_left(&domain),
        Vec::<String>::new(),
        "shared memory left behind"
    );
    let events = journal(&dir.join("out"));
    assert_eq!(events.last().unwrap()["status"], "interrupted");
    remove_global_mgmt(&domain);
}

#[test]
fn sigterm_to_the_orchestrator_alone_stops_every_child() {
    let dir = scratch("coin-sigterm");
    let exp = coin_experiment(&dir, "coin-term", 500, "[1.0]", "");
    let (mut orch, domain, _) = start_run_until(
        &exp,
        &dir.join("out"),
        "learner",
        std::process::Stdio::inherit(),
    );
    orch.signal(libc::SIGTERM);
    let status = orch.wait_for(Duration::from_secs(30));
    assert_eq!(status.code(), Some(130));
    assert!(processes_with_arg(&domain).is_empty());
    assert_eq!(shm_left(&domain), Vec::<String>::new());
    remove_global_mgmt(&domain);
}

#[test]
fn kill_9_of_the_orchestrator_takes_its_children_along_and_the_next_start_cleans_up() {
    let dir = scratch("coin-kill9");
    let exp = coin_experiment(&dir, "coin-kill", 500, "[1.0]", "");
    let (mut orch, domain, _) = start_run_until(
        &exp,
        &dir.join("out"),
        "learner",
        std::process::Stdio::inherit(),
    );
    orch.signal(libc::SIGKILL);
    orch.wait_for(Duration::from_secs(10));
    // The children get SIGTERM from the kernel (parent-death signal) and stop by themselves.
    let start = Instant::now();
    while !processes_with_arg(&domain).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "orphans: {:?}",
            processes_with_arg(&domain)
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // The orchestrator's own node died with it; the next start (here `temper cleanup`, which
    // every `temper run` does first) removes what it left.
    let mut cleanup = temper();
    cleanup.arg("cleanup");
    let (status, out, _) = run(cleanup, Duration::from_secs(30));
    assert!(status.success(), "{out}");
    assert_eq!(shm_left(&domain), Vec::<String>::new());
    let nodes_left = std::fs::read_dir("/tmp/iceoryx2/nodes")
        .map(|rd| {
            rd.flatten()
                .flat_map(|n| std::fs::read_dir(n.path()).into_iter().flatten().flatten())
                .filter(|f| f.file_name().to_string_lossy().starts_with(&domain))
                .count()
        })
        .unwrap_or(0);
    assert_eq!(nodes_left, 0, "node records of the crashed run are left");
}

#[test]
fn a_smart_camera_pushing_every_cycle_works_like_one_answering_on_request() {
    let dir = scratch("coin-cycle");
    let cycle = coin_experiment(
        &dir,
        "coin-cycle",
        4,
        "[0.3]",
        "smart_camera_mode = \"cycle\"\nsmart_camera_cycle_s = 0.02\n",
    );
    let on_request = coin_experiment(&dir, "coin-request", 4, "[0.3]", "");
    for (exp, out) in [(&cycle, "cycle"), (&on_request, "request")] {
        let mut cmd = temper();
        cmd.arg("run").arg(exp).arg("--out").arg(dir.join(out));
        let (status, stdout, stderr) = run(cmd, LIMIT);
        assert!(status.success(), "{stdout}\n{stderr}");
        check_journal(&dir.join(out), 1, 4);
    }
    assert_eq!(
        std::fs::read(dir.join("cycle/coin_summary.csv")).unwrap(),
        std::fs::read(dir.join("request/coin_summary.csv")).unwrap()
    );
}
