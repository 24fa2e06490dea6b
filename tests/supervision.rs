//! End to end: the orchestrator notices a dead or hung child, fails the run clearly and leaves
//! nothing behind.

mod common;

use std::process::Stdio;
use std::time::Duration;

use common::*;

/// Starts a long coin run; returns the orchestrator (stderr piped), its domain and the pid of
/// the first process of `kind` in it.
fn start(dir: &std::path::Path, timeouts: &str, kind: &str) -> (Guard, String, u32) {
    let exp = coin_experiment(dir, "coin-supervised", 500, "[1.0]", "");
    let text = std::fs::read_to_string(&exp).unwrap() + timeouts;
    std::fs::write(&exp, text).unwrap();
    start_run_until(&exp, &dir.join("out"), kind, Stdio::piped())
}

fn stderr_of(orch: &mut Guard) -> String {
    let mut s = String::new();
    std::io::Read::read_to_string(orch.child.stderr.as_mut().unwrap(), &mut s).unwrap();
    s
}

fn assert_clean(domain: &str, dir: &std::path::Path) {
    assert!(
        processes_with_arg(domain).is_empty(),
        "left: {:?}",
        processes_with_arg(domain)
    );
    assert_eq!(shm_left(domain), Vec::<String>::new());
    let events = journal(&dir.join("out"));
    assert!(
        events.iter().any(|e| e["event"] == "actor-failed"),
        "no actor-failed event"
    );
    assert!(
        events.last().unwrap()["status"]
            .as_str()
            .unwrap()
            .starts_with("failed: ")
    );
}

#[test]
fn with_restart_never_a_rig_actor_killed_mid_run_fails_the_run_with_its_exit_status() {
    let dir = scratch("sup-kill");
    let (mut orch, domain, sim) =
        start(&dir, "\n[supervision]\nrestart = \"never\"\n", "simulator");
    // Let episodes flow, then kill the simulator.
    std::thread::sleep(Duration::from_millis(500));
    // SAFETY: kill() of a process of our own test run.
    unsafe { libc::kill(sim as i32, libc::SIGKILL) };
    let status = orch.wait_for(Duration::from_secs(60));
    let err = stderr_of(&mut orch);
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!(
            "simulator on rig0 (pid {sim}) exited with killed by signal 9"
        )),
        "{err}"
    );
    assert_clean(&domain, &dir);
}

#[test]
fn with_restart_never_a_hung_learner_is_detected_by_its_missing_heartbeat() {
    let dir = scratch("sup-hang");
    let (mut orch, domain, learner) = start(
        &dir,
        "\n[timeouts]\nactivity_s = 2.0\nstop_s = 1.0\n[supervision]\nrestart = \"never\"\n",
        "learner",
    );
    // SAFETY: kill() of a process of our own test run.
    unsafe { libc::kill(learner as i32, libc::SIGSTOP) };
    let status = orch.wait_for(Duration::from_secs(60));
    let err = stderr_of(&mut orch);
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("sent no heartbeat for 2s"), "{err}");
    assert_clean(&domain, &dir);
}

#[test]
fn a_hung_learner_is_killed_and_its_run_goes_again_with_the_same_results() {
    let dir = scratch("sup-hang-restart");
    let timeouts = "\n[timeouts]\nactivity_s = 2.0\nstop_s = 1.0\n";
    let (mut orch, domain, learner) = start(&dir, timeouts, "learner");
    std::thread::sleep(Duration::from_millis(300));
    // SAFETY: kill() of a process of our own test run.
    unsafe { libc::kill(learner as i32, libc::SIGSTOP) };
    let status = orch.wait_for(Duration::from_secs(120));
    let err = stderr_of(&mut orch);
    assert!(status.success(), "{err}");
    assert!(err.contains("sent no heartbeat for 2s"), "{err}");
    let events = journal(&dir.join("out"));
    assert!(
        events.iter().any(|e| e["event"] == "run-aborted"),
        "the hung attempt is journaled as aborted"
    );
    assert!(processes_with_arg(&domain).is_empty());
    assert_eq!(shm_left(&domain), Vec::<String>::new());
    // The same experiment uninterrupted gives the same bytes.
    let exp = dir.join("coin-supervised.toml");
    let (status, out, err) = run(
        {
            let mut cmd = temper();
            cmd.arg("run").arg(&exp).arg("--out").arg(dir.join("ref"));
            cmd
        },
        Duration::from_secs(120),
    );
    assert!(status.success(), "{out}\n{err}");
    assert_eq!(
        std::fs::read(dir.join("out/coin_summary.csv")).unwrap(),
        std::fs::read(dir.join("ref/coin_summary.csv")).unwrap()
    );
}
