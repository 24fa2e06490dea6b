//! Leases through real processes: equal learners on two rigs with a lease quantum take turns
//! (Jain's index ≥ 0.95), no rig ever has two holders, a learner killed mid-lease loses its
//! lease and its run goes on from its checkpoint with the same results; and a rig that fails
//! its self-test is quarantined while the experiment finishes on the others.

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::*;

const LIMIT: Duration = Duration::from_secs(600);

fn coin(dir: &Path, name: &str, rigs: usize, quantum: u32) -> PathBuf {
    let mut text = format!(
        "name = \"{name}\"\nkind = \"coin\"\nseed = 5\n\n[coin]\nepsilon = [0.3]\nseeds = 6\n\
         episodes = 30\ngreedy_episodes = 2\n\n[leases]\nquantum_trials = {quantum}\n"
    );
    for r in 0..rigs {
        text.push_str(&format!("\n[[rigs]]\nid = \"rig{r}\"\nkind = \"sim\"\n"));
    }
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Checks, event by event, that a rig is granted only when free, that a run holds one lease at
/// a time, and that every record comes from the rig of its run's latest lease (a record sent
/// just before its learner was killed may be journaled after the revocation); returns the
/// leases granted per rig.
fn assert_exclusive(events: &[serde_json::Value]) -> HashMap<String, usize> {
    let mut holder: HashMap<String, String> = HashMap::new(); // rig → run
    let mut latest: HashMap<String, String> = HashMap::new(); // run → rig
    let mut granted: HashMap<String, usize> = HashMap::new();
    for (i, e) in events.iter().enumerate() {
        let rig = e["rig"].as_str().unwrap_or_default().to_string();
        let run = e["run_id"].as_str().unwrap_or_default().to_string();
        match e["event"].as_str().unwrap() {
            "lease-granted" => {
                assert!(
                    !holder.contains_key(&rig),
                    "event {i}: {rig} granted to {run} while {} holds it",
                    holder[&rig]
                );
                assert!(
                    !holder.values().any(|r| *r == run),
                    "event {i}: run {run} holds two leases"
                );
                holder.insert(rig.clone(), run.clone());
                latest.insert(run, rig.clone());
                *granted.entry(rig).or_default() += 1;
            }
            "lease-ended" | "lease-revoked" => {
                assert_eq!(holder.remove(&rig), Some(run), "event {i}: {e}");
            }
            "episode" | "trial" => assert_eq!(
                latest.get(&run),
                Some(&rig),
                "event {i}: a record from a rig its run was not leased"
            ),
            _ => {}
        }
    }
    granted
}

/// Jain's index of the records per run when the first run finished.
fn fairness(events: &[serde_json::Value]) -> f64 {
    let mut served: HashMap<String, f64> = HashMap::new();
    for e in events {
        match e["event"].as_str().unwrap() {
            "lease-granted" => {
                served
                    .entry(e["run_id"].as_str().unwrap().into())
                    .or_insert(0.0);
            }
            "episode" | "trial" => {
                *served
                    .entry(e["run_id"].as_str().unwrap().into())
                    .or_insert(0.0) += 1.0;
            }
            "run-finished" => break,
            _ => {}
        }
    }
    let xs: Vec<f64> = served.into_values().collect();
    let sum: f64 = xs.iter().sum();
    sum * sum / (xs.len() as f64 * xs.iter().map(|x| x * x).sum::<f64>())
}

#[test]
fn equal_learners_take_turns_on_exclusive_leases_and_a_dead_learners_lease_is_revoked() {
    let dir = scratch("leases");
    let mut cmd = temper();
    cmd.arg("run")
        .arg(coin(&dir, "ref", 1, 0))
        .arg("--out")
        .arg(dir.join("ref"));
    let (status, stdout, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "{stdout}\n{stderr}");

    let out = dir.join("turns");
    let exp = coin(&dir, "turns", 2, 5);
    let (mut orch, domain, _) = start_run_until(&exp, &out, "learner", std::process::Stdio::null());
    // Kill -9 the learner of a run in the middle of its lease (a run's learner, not a
    // self-test, and not one that already reported its quantum used): the run whose latest
    // lease is still open in the journal. Leases are short, so try until one is revoked.
    let start = Instant::now();
    let mut victims = Vec::new();
    while !journal_text(&out).contains("\"event\":\"lease-revoked\"") {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no lease revoked: {victims:?}"
        );
        std::thread::sleep(Duration::from_millis(30));
        // The journal is being written: a torn last line is skipped.
        let so_far: Vec<serde_json::Value> = journal_text(&out)
            .lines()
            .filter_map(|l| serde_json::from_str(l).ok())
            .collect();
        let Some(run) = open_lease(&so_far) else {
            continue;
        };
        if let Some((pid, _)) = processes_with_arg(&domain).into_iter().find(|(_, a)| {
            a.iter()
                .any(|x| x.contains(&format!("\"run_id\":\"{run}\"")))
        }) {
            // SAFETY: kill() of a process of our own test run.
            unsafe { libc::kill(pid as i32, libc::SIGKILL) };
            victims.push(pid);
            std::thread::sleep(Duration::from_millis(300));
        }
    }
    let status = orch.wait_for(LIMIT);
    assert!(
        status.success(),
        "the experiment goes on without its learner"
    );

    let events = journal(&out);
    let granted = assert_exclusive(&events);
    assert!(
        granted.len() == 2 && granted.values().all(|&n| n >= 3),
        "both rigs take turns: {granted:?}"
    );
    assert!(
        events.iter().any(|e| e["event"] == "lease-revoked"
            && victims
                .iter()
                .any(|v| e["reason"].as_str().unwrap().contains(&format!("pid {v})")))),
        "the dead learner's lease is revoked"
    );
    assert!(events.iter().any(|e| e["event"] == "run-aborted"));
    let j = fairness(&events);
    assert!(j >= 0.95, "Jain's index {j}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Jain's fairness index"), "{report}");
    assert_eq!(
        std::fs::read(out.join("coin_summary.csv")).unwrap(),
        std::fs::read(dir.join("ref").join("coin_summary.csv")).unwrap(),
        "turns on two rigs and a killed learner give the results of one rig"
    );
    assert!(processes_with_arg(&domain).is_empty());
    assert_eq!(shm_left(&domain), Vec::<String>::new());
}

/// A run whose latest lease is open in the journal and has served at most one episode.
fn open_lease(events: &[serde_json::Value]) -> Option<String> {
    let mut open: HashMap<String, u32> = HashMap::new();
    for e in events {
        let run = e["run_id"].as_str().unwrap_or_default().to_string();
        match e["event"].as_str().unwrap() {
            "lease-granted" => {
                open.insert(run, 0);
            }
            "lease-ended" | "lease-revoked" | "run-finished" => {
                open.remove(&run);
            }
            "episode" => {
                if let Some(n) = open.get_mut(&run) {
                    *n += 1;
                }
            }
            _ => {}
        }
    }
    open.into_iter().find(|(_, n)| *n <= 1).map(|(r, _)| r)
}

fn journal_text(out: &Path) -> String {
    std::fs::read_to_string(out.join("journal.jsonl")).unwrap_or_default()
}

fn s0(dir: &Path, name: &str, rigs: &str) -> PathBuf {
    let text = format!(
        "name = \"{name}\"\nkind = \"graspability\"\nseed = 3\n\n[graspability]\n\
         objects = [\"cube\", \"ball\"]\nseeds = 2\nresolution = [160, 120]\n\n\
         [[graspability.methods]]\nmethod = \"M4\"\ngamma = [100.0]\n{rigs}"
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_rig_that_fails_its_self_test_is_quarantined_and_the_experiment_finishes_on_the_others() {
    let dir = scratch("selftest");
    let rig0 = "\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n";
    let mut cmd = temper();
    cmd.arg("run")
        .arg(s0(&dir, "ref", rig0))
        .arg("--out")
        .arg(dir.join("ref"));
    let (status, stdout, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "{stdout}\n{stderr}");

    let capped = format!("{rig0}\n[[rigs]]\nid = \"rig1\"\nkind = \"sim\"\nfault = \"lens-cap\"\n");
    let mut cmd = temper();
    cmd.arg("run")
        .arg(s0(&dir, "capped", &capped))
        .arg("--out")
        .arg(dir.join("capped"));
    let (status, stdout, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "{stdout}\n{stderr}");
    let events = journal(&dir.join("capped"));
    let test = events
        .iter()
        .find(|e| e["event"] == "self-test" && e["rig"] == "rig1")
        .expect("rig1's self-test");
    assert_eq!(test["passed"], false);
    assert!(
        test["detail"]
            .as_str()
            .unwrap()
            .contains("the camera does not see the table"),
        "{test}"
    );
    assert!(
        events
            .iter()
            .any(|e| e["event"] == "rig-quarantined" && e["rig"] == "rig1")
    );
    assert!(
        !events
            .iter()
            .any(|e| e["event"] == "lease-granted" && e["rig"] == "rig1"),
        "a rig that failed its self-test is never leased"
    );
    assert_eq!(
        std::fs::read(dir.join("capped").join("summary.csv")).unwrap(),
        std::fs::read(dir.join("ref").join("summary.csv")).unwrap()
    );
    let mut cmd = temper();
    cmd.arg("status").arg(dir.join("capped"));
    let (_, status_text, _) = run(cmd, Duration::from_secs(30));
    assert!(status_text.contains("quarantined: rig1"), "{status_text}");
    assert!(
        status_text.contains("self-tests failed: 1"),
        "{status_text}"
    );
}

#[test]
fn a_lease_past_its_deadline_is_revoked_and_its_attempt_aborted() {
    let dir = scratch("deadline");
    // Episodes of about 3 s (realtime, the timing model at a fifth) against a 1 s deadline:
    // every lease is revoked with its episode in flight, until the run has used its attempts.
    let text = "name = \"deadline\"\nkind = \"coin\"\nseed = 5\n\n[coin]\nepsilon = [0.3]\n\
                seeds = 1\nepisodes = 5\ngreedy_episodes = 0\n\n[leases]\ndeadline_s = 1.0\n\n\
                [supervision]\nmax_attempts = 2\n\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n\
                realtime = true\ntiming_scale = 0.2\n";
    let exp = dir.join("deadline.toml");
    std::fs::write(&exp, text).unwrap();
    let mut cmd = temper();
    cmd.arg("run").arg(&exp).arg("--out").arg(dir.join("out"));
    let (status, stdout, stderr) = run(cmd, LIMIT);
    assert_eq!(status.code(), Some(1), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("aborted 2 times") && stderr.contains("passed its deadline of 1 s"),
        "{stderr}"
    );
    let events = journal(&dir.join("out"));
    let revoked: Vec<_> = events
        .iter()
        .filter(|e| e["event"] == "lease-revoked")
        .collect();
    assert_eq!(revoked.len(), 2, "{revoked:?}");
    assert!(revoked.iter().all(|e| {
        e["reason"]
            .as_str()
            .unwrap()
            .contains("passed its deadline")
    }));
    assert_exclusive(&events);
}
