//! A lab of several hosts, simulated on this machine with namespaces (tests/common/hosts.rs):
//! the orchestrator on one host, `temper agent`s on others, each agent host with its own
//! network stack, `/tmp` and `/dev/shm`. The same experiment gives the bytes it gives on one
//! host; a refused agent is told why, by name.

mod common;

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use common::cyton::Cyton;
use common::hosts::{Lab, SUBNET};
use common::*;

const LIMIT: Duration = Duration::from_secs(600);

/// A short S0 + S1 experiment on four sim rigs; with `cluster`, the rigs go to any host
/// labelled `sim` and the orchestrator listens on the lab's network.
fn experiment(dir: &Path, name: &str, cluster: bool) -> PathBuf {
    sized(dir, name, cluster, 2, 12)
}

/// The experiment with `seeds` seeds of each setting and `episodes` S1 episodes.
fn sized(dir: &Path, name: &str, cluster: bool, seeds: u32, episodes: u32) -> PathBuf {
    let mut text = format!(
        "name = \"{name}\"\nkind = [\"graspability\", \"coin\"]\nseed = 21\n\n\
         [graspability]\nobjects = [\"cube\", \"ball\"]\nseeds = {seeds}\nresolution = [160, 120]\n\n\
         [[graspability.methods]]\nmethod = \"M3\"\n\n\
         [coin]\nepsilon = [0.3]\nseeds = {seeds}\nepisodes = {episodes}\ngreedy_episodes = 2\n\n\
         [leases]\nquantum_trials = 4\n"
    );
    if cluster {
        text.push_str(&format!(
            "\n[cluster]\nlisten = [\"tcp/{SUBNET}.1:7447\"]\nplain_tcp = true\nhosts_s = 120.0\n"
        ));
    }
    for r in 0..4 {
        text.push_str(&format!("\n[[rigs]]\nid = \"rig{r}\"\nkind = \"sim\"\n"));
        if cluster {
            text.push_str("labels = [\"sim\"]\n");
        }
    }
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs `exp` on this host alone into `out`; returns its outputs.
fn on_one_host(exp: &Path, out: &Path) -> (Vec<u8>, Vec<u8>, Vec<u8>) {
    let mut cmd = temper();
    cmd.arg("run").arg(exp).arg("--out").arg(out);
    let (status, stdout, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "{stdout}\n{stderr}");
    outputs(out)
}

fn outputs(dir: &Path) -> (Vec<u8>, Vec<u8>, Vec<u8>) {
    let read = |f: &str| std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
    (
        read("summary.csv"),
        read("trials.csv"),
        read("coin_summary.csv"),
    )
}

/// `temper run EXP --out OUT` on the lab's orchestrator host O.
fn run_on_o(lab: &Lab, exp: &Path, out: &Path) -> std::process::Command {
    let mut cmd = lab.temper_on("O");
    cmd.arg("run").arg(exp).arg("--out").arg(out);
    cmd
}

/// `temper agent` for `host`, isolated as a machine of its own.
fn agent(lab: &Lab, host: &str, extra: &[&str]) -> std::process::Command {
    let mut cmd = lab.temper_isolated_on(host, None);
    cmd.args(["agent", "--connect", &format!("tcp/{SUBNET}.1:7447")])
        .args(["--name", host, "--labels", "sim"])
        .args(extra);
    cmd
}

#[test]
fn three_hosts_give_the_bytes_of_one_and_records_from_both_agents() {
    let Some(mut lab) = Lab::new(&["O", "A", "B"]) else {
        return;
    };
    let dir = scratch("hosts");
    let reference = on_one_host(&experiment(&dir, "one-host", false), &dir.join("one"));

    let logs: Vec<PathBuf> = ["A", "B"]
        .iter()
        .map(|h| dir.join(format!("agent-{h}.log")))
        .collect();
    for (host, log) in ["A", "B"].iter().zip(&logs) {
        let log = std::fs::File::create(log).unwrap();
        lab.spawn(agent(&lab, host, &[]), Stdio::from(log));
    }
    let out = dir.join("lab");
    let cmd = run_on_o(&lab, &experiment(&dir, "lab", true), &out);
    let (status, stdout, stderr) = run(cmd, LIMIT);
    let agent_logs: String = logs
        .iter()
        .map(|l| std::fs::read_to_string(l).unwrap_or_default())
        .collect();
    assert!(
        status.success(),
        "{stdout}\n{stderr}\nagents:\n{agent_logs}"
    );
    assert!(
        outputs(&out) == reference,
        "three hosts give other results than one"
    );
    let events = journal(&out);
    let trials_on = |host: &str| {
        let rigs: std::collections::BTreeSet<&str> = events
            .iter()
            .filter(|e| e["event"] == "lease-granted" && e["host"] == host)
            .filter_map(|e| e["rig"].as_str())
            .collect();
        events
            .iter()
            .filter(|e| e["event"] == "trial" || e["event"] == "episode")
            .filter(|e| e["rig"].as_str().is_some_and(|r| rigs.contains(r)))
            .count()
    };
    assert!(
        trials_on("A") > 0 && trials_on("B") > 0,
        "records not from both agents"
    );
    let joined: Vec<&str> = events
        .iter()
        .filter(|e| e["event"] == "host-joined")
        .filter_map(|e| e["host"].as_str())
        .collect();
    assert!(joined.contains(&"A") && joined.contains(&"B"), "{joined:?}");
    drop(lab);
}

#[test]
fn runs_move_between_hosts_with_a_lease_quantum_and_give_the_same_bytes() {
    let Some(mut lab) = Lab::new(&["O", "A", "B"]) else {
        return;
    };
    let dir = scratch("hosts-move");
    // Three runs on two rigs, one on each host, taking turns four episodes at a time: the
    // least-served waiting run takes the next free rig, whichever host it is on.
    let write = |name: &str, cluster: bool| {
        let mut text = format!(
            "name = \"{name}\"\nkind = \"coin\"\nseed = 5\n\n[coin]\nepsilon = [0.3]\n\
             seeds = 3\nepisodes = 40\ngreedy_episodes = 2\n\n[leases]\nquantum_trials = 4\n"
        );
        if cluster {
            text.push_str(&format!(
                "\n[cluster]\nlisten = [\"tcp/{SUBNET}.1:7447\"]\nplain_tcp = true\n"
            ));
        }
        for (r, host) in ["A", "B"].iter().enumerate() {
            text.push_str(&format!("\n[[rigs]]\nid = \"rig{r}\"\nkind = \"sim\"\n"));
            if cluster {
                text.push_str(&format!("host = \"{host}\"\n"));
            }
        }
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        path
    };
    let mut cmd = temper();
    cmd.arg("run")
        .arg(write("one", false))
        .arg("--out")
        .arg(dir.join("one"));
    let (status, stdout, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "{stdout}\n{stderr}");
    for host in ["A", "B"] {
        lab.spawn(agent(&lab, host, &[]), Stdio::null());
    }
    let out = dir.join("lab");
    let cmd = run_on_o(&lab, &write("lab", true), &out);
    let (status, stdout, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "{stdout}\n{stderr}");
    let read = |d: &Path| std::fs::read(d.join("coin_summary.csv")).unwrap();
    assert!(
        read(&dir.join("one")) == read(&out),
        "coin_summary.csv differs"
    );
    let mut by_run: std::collections::BTreeMap<String, std::collections::BTreeSet<String>> =
        Default::default();
    for e in journal(&out)
        .iter()
        .filter(|e| e["event"] == "lease-granted")
    {
        by_run
            .entry(e["run_id"].as_str().unwrap().to_string())
            .or_default()
            .insert(e["host"].as_str().unwrap_or_default().to_string());
    }
    assert!(
        by_run.values().any(|h| h.len() == 2),
        "no run moved between hosts: {by_run:?}"
    );
}

/// `[record]` with a rig on agent host A: the rig's recorder runs on A, next to the rig's
/// other actors, and keeps each run's recording in A's work folder (`--work-dir`), outside
/// the adoption's run folder; each file reads back, with every sample its publishers sent.
/// The orchestrator journals where each one is, `temper status` shows each rig's recordings
/// there with their size, and `report.md` names each file by host and path.
#[test]
fn a_rig_on_an_agent_is_recorded_on_its_host_and_the_orchestrator_knows_where() {
    let Some(mut lab) = Lab::new(&["O", "A"]) else {
        return;
    };
    let dir = scratch("hosts-record");
    let share = dir.join("share");
    std::fs::create_dir_all(&share).unwrap();
    let exp = dir.join("lab.toml");
    std::fs::write(
        &exp,
        format!(
            "name = \"lab\"\nkind = \"coin\"\nseed = 4\n[coin]\nepsilon = [0.3]\nseeds = 2\n\
             episodes = 8\ngreedy_episodes = 2\n[record]\n\
             [cluster]\nlisten = [\"tcp/{SUBNET}.1:7447\"]\nplain_tcp = true\nhosts_s = 120.0\n\
             [[rigs]]\nid = \"rig0\"\nkind = \"sim\"\nhost = \"A\"\n"
        ),
    )
    .unwrap();
    let mut cmd = lab.temper_isolated_on("A", Some(&share));
    cmd.args(["agent", "--connect", &format!("tcp/{SUBNET}.1:7447")])
        .args(["--name", "A", "--work-dir", "/srv/work"]);
    let a_log = dir.join("agent-A.log");
    lab.spawn(cmd, Stdio::from(std::fs::File::create(&a_log).unwrap()));
    let out = dir.join("lab");
    let (status, stdout, stderr) = run(run_on_o(&lab, &exp, &out), LIMIT);
    let agent_log = std::fs::read_to_string(&a_log).unwrap_or_default();
    assert!(status.success(), "{stdout}\n{stderr}\nagent:\n{agent_log}");
    // Not on the orchestrator's host.
    assert!(!out.join("recordings").exists());
    let events = journal(&out);
    let runs: std::collections::BTreeSet<&str> = events
        .iter()
        .filter(|e| e["event"] == "run-finished")
        .filter_map(|e| e["run_id"].as_str())
        .collect();
    assert_eq!(runs.len(), 2, "{runs:?}");
    let kept = Path::new("/srv/work/recordings/lab/rig0");
    for run_id in &runs {
        let file = kept.join(format!("{run_id}.mcap"));
        let told = events
            .iter()
            .rfind(|e| e["event"] == "recorded" && e["run_id"] == *run_id)
            .unwrap_or_else(|| panic!("no recorded event of {run_id}"));
        assert_eq!(told["host"], "A");
        assert_eq!(told["rig"], "rig0");
        assert_eq!(told["file"], file.display().to_string());
        assert_eq!(told["lost"], 0);
        assert!(told["bytes"].as_u64().unwrap() > 0, "{told}");
        // The file, as A's PC sees it at /srv.
        let on_a = share.join(file.strip_prefix("/srv").unwrap());
        let rec = temper_recording::read(&on_a).unwrap_or_else(|e| panic!("{on_a:?}: {e}"));
        let counts = &rec.metadata["temper.recorder"];
        assert!(
            counts
                .iter()
                .all(|(k, v)| !k.starts_with("lost.") || v == "0"),
            "{counts:?}"
        );
        let commands = rec
            .messages
            .iter()
            .filter(|m| m.topic == "raw/gripper/command")
            .count();
        assert!(commands > 0);
        assert_eq!(counts["recorded.gripper/command"], commands.to_string());
    }
    let mut cmd = temper();
    cmd.arg("status").arg(&out);
    let (status, text, stderr) = run(cmd, Duration::from_secs(60));
    assert!(status.success(), "{stderr}");
    assert!(
        text.contains("recording rig0: 2 run(s), ")
            && text.contains(" MiB, 0 lost, on host A in /srv/work/recordings/lab/rig0\n"),
        "{text}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for run_id in &runs {
        assert!(
            report.contains(&format!("`A:{}/{run_id}.mcap`", kept.display())),
            "{report}"
        );
    }
    drop(lab);
}

#[test]
fn agents_of_another_protocol_version_or_lab_are_refused_naming_both() {
    let Some(mut lab) = Lab::new(&["O", "A"]) else {
        return;
    };
    let dir = scratch("hosts-refused");
    // The orchestrator waits for a host that can take its rig; the agent of another build
    // registers meanwhile and is refused.
    let out = dir.join("lab");
    let exp = experiment(&dir, "refusal", true);
    let text = std::fs::read_to_string(&exp)
        .unwrap()
        .replace("hosts_s = 120.0", "hosts_s = 8.0");
    std::fs::write(&exp, text).unwrap();
    let orch = run_on_o(&lab, &exp, &out);
    let ours = temper_protocol::PROTOCOL_VERSION;
    let theirs = (ours + 1).to_string();
    let orch_log = dir.join("orch.log");
    let o = lab.spawn(orch, Stdio::from(std::fs::File::create(&orch_log).unwrap()));
    let (status, stdout, stderr) = run(
        agent(&lab, "A", &["--as-protocol-version", &theirs]),
        Duration::from_secs(60),
    );
    assert_eq!(status.code(), Some(2), "{stdout}\n{stderr}");
    assert!(
        stderr.contains(&format!(
            "protocol version {theirs}, the orchestrator {ours}"
        )),
        "{stderr}"
    );
    // An agent of another lab is told so, rather than left waiting in silence.
    let (status, stdout, stderr) = run(
        agent(&lab, "A", &["--lab", "lab-2"]),
        Duration::from_secs(60),
    );
    assert_eq!(status.code(), Some(2), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("asked for lab `lab-2`; this orchestrator serves lab `temper`"),
        "{stderr}"
    );
    // No host can take the rigs: the start fails naming them, and nothing was started.
    let status = lab.proc(o).wait_for(Duration::from_secs(60));
    let log = std::fs::read_to_string(&orch_log).unwrap();
    assert!(!status.success(), "{log}");
    assert!(
        log.contains("rig rig0 needs a host with labels [sim]"),
        "{log}"
    );
    let refused: Vec<String> = journal(&out)
        .iter()
        .filter(|e| e["event"] == "host-refused")
        .map(|e| e["reason"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(refused.len(), 2, "{refused:?}");
    assert!(
        refused[0].contains(&format!("version {theirs}")),
        "{refused:?}"
    );
    assert!(refused[1].contains("lab `lab-2`"), "{refused:?}");
    assert!(
        !journal(&out).iter().any(|e| e["event"] == "run-started"),
        "a run started"
    );
}

/// The pid of host `host`'s `temper agent`.
fn agent_pid(lab: &Lab, host: &str) -> Option<u32> {
    processes_with_arg("agent")
        .into_iter()
        .find(|(pid, a)| {
            // Not `ip netns exec …` or `unshare …` that started it: the temper process itself,
            // and this lab's (tests of other labs run agents of the same names meanwhile).
            a.first().is_some_and(|exe| exe.ends_with("/temper"))
                && a.get(1).is_some_and(|x| x == "agent")
                && a.windows(2).any(|w| w[0] == "--name" && w[1] == host)
                && lab.runs_on(*pid, host)
        })
        .map(|(pid, _)| pid)
}

/// The learner processes an agent runs for its first orchestrator (in its domain).
fn learners_of(agent: u32) -> usize {
    processes_with_arg(&format!("temper_{agent}_a1_"))
        .iter()
        .filter(|(_, a)| a.iter().any(|x| x == "learner"))
        .count()
}

/// Waits until `f` holds, up to `limit`; returns how long it took.
fn until(limit: Duration, what: &str, mut f: impl FnMut() -> bool) -> Duration {
    let start = Instant::now();
    while !f() {
        assert!(
            start.elapsed() < limit,
            "{what} did not happen within {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    start.elapsed()
}

/// Checks the journal's fencing: a rig is granted only while free, and after `host` was lost
/// no record of a rig of that host is journaled until that rig is granted again.
fn assert_fenced(events: &[serde_json::Value], host: &str) {
    let mut holder: std::collections::HashMap<String, String> = Default::default();
    let mut rig_host: std::collections::HashMap<String, String> = Default::default();
    let mut stale: std::collections::HashSet<String> = Default::default();
    for (i, e) in events.iter().enumerate() {
        let rig = e["rig"].as_str().unwrap_or_default().to_string();
        match e["event"].as_str().unwrap() {
            "lease-granted" => {
                assert!(
                    !holder.contains_key(&rig),
                    "event {i}: {rig} granted twice: {e}"
                );
                holder.insert(rig.clone(), e["run_id"].as_str().unwrap().to_string());
                rig_host.insert(rig.clone(), e["host"].as_str().unwrap_or_default().into());
                stale.remove(&rig);
            }
            "lease-ended" | "lease-revoked" => {
                holder.remove(&rig);
            }
            "host-lost" if e["host"] == host => {
                stale.extend(
                    rig_host
                        .iter()
                        .filter(|(_, h)| *h == host)
                        .map(|(r, _)| r.clone()),
                );
            }
            "trial" | "episode" => {
                assert!(
                    !stale.contains(&rig),
                    "event {i}: a record of {rig} after host {host} was lost: {e}"
                );
            }
            _ => {}
        }
    }
}

/// After `host` rejoined, a rig of it passed a self-test before the host's next lease.
fn assert_self_tested_on_rejoin(events: &[serde_json::Value], host: &str) {
    let back = events
        .iter()
        .position(|e| e["event"] == "host-joined" && e["host"] == host && e["rejoined"] == true)
        .unwrap_or_else(|| panic!("{host} did not rejoin"));
    let next_lease = events[back..]
        .iter()
        .position(|e| e["event"] == "lease-granted" && e["host"] == host)
        .map(|i| back + i)
        .unwrap_or_else(|| panic!("{host} got no lease after it rejoined"));
    assert!(
        events[back..next_lease]
            .iter()
            .any(|e| e["event"] == "self-test" && e["passed"] == true),
        "{host}'s rig was leased before its self-test"
    );
}

#[test]
fn a_host_killed_mid_experiment_is_aborted_never_failed_and_self_tests_when_back() {
    let Some(mut lab) = Lab::new(&["O", "A", "B"]) else {
        return;
    };
    let dir = scratch("hosts-kill");
    let reference = on_one_host(&sized(&dir, "one-host", false, 4, 40), &dir.join("one"));

    lab.spawn(agent(&lab, "A", &[]), Stdio::null());
    let b = lab.spawn(agent(&lab, "B", &[]), Stdio::null());
    let out = dir.join("lab");
    let log = dir.join("orch.log");
    let cmd = run_on_o(&lab, &sized(&dir, "lab", true, 4, 40), &out);
    let o = lab.spawn(cmd, Stdio::from(std::fs::File::create(&log).unwrap()));
    // Once B's learners have journaled records, kill -9 B's agent and everything it runs.
    until(LIMIT, "a record from host B", || {
        std::fs::read_to_string(out.join("journal.jsonl")).is_ok_and(|j| {
            j.contains("\"host\":\"B\"") && j.matches("\"event\":\"trial\"").count() > 10
        })
    });
    lab.proc(b).signal_group(libc::SIGKILL);
    let _ = lab.proc(b).child.wait();
    until(Duration::from_secs(30), "the orchestrator losing B", || {
        std::fs::read_to_string(out.join("journal.jsonl"))
            .is_ok_and(|j| j.contains("\"host-lost\""))
    });
    // B comes back.
    lab.spawn(agent(&lab, "B", &[]), Stdio::null());
    let status = lab.proc(o).wait_for(LIMIT);
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(status.success(), "{text}");
    assert!(
        outputs(&out) == reference,
        "a host killed mid-experiment changed the results"
    );
    let events = journal(&out);
    let aborted: Vec<&serde_json::Value> = events
        .iter()
        .filter(|e| e["event"] == "run-aborted")
        .collect();
    assert!(
        !aborted.is_empty() && aborted.iter().all(|e| e["reason"] == "host B was lost"),
        "{aborted:?}"
    );
    assert!(
        !events.iter().any(|e| e["event"] == "actor-failed"),
        "a host fault counted as a failure"
    );
    assert_self_tested_on_rejoin(&events, "B");
    assert_fenced(&events, "B");
}

#[test]
fn a_partitioned_host_stops_its_learners_and_its_records_are_fenced() {
    let Some(mut lab) = Lab::new(&["O", "A", "B"]) else {
        return;
    };
    let dir = scratch("hosts-partition");
    let reference = on_one_host(&sized(&dir, "one-host", false, 4, 40), &dir.join("one"));

    lab.spawn(agent(&lab, "A", &[]), Stdio::null());
    // B's agent says on stdout when it has stopped what it ran for a lost orchestrator.
    let b_says = dir.join("agent-B.out");
    let mut cmd = agent(&lab, "B", &[]);
    cmd.stdout(std::fs::File::create(&b_says).unwrap());
    lab.spawn_keeping_stdout(cmd, Stdio::null());
    let out = dir.join("lab");
    let log = dir.join("orch.log");
    let cmd = run_on_o(&lab, &sized(&dir, "lab", true, 4, 40), &out);
    let o = lab.spawn(cmd, Stdio::from(std::fs::File::create(&log).unwrap()));
    until(Duration::from_secs(60), "B's agent", || {
        agent_pid(&lab, "B").is_some()
    });
    let b = agent_pid(&lab, "B").unwrap();
    let journal_text = || std::fs::read_to_string(out.join("journal.jsonl")).unwrap_or_default();
    // Cut B off while a run's learner drives one of its rigs.
    until(
        Duration::from_secs(120),
        "a run's learner on host B",
        || journal_text().contains("\"host\":\"B\"") && learners_of(b) > 0,
    );
    lab.partition("B");
    let cut = Instant::now();
    until(
        Duration::from_secs(30),
        "B's agent stopping what it ran",
        || std::fs::read_to_string(&b_says).is_ok_and(|t| t.contains("its processes are stopped")),
    );
    let stopped = cut.elapsed();
    assert_eq!(
        learners_of(b),
        0,
        "B says it stopped, but a learner of B runs"
    );
    until(Duration::from_secs(30), "the orchestrator losing B", || {
        journal_text().contains("\"host-lost\"")
    });
    let lost = cut.elapsed();
    // A run that was on B goes on elsewhere: its next lease, after B was lost.
    until(Duration::from_secs(60), "a run of B's leased again", || {
        let j = journal_text();
        let Some(at) = j.find("\"host-lost\"") else {
            return false;
        };
        let events: Vec<serde_json::Value> = j[at..]
            .lines()
            .filter_map(|l| serde_json::from_str(l).ok())
            .collect();
        let moved: Vec<&str> = events
            .iter()
            .filter(|e| e["event"] == "run-aborted")
            .filter_map(|e| e["run_id"].as_str())
            .collect();
        events.iter().any(|e| {
            e["event"] == "lease-granted" && moved.contains(&e["run_id"].as_str().unwrap_or(""))
        })
    });
    let elsewhere = cut.elapsed();
    // Fencing, in order: by the time the run has a new lease, B's learners are gone.
    assert_eq!(
        learners_of(b),
        0,
        "a learner of B still runs beside its run's new lease"
    );
    eprintln!(
        "partition of B: its learners stopped {:.2} s after the cut, the orchestrator lost B \
         {:.2} s after it, and B's runs had new leases {:.2} s after it",
        stopped.as_secs_f64(),
        lost.as_secs_f64(),
        elsewhere.as_secs_f64()
    );
    std::thread::sleep(Duration::from_secs(2));
    lab.heal("B");
    let status = lab.proc(o).wait_for(LIMIT);
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(status.success(), "{text}");
    assert!(
        outputs(&out) == reference,
        "a partition changed the results"
    );
    let events = journal(&out);
    assert_fenced(&events, "B");
    assert!(
        events
            .iter()
            .any(|e| e["event"] == "host-joined" && e["host"] == "B" && e["rejoined"] == true),
        "B did not rejoin after the partition healed"
    );
}

/// Files of temper domains in `host`'s `/dev/shm` (iceoryx2's persistent `global_mgmt` aside),
/// read in the mount namespace of the host's agent `agent`.
fn shm_on(agent: u32) -> Vec<String> {
    let out = std::process::Command::new("nsenter")
        .args(["--target", &agent.to_string(), "--mount", "ls", "/dev/shm"])
        .output()
        .expect("nsenter");
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|f| f.starts_with("temper_") && !f.ends_with("global_mgmt"))
        .map(str::to_string)
        .collect()
}

#[test]
fn an_orchestrator_killed_with_its_agents_up_resumes_and_readopts_them() {
    let Some(mut lab) = Lab::new(&["O", "A", "B"]) else {
        return;
    };
    let dir = scratch("hosts-resume");
    let reference = on_one_host(&sized(&dir, "one-host", false, 4, 40), &dir.join("one"));

    lab.spawn(agent(&lab, "A", &[]), Stdio::null());
    lab.spawn(agent(&lab, "B", &[]), Stdio::null());
    let out = dir.join("lab");
    let cmd = run_on_o(&lab, &sized(&dir, "lab", true, 4, 40), &out);
    let o = lab.spawn(cmd, Stdio::null());
    until(LIMIT, "records from both hosts", || {
        std::fs::read_to_string(out.join("journal.jsonl")).is_ok_and(|j| {
            j.contains("\"host\":\"A\"")
                && j.contains("\"host\":\"B\"")
                && j.matches("\"event\":\"trial\"").count() > 20
        })
    });
    let first = lab.proc(o).pid();
    lab.proc(o).signal(libc::SIGKILL);
    let _ = lab.proc(o).child.wait();
    // Each agent stops what it ran once the orchestrator is gone.
    let agents = [agent_pid(&lab, "A").unwrap(), agent_pid(&lab, "B").unwrap()];
    until(
        Duration::from_secs(30),
        "the agents stopping their learners",
        || agents.iter().all(|&a| learners_of(a) == 0),
    );
    let mut cmd = lab.temper_on("O");
    cmd.arg("run").arg("--resume").arg(&out);
    let (status, stdout, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "{stdout}\n{stderr}");
    assert!(
        outputs(&out) == reference,
        "the resumed lab gives other results"
    );
    let events = journal(&out);
    let resumed = events
        .iter()
        .position(|e| e["event"] == "experiment-resumed")
        .expect("resumed");
    for host in ["A", "B"] {
        assert!(
            events[resumed..]
                .iter()
                .any(|e| e["event"] == "host-joined" && e["host"] == host),
            "host {host} was not re-adopted"
        );
    }
    // Nothing left: the agents stopped their processes when the resumed run ended, and the
    // killed orchestrator's domain was cleaned by the resume.
    until(
        Duration::from_secs(30),
        "the agents' shared memory gone",
        || agents.iter().all(|&a| shm_on(a).is_empty()),
    );
    let killed = orchestrator_domain(first);
    assert!(shm_left(&killed).is_empty(), "{:?}", shm_left(&killed));
}

#[test]
fn an_experiment_whose_every_host_is_lost_for_good_fails_naming_them_and_reports() {
    let Some(mut lab) = Lab::new(&["O", "A"]) else {
        return;
    };
    let dir = scratch("hosts-stranded");
    let exp = dir.join("stranded.toml");
    std::fs::write(
        &exp,
        format!(
            "name = \"stranded\"\nkind = \"coin\"\nseed = 5\n\n[coin]\nepsilon = [0.3]\nseeds = 1\n\
             episodes = 5000\ngreedy_episodes = 2\n\n[cluster]\nlisten = [\"tcp/{SUBNET}.1:7447\"]\n\
             plain_tcp = true\nhosts_s = 3.0\n\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\nhost = \"A\"\n"
        ),
    )
    .unwrap();
    let a = lab.spawn(agent(&lab, "A", &[]), Stdio::null());
    let out = dir.join("lab");
    let log = dir.join("orch.log");
    let cmd = run_on_o(&lab, &exp, &out);
    let o = lab.spawn(cmd, Stdio::from(std::fs::File::create(&log).unwrap()));
    until(LIMIT, "an episode from host A", || {
        std::fs::read_to_string(out.join("journal.jsonl"))
            .is_ok_and(|j| j.contains("\"event\":\"episode\""))
    });
    lab.proc(a).signal_group(libc::SIGKILL);
    let _ = lab.proc(a).child.wait();
    let status = lab.proc(o).wait_for(Duration::from_secs(60));
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(!status.success(), "{text}");
    assert!(
        text.contains("every rig's host is lost (A) and none came back within hosts_s = 3 s"),
        "{text}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("- host A lost"), "{report}");
    let domain = orchestrator_domain(lab.proc(o).pid());
    assert!(shm_left(&domain).is_empty(), "{:?}", shm_left(&domain));
}

#[test]
fn a_lab_with_credentials_admits_its_agents_and_refuses_one_without_them_by_name() {
    let Some(mut lab) = Lab::new(&["O", "A", "B"]) else {
        return;
    };
    let dir = scratch("hosts-credentials");
    let share = dir.join("share");
    std::fs::create_dir_all(&share).unwrap();
    std::fs::write(share.join("lab.credentials"), "lab:s3cret\n").unwrap();
    std::fs::write(share.join("stolen.credentials"), "lab:guess\n").unwrap();
    // Beyond loopback with credentials, and no plain_tcp: only the lab's agents get in.
    let exp = dir.join("cred.toml");
    std::fs::write(
        &exp,
        format!(
            "name = \"cred\"\nkind = \"coin\"\nseed = 5\n\n[coin]\nepsilon = [0.3]\nseeds = 1\n\
             episodes = 12\ngreedy_episodes = 2\n\n[cluster]\nlisten = [\"tcp/{SUBNET}.1:7447\"]\n\
             credentials = \"{}\"\nhosts_s = 60.0\n\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\nhost = \"A\"\n",
            share.join("lab.credentials").display()
        ),
    )
    .unwrap();
    let out = dir.join("lab");
    let log = dir.join("orch.log");
    let o = lab.spawn(
        run_on_o(&lab, &exp, &out),
        Stdio::from(std::fs::File::create(&log).unwrap()),
    );
    let on = |host: &str, file: &str| {
        let mut cmd = lab.temper_isolated_on(host, Some(&share));
        cmd.args(["agent", "--connect", &format!("tcp/{SUBNET}.1:7447")])
            .args(["--name", host, "--credentials", &format!("/srv/{file}")]);
        cmd
    };
    let (status, stdout, stderr) = run(on("B", "stolen.credentials"), Duration::from_secs(60));
    assert_eq!(status.code(), Some(2), "{stdout}\n{stderr}");
    assert!(
        stderr
            .contains("the orchestrator refused host `B`: it does not have the lab's credentials"),
        "{stderr}"
    );
    // An agent with no credentials at all is refused the same way.
    let mut bare = lab.temper_isolated_on("B", None);
    bare.args([
        "agent",
        "--connect",
        &format!("tcp/{SUBNET}.1:7447"),
        "--name",
        "B",
    ]);
    let (status, stdout, stderr) = run(bare, Duration::from_secs(60));
    assert_eq!(status.code(), Some(2), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("does not have the lab's credentials"),
        "{stderr}"
    );
    lab.spawn(on("A", "lab.credentials"), Stdio::null());
    let status = lab.proc(o).wait_for(LIMIT);
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(status.success(), "{text}");
    let events = journal(&out);
    let refused: Vec<&str> = events
        .iter()
        .filter(|e| e["event"] == "host-refused")
        .filter_map(|e| e["reason"].as_str())
        .collect();
    for reason in ["Invalid password", "Expected extension"] {
        assert!(
            refused
                .iter()
                .any(|r| r.contains("does not have the lab's credentials") && r.contains(reason)),
            "{reason} not journaled: {refused:?}"
        );
    }
    assert!(
        events
            .iter()
            .any(|e| e["event"] == "host-joined" && e["host"] == "A"),
        "A was not admitted"
    );
    assert!(
        !events
            .iter()
            .any(|e| e["event"] == "host-joined" && e["host"] == "B"),
        "B got in without the lab's credentials"
    );
}

/// A real S0 rig (the emulated Cyton on two ports, a recorded frame as its camera) wired to
/// agent host A, placed with `host = "A"`: its presenter, drivers, camera and learners all run
/// on A, with the same bytes as on one host. A partition of A mid-run leaves the rig safe
/// (every servo's torque off, the gripper open: read back over its port while A is cut off);
/// once healed, A tests the rig again and the experiment ends with the bytes of one host, and
/// no record of a revoked lease journaled.
#[test]
fn a_real_rig_on_an_agent_runs_s0_there_and_is_left_safe_on_a_partition() {
    let Some(mut lab) = Lab::new(&["O", "A"]) else {
        return;
    };
    let dir = scratch("hosts-real-rig");
    // What A's PC holds: the recording of its camera and the list of its rigs, at /srv.
    let share = dir.join("share");
    let cyton = Cyton::start(&dir, "hostcyton", &share.join("recordings"));
    std::fs::write(share.join("rigs.toml"), "[[rigs]]\nid = \"cyton0\"\n").unwrap();
    let exp = |name: &str, cluster: bool| {
        let mut text = format!(
            "name = \"{name}\"\nkind = \"graspability\"\nseed = 3\n[graspability]\n\
             objects = [\"pin\"]\nseeds = 3\nresolution = [320, 240]\n\
             [[graspability.methods]]\nmethod = \"M4\"\ngamma = [100.0]\n"
        );
        if cluster {
            text.push_str(&format!(
                "[cluster]\nlisten = [\"tcp/{SUBNET}.1:7447\"]\nplain_tcp = true\nhosts_s = 120.0\n"
            ));
            text.push_str(&cyton.rig_table(Path::new("/srv/recordings"), "host = \"A\""));
        } else {
            text.push_str(&cyton.rig_table(&cyton.recordings, ""));
        }
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        path
    };
    let reference = {
        let out = dir.join("one");
        let mut cmd = temper();
        cmd.arg("run")
            .arg(exp("one-host", false))
            .arg("--out")
            .arg(&out);
        let (status, stdout, stderr) = run(cmd, LIMIT);
        assert!(status.success(), "{stdout}\n{stderr}");
        s0_outputs(&out)
    };

    let a_says = dir.join("agent-A.out");
    let mut cmd = lab.temper_isolated_on("A", Some(&share));
    cmd.args(["agent", "--connect", &format!("tcp/{SUBNET}.1:7447")])
        .args([
            "--name",
            "A",
            "--labels",
            "cyton",
            "--rigs",
            "/srv/rigs.toml",
        ])
        .stdout(std::fs::File::create(&a_says).unwrap());
    let a_log = dir.join("agent-A.log");
    lab.spawn_keeping_stdout(cmd, Stdio::from(std::fs::File::create(&a_log).unwrap()));
    let out = dir.join("lab");
    let log = dir.join("orch.log");
    let o = lab.spawn(
        run_on_o(&lab, &exp("lab", true), &out),
        Stdio::from(std::fs::File::create(&log).unwrap()),
    );
    until(Duration::from_secs(60), "A's agent", || {
        agent_pid(&lab, "A").is_some()
    });
    let a = agent_pid(&lab, "A").unwrap();
    let journal_text = || std::fs::read_to_string(out.join("journal.jsonl")).unwrap_or_default();
    until(LIMIT, "a trial of the rig on A", || {
        journal_text().contains("\"event\":\"trial\"") && learners_of(a) > 0
    });
    // Every process of the rig runs on A, none on the orchestrator's host. Seen over a few
    // looks: a run's learner exits at its lease's end, and the next one starts after.
    let wanted = [
        "presenter",
        "gripper-driver",
        "arm-driver",
        "camera",
        "learner",
    ];
    let mut kinds = std::collections::BTreeSet::new();
    until(
        Duration::from_secs(60),
        "each rig actor and a learner on A",
        || {
            for (pid, args) in processes_with_arg(&format!("temper_{a}_a1_")) {
                if args.get(1).is_some_and(|x| x == "actor") && lab.runs_on(pid, "A") {
                    kinds.insert(args[2].clone());
                }
            }
            wanted.iter().all(|k| kinds.contains(*k))
        },
    );
    let elsewhere: Vec<(u32, Vec<String>)> = processes_with_arg(&format!("temper_{a}_a1_"))
        .into_iter()
        .filter(|(pid, args)| args.get(1).is_some_and(|x| x == "actor") && !lab.runs_on(*pid, "A"))
        // Not one that exited meanwhile.
        .filter(|(pid, _)| Path::new(&format!("/proc/{pid}")).exists())
        .collect();
    assert!(
        elsewhere.is_empty(),
        "rig processes not on A: {elsewhere:?}"
    );

    lab.partition("A");
    until(
        Duration::from_secs(30),
        "A's agent stopping what it ran",
        || std::fs::read_to_string(&a_says).is_ok_and(|t| t.contains("its processes are stopped")),
    );
    cyton.assert_left_safe();
    until(Duration::from_secs(30), "the orchestrator losing A", || {
        journal_text().contains("\"host-lost\"")
    });
    lab.heal("A");
    let status = lab.proc(o).wait_for(LIMIT);
    let logs = format!(
        "{}\nagent:\n{}",
        std::fs::read_to_string(&log).unwrap(),
        std::fs::read_to_string(&a_log).unwrap_or_default()
    );
    assert!(status.success(), "{logs}");
    assert!(
        s0_outputs(&out) == reference,
        "the rig on A gives other results than on one host"
    );
    let events = journal(&out);
    assert_fenced(&events, "A");
    assert!(
        events
            .iter()
            .filter(|e| e["event"] == "lease-granted")
            .all(|e| e["host"] == "A"),
        "a lease of the rig not on A"
    );
    assert_self_tested_on_rejoin(&events, "A");
    drop(lab);
    cyton.robot.stop();
}

/// An S0 experiment's outputs.
fn s0_outputs(dir: &Path) -> (Vec<u8>, Vec<u8>) {
    let read = |f: &str| std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
    (read("summary.csv"), read("trials.csv"))
}

/// The benchmarks' stand-in agents (`--stand-in-record-ms`) serve a whole coin experiment, its
/// leases cycling on a quantum, without starting a single process: every run finishes with
/// its episodes journaled in order, each self-test passed, and the agents' rigs log their idle
/// time between leases.
#[test]
fn stand_in_agents_serve_an_experiment_and_start_no_process() {
    let Some(mut lab) = Lab::new(&["O", "A"]) else {
        return;
    };
    let dir = scratch("hosts-stand-in");
    let mut text = format!(
        "name = \"stand-in\"\nkind = \"coin\"\nseed = 5\n[coin]\nepsilon = [0.1]\nseeds = 6\n\
         episodes = 30\ngreedy_episodes = 0\n[leases]\nquantum_trials = 10\n\
         [cluster]\nlisten = [\"tcp/{SUBNET}.1:7447\"]\nplain_tcp = true\n"
    );
    for a in 0..2 {
        for r in 0..2 {
            text.push_str(&format!(
                "[[rigs]]\nid = \"s{a}r{r}\"\nkind = \"sim\"\nhost = \"s{a}\"\n"
            ));
        }
        let mut cmd = lab.temper_on("A");
        cmd.args(["agent", "--connect", &format!("tcp/{SUBNET}.1:7447")])
            .args(["--name", &format!("s{a}"), "--stand-in-record-ms", "2"])
            .arg("--work-dir")
            .arg(dir.join(format!("s{a}")));
        lab.spawn(cmd, Stdio::null());
    }
    let exp = dir.join("stand-in.toml");
    std::fs::write(&exp, text).unwrap();
    let out = dir.join("out");
    let (status, stdout, stderr) = run(run_on_o(&lab, &exp, &out), LIMIT);
    assert!(status.success(), "{stdout}\n{stderr}");
    // Both agents run in A's namespace.
    let agents: Vec<u32> = processes_with_arg("--stand-in-record-ms")
        .into_iter()
        .filter(|(pid, a)| a.get(1).is_some_and(|x| x == "agent") && lab.runs_on(*pid, "A"))
        .map(|(pid, _)| pid)
        .collect();
    assert_eq!(agents.len(), 2, "{agents:?}");
    for a in &agents {
        let children = processes_with_arg(&format!("temper_{a}_a1_"));
        assert!(children.is_empty(), "a stand-in agent started {children:?}");
    }
    let events = journal(&out);
    let count = |kind: &str| events.iter().filter(|e| e["event"] == kind).count();
    assert_eq!(count("run-finished"), 6);
    assert_eq!(count("episode"), 6 * 30);
    assert_eq!(count("self-test"), 4);
    assert!(count("lease-granted") >= 18, "each run takes three leases");
    for run in events.iter().filter(|e| e["event"] == "run-started") {
        let id = run["run_id"].as_str().unwrap();
        let episodes: Vec<u64> = events
            .iter()
            .filter(|e| e["event"] == "episode" && e["run_id"] == id)
            .map(|e| e["episode"].as_u64().unwrap())
            .collect();
        assert_eq!(episodes, (0..30).collect::<Vec<u64>>(), "run {id}");
    }
    let idle: usize = ["s0", "s1"]
        .iter()
        .map(|h| {
            std::fs::read_to_string(dir.join(h).join("stand-in.jsonl"))
                .unwrap_or_default()
                .lines()
                .count()
        })
        .sum();
    assert!(idle > 0, "no rig logged its idle time between leases");
}
