//! Crash and resume through real processes: kill -9 the orchestrator at three points of an
//! experiment (both kinds), `temper run --resume` it, and get byte-identical summaries with no
//! record journaled twice and none missing; and `--resume` with more seeds runs only the new runs.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::*;

const LIMIT: Duration = Duration::from_secs(600);

fn experiment(dir: &Path, name: &str, seeds: u32) -> PathBuf {
    let text = format!(
        "name = \"resume\"\nkind = [\"graspability\", \"coin\"]\nseed = 21\n\n[graspability]\n\
         objects = [\"cube\", \"ball\"]\nseeds = {seeds}\nresolution = [160, 120]\n\n\
         [[graspability.methods]]\nmethod = \"M3\"\n\n\
         [[graspability.methods]]\nmethod = \"M4\"\ngamma = [100.0]\n\n\
         [coin]\nepisodes = 40\nepsilon = [1.0]\nseeds = 1\ngreedy_episodes = 2\n\n\
         [[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n"
    );
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn run_to_end(cmd: std::process::Command) {
    let (status, stdout, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "{stdout}\n{stderr}");
}

fn outputs(dir: &Path) -> (Vec<u8>, Vec<u8>, Vec<u8>) {
    let read = |f: &str| std::fs::read(dir.join(f)).unwrap();
    (
        read("summary.csv"),
        read("trials.csv"),
        read("coin_summary.csv"),
    )
}

/// Every planned run finished exactly once, and no trial or episode is journaled twice.
fn check_once(dir: &Path, runs: usize) {
    let events = journal(dir);
    let mut finished = BTreeMap::<String, usize>::new();
    let mut records = BTreeSet::new();
    for e in &events {
        match e["event"].as_str().unwrap() {
            "run-finished" => {
                *finished
                    .entry(e["run_id"].as_str().unwrap().into())
                    .or_default() += 1
            }
            "trial" => assert!(
                records.insert((
                    e["run_id"].to_string(),
                    "trial".to_string(),
                    e["trial"].as_u64()
                )),
                "trial journaled twice: {e}"
            ),
            "episode" => assert!(
                records.insert((
                    e["run_id"].to_string(),
                    e["phase"].to_string(),
                    e["episode"].as_u64()
                )),
                "episode journaled twice: {e}"
            ),
            _ => {}
        }
    }
    assert_eq!(finished.len(), runs, "{finished:?}");
    assert!(finished.values().all(|n| *n == 1), "{finished:?}");
    assert_eq!(events.last().unwrap()["status"], "complete");
}

#[test]
fn kill_9_of_the_orchestrator_at_three_points_then_resume_gives_the_same_bytes() {
    let dir = scratch("resume-crash");
    let exp = experiment(&dir, "e.toml", 2);
    let mut cmd = temper();
    cmd.arg("run").arg(&exp).arg("--out").arg(dir.join("ref"));
    run_to_end(cmd);
    let reference = outputs(&dir.join("ref"));
    let runs = 2 * 2 * 2 + 1;
    check_once(&dir.join("ref"), runs);
    let lines = std::fs::read_to_string(dir.join("ref/journal.jsonl"))
        .unwrap()
        .lines()
        .count();

    for (k, fraction) in [0.1, 0.5, 0.9].into_iter().enumerate() {
        let out = dir.join(format!("crash{k}"));
        let at = (lines as f64 * fraction) as usize;
        let mut cmd = temper();
        cmd.arg("run")
            .arg(&exp)
            .arg("--out")
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null());
        let mut orch = Guard::spawn(cmd);
        let domain = orchestrator_domain(orch.pid());
        let start = Instant::now();
        while std::fs::read_to_string(out.join("journal.jsonl"))
            .map(|j| j.lines().count())
            .unwrap_or(0)
            < at
        {
            assert!(
                start.elapsed() < LIMIT,
                "the journal never reached {at} lines"
            );
            std::thread::sleep(Duration::from_millis(2));
        }
        orch.signal(libc::SIGKILL);
        let _ = orch.wait_for(Duration::from_secs(10));
        // The children die with their orchestrator (parent-death signal).
        let start = Instant::now();
        while !processes_with_arg(&domain).is_empty() {
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "orphans of {domain}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        // `temper status` sees the stopped experiment as unfinished.
        let mut cmd = temper();
        cmd.arg("status").arg(&out);
        let (status, text, stderr) = run(cmd, Duration::from_secs(30));
        assert!(status.success(), "{stderr}");
        assert!(text.contains("stopped without an end"), "{text}");
        assert!(!text.contains(&format!("{runs} done")), "{text}");
        let mut cmd = temper();
        cmd.arg("run").arg("--resume").arg(&out);
        run_to_end(cmd);
        check_once(&out, runs);
        assert!(
            journal(&out)
                .iter()
                .any(|e| e["event"] == "experiment-resumed"),
            "crash {k}: the journal shows the resume"
        );
        assert!(
            outputs(&out) == reference,
            "crash {k} at line {at}: the resumed outputs differ from an uninterrupted run"
        );
        // The next start cleaned what the killed run left in shared memory.
        assert_eq!(shm_left(&domain), Vec::<String>::new());
    }
}

#[test]
fn resume_with_more_seeds_runs_only_the_new_runs() {
    let dir = scratch("resume-seeds");
    let one = experiment(&dir, "one.toml", 1);
    let two = experiment(&dir, "two.toml", 2);
    let mut cmd = temper();
    cmd.arg("run").arg(&one).arg("--out").arg(dir.join("grown"));
    run_to_end(cmd);
    let before: BTreeSet<String> = journal(&dir.join("grown"))
        .iter()
        .filter(|e| e["event"] == "run-finished")
        .map(|e| e["run_id"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(before.len(), 2 * 2 + 1);

    let mut cmd = temper();
    cmd.arg("run")
        .arg(&two)
        .arg("--resume")
        .arg(dir.join("grown"));
    run_to_end(cmd);
    let events = journal(&dir.join("grown"));
    let resumed = events
        .iter()
        .position(|e| e["event"] == "experiment-resumed")
        .expect("the resume is journaled");
    let started_after: Vec<String> = events[resumed..]
        .iter()
        .filter(|e| e["event"] == "run-started")
        .map(|e| e["run_id"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(
        started_after.len(),
        2 * 2,
        "only the second seed's runs: {started_after:?}"
    );
    assert!(started_after.iter().all(|r| !before.contains(r)));
    check_once(&dir.join("grown"), 2 * 2 * 2 + 1);

    // The grown experiment gives what a fresh run of the larger grid gives.
    let mut cmd = temper();
    cmd.arg("run").arg(&two).arg("--out").arg(dir.join("fresh"));
    run_to_end(cmd);
    assert!(outputs(&dir.join("grown")) == outputs(&dir.join("fresh")));
}
