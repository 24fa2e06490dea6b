//! Faults through real processes: the same S0 experiment on 1 rig, on 4 rigs, and on 2 rigs
//! while a fault injector kill -9s random actors (simulator, drivers, camera, perception, grasp
//! planning, learner) during trials gives byte-identical `summary.csv` and `trials.csv`; the
//! fault run's journal shows the aborted attempts and the rig restarts.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::*;
use rand::{RngExt, SeedableRng};

const LIMIT: Duration = Duration::from_secs(600);
const KINDS: [&str; 7] = [
    "simulator",
    "gripper-driver",
    "arm-driver",
    "camera",
    "perception",
    "grasp-planning",
    "learner",
];

fn experiment(dir: &Path, rigs: usize) -> PathBuf {
    let mut text = String::from(
        "name = \"faults\"\nkind = \"graspability\"\nseed = 21\n\n[graspability]\n\
         objects = [\"cube\", \"pin\", \"ball\"]\nseeds = 8\nresolution = [160, 120]\n\n\
         [[graspability.methods]]\nmethod = \"M3\"\n\n\
         [[graspability.methods]]\nmethod = \"M4\"\ngamma = [100.0]\n\n\
         [supervision]\nmax_restarts = 50\nmax_attempts = 10\n",
    );
    for r in 0..rigs {
        text.push_str(&format!("\n[[rigs]]\nid = \"rig{r}\"\nkind = \"sim\"\n"));
    }
    let path = dir.join(format!("faults-{rigs}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

fn outputs(dir: &Path) -> (Vec<u8>, Vec<u8>) {
    (
        std::fs::read(dir.join("summary.csv")).unwrap(),
        std::fs::read(dir.join("trials.csv")).unwrap(),
    )
}

#[test]
fn results_are_the_same_on_one_rig_four_rigs_and_under_kill_9_of_random_actors() {
    let dir = scratch("faults");
    let mut reference = None;
    for rigs in [1, 4] {
        let mut cmd = temper();
        cmd.arg("run")
            .arg(experiment(&dir, rigs))
            .arg("--out")
            .arg(dir.join(format!("r{rigs}")));
        let (status, stdout, stderr) = run(cmd, LIMIT);
        assert!(status.success(), "{stdout}\n{stderr}");
        let out = outputs(&dir.join(format!("r{rigs}")));
        match &reference {
            None => reference = Some(out),
            Some(r) => assert!(*r == out, "4 rigs give other results than 1"),
        }
    }
    let reference = reference.unwrap();

    // The fault run: kill -9 a random actor of the run every 150–400 ms while trials flow.
    let out = dir.join("faulty");
    let log = dir.join("faulty.log");
    let mut cmd = temper();
    cmd.arg("run")
        .arg(experiment(&dir, 2))
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap());
    let mut orch = Guard::spawn(cmd);
    let domain = orchestrator_domain(orch.pid());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut killed = Vec::new();
    // Faults during trials: the injector starts once the first trial is journaled (before,
    // the rigs are in their self-tests).
    let start = Instant::now();
    while !std::fs::read_to_string(out.join("journal.jsonl"))
        .is_ok_and(|j| j.contains("\"event\":\"trial\""))
    {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no trial started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // Trials journaled so far: each kill waits for a new one, so it lands while trials flow
    // (on a loaded machine a rig's self-test after a restart can outlast several sleeps, and
    // a kill then would abort nothing).
    let trials = || {
        std::fs::read_to_string(out.join("journal.jsonl"))
            .map_or(0, |j| j.matches("\"event\":\"trial\"").count())
    };
    let mut seen = 0;
    let start = Instant::now();
    while killed.len() < 8 && start.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(rng.random_range(150..400)));
        let now = trials();
        if now == seen {
            continue;
        }
        seen = now;
        let kind = KINDS[rng.random_range(0..KINDS.len())];
        let victim = processes_with_arg(&domain)
            .into_iter()
            .find(|(_, argv)| argv.iter().any(|a| a == kind));
        if let Some((pid, _)) = victim {
            // SAFETY: kill() of a process of our own test run.
            unsafe { libc::kill(pid as i32, libc::SIGKILL) };
            killed.push(kind);
        }
    }
    let status = orch.wait_for(LIMIT);
    assert!(
        status.success(),
        "the fault run failed after killing {killed:?}"
    );
    assert!(killed.len() >= 4, "the injector killed {killed:?}");
    let events = journal(&out);
    let count = |e: &str| events.iter().filter(|x| x["event"] == e).count();
    assert!(count("run-aborted") >= 1, "aborted attempts are journaled");
    assert!(count("rig-restarted") >= 1, "rig restarts are journaled");
    assert!(
        outputs(&out) == reference,
        "the fault run's results differ (killed {killed:?})"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("## Faults and restarts") && report.contains("rig restart(s)"),
        "the report counts the restarts"
    );
    assert!(processes_with_arg(&domain).is_empty());
    assert_eq!(shm_left(&domain), Vec::<String>::new());
}

#[test]
fn a_rig_past_its_restart_budget_is_quarantined_and_the_experiment_finishes_on_the_others() {
    let dir = scratch("quarantine");
    let exp = experiment(&dir, 2);
    let text = std::fs::read_to_string(&exp)
        .unwrap()
        .replace("max_restarts = 50", "max_restarts = 0");
    std::fs::write(&exp, text).unwrap();
    let mut cmd = temper();
    cmd.arg("run").arg(&exp).arg("--out").arg(dir.join("ref"));
    let (status, stdout, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "{stdout}\n{stderr}");

    let out = dir.join("q");
    let (mut orch, domain, _) = start_run_until(&exp, &out, "learner", std::process::Stdio::null());
    let sim = processes_with_arg(&domain)
        .into_iter()
        .find(|(_, a)| a.iter().any(|x| x == "simulator") && a.iter().any(|x| x == "rig1"))
        .expect("rig1's simulator")
        .0;
    // SAFETY: kill() of a process of our own test run.
    unsafe { libc::kill(sim as i32, libc::SIGKILL) };
    let status = orch.wait_for(LIMIT);
    assert!(status.success(), "the experiment goes on without rig1");
    let events = journal(&out);
    assert!(
        events
            .iter()
            .any(|e| e["event"] == "rig-quarantined" && e["rig"] == "rig1"),
        "rig1 quarantined"
    );
    let quarantined_at = events
        .iter()
        .position(|e| e["event"] == "rig-quarantined")
        .unwrap();
    assert!(
        events[quarantined_at..]
            .iter()
            .filter(|e| e["event"] == "run-started")
            .all(|e| e["rig"] == "rig0"),
        "no run goes to a quarantined rig"
    );
    assert!(outputs(&out) == outputs(&dir.join("ref")));
    assert!(processes_with_arg(&domain).is_empty());
}
