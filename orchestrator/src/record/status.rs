//! `temper status DIR`: what a running or finished experiment has done, from its journal and
//! its experiment file: runs done, in flight and queued; each rig's runs; failures and resumes.

use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;
use std::path::Path;

use crate::experiment::Experiment;
use crate::record::journal::{self, Event, JOURNAL_FILE};
use crate::record::runs;

/// The status text of the experiment in `dir`.
pub fn status(dir: &Path) -> anyhow::Result<String> {
    let exp = Experiment::load(&dir.join("experiment.toml"))?;
    let events = journal::read(&dir.join(JOURNAL_FILE))?;
    let mut out = describe(&exp, &events);
    out.push_str(&recordings(dir));
    out.push_str(&remote_recordings(&events));
    Ok(out)
}

/// One line per rig and agent host with recordings there, as the rig's recorder last told
/// (journaled `recorded` events): its runs recorded, their size and the samples lost.
fn remote_recordings(events: &[Event]) -> String {
    // (rig, host) → run → (file, bytes, lost), the latest of each run.
    type Runs<'a> = BTreeMap<&'a str, (&'a str, u64, u64)>;
    let mut files: BTreeMap<(&str, &str), Runs> = BTreeMap::new();
    for e in events {
        if let Event::Recorded {
            rig,
            run_id,
            host: Some(host),
            file,
            bytes,
            lost,
            ..
        } = e
        {
            files
                .entry((rig, host))
                .or_default()
                .insert(run_id, (file, *bytes, *lost));
        }
    }
    let mut out = String::new();
    for ((rig, host), runs) in files {
        let bytes: u64 = runs.values().map(|r| r.1).sum();
        let lost: u64 = runs.values().map(|r| r.2).sum();
        let folder = runs
            .values()
            .next()
            .and_then(|r| Path::new(r.0).parent())
            .map_or(String::new(), |p| p.display().to_string());
        let _ = writeln!(
            out,
            "recording {rig}: {} run(s), {:.1} MiB, {lost} lost, on host {host} in {folder}",
            runs.len(),
            bytes as f64 / (1024.0 * 1024.0),
        );
    }
    out
}

/// One line per rig with recordings in `dir`: its runs recorded and their size on disk.
fn recordings(dir: &Path) -> String {
    let mut out = String::new();
    let root = dir.join(crate::experiment::record::RECORDINGS_DIR);
    let Ok(rigs) = std::fs::read_dir(&root) else {
        return out;
    };
    let mut lines: Vec<(String, usize, u64)> = rigs
        .flatten()
        .map(|rig| {
            let files: Vec<u64> = std::fs::read_dir(rig.path())
                .into_iter()
                .flatten()
                .flatten()
                .filter(|f| f.path().extension().is_some_and(|e| e == "mcap"))
                .filter_map(|f| f.metadata().ok().map(|m| m.len()))
                .collect();
            let name = rig.file_name().to_string_lossy().into_owned();
            (name, files.len(), files.iter().sum())
        })
        .collect();
    lines.sort();
    for (rig, runs, bytes) in lines {
        let _ = writeln!(
            out,
            "recording {rig}: {runs} run(s), {:.1} MiB in {}",
            bytes as f64 / (1024.0 * 1024.0),
            root.join(&rig).display()
        );
    }
    out
}

/// The status of `exp` given its journal.
pub fn describe(exp: &Experiment, events: &[Event]) -> String {
    let plan = runs::plan_all(exp);
    let mut started: BTreeMap<String, String> = BTreeMap::new();
    let mut finished: HashSet<String> = HashSet::new();
    let mut rigs: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    let (mut trials, mut episodes, mut failures, mut resumes) = (0usize, 0usize, 0usize, 0usize);
    let (mut aborted, mut restarts) = (0usize, 0usize);
    let mut quarantined: Vec<String> = Vec::new();
    let mut ended: Option<String> = None;
    // Each rig's state as the journal last showed it, and the run holding each rig.
    let mut state: BTreeMap<String, String> = BTreeMap::new();
    let mut holder: BTreeMap<String, String> = BTreeMap::new();
    let (mut granted, mut revoked, mut tests_failed) = (0usize, 0usize, 0usize);
    // A lab of several hosts: each host's state and the rigs its leases ran on.
    let mut hosts: BTreeMap<String, (String, std::collections::BTreeSet<String>)> = BTreeMap::new();
    let (mut refused, mut fenced) = (0usize, 0usize);
    let mut recording_stopped: BTreeMap<String, String> = BTreeMap::new();
    for ev in events {
        match ev {
            Event::RecordingStopped { rig, reason } => {
                recording_stopped.insert(rig.clone(), reason.clone());
            }
            Event::HostJoined {
                host,
                cpus,
                labels,
                rejoined,
                ..
            } => {
                let how = if *rejoined { "up (rejoined)" } else { "up" };
                let entry = hosts.entry(host.clone()).or_default();
                entry.0 = format!("{how}, {cpus} CPUs, labels [{}]", labels.join(", "));
            }
            Event::HostLost { host, .. } => {
                hosts.entry(host.clone()).or_default().0 = "lost".into();
            }
            Event::HostRefused { .. } => refused += 1,
            Event::RecordRefused { .. } => fenced += 1,
            Event::LeaseGranted {
                run_id, rig, host, ..
            } => {
                if let Some(h) = host {
                    hosts.entry(h.clone()).or_default().1.insert(rig.clone());
                }
                granted += 1;
                holder.insert(rig.clone(), run_id.clone());
                state.insert(rig.clone(), format!("leased to {run_id}"));
            }
            Event::LeaseEnded { rig, .. } => {
                holder.remove(rig);
                state.insert(rig.clone(), "idle".into());
            }
            Event::LeaseRevoked { rig, .. } => {
                revoked += 1;
                holder.remove(rig);
                state.insert(rig.clone(), "self-test".into());
            }
            Event::SelfTest { rig, passed, .. } => {
                tests_failed += usize::from(!passed);
                state.insert(
                    rig.clone(),
                    if *passed {
                        "idle"
                    } else {
                        "failed its self-test"
                    }
                    .into(),
                );
            }
            Event::RunStarted { run_id, rig, .. } => {
                started.insert(run_id.clone(), rig.clone());
                rigs.entry(rig.clone()).or_default().0 += 1;
                ended = None;
            }
            Event::RunFinished { run_id, .. } => {
                finished.insert(run_id.clone());
                if let Some(rig) = started.get(run_id) {
                    rigs.entry(rig.clone()).or_default().1 += 1;
                }
            }
            Event::Trial { .. } => trials += 1,
            Event::Episode { .. } => episodes += 1,
            Event::ActorFailed { .. } => failures += 1,
            Event::RunAborted { .. } => aborted += 1,
            Event::RigRestarted { rig, .. } => {
                restarts += 1;
                state.insert(rig.clone(), "self-test".into());
            }
            Event::RigQuarantined { rig, .. } => {
                quarantined.push(rig.clone());
                state.insert(rig.clone(), "quarantined".into());
            }
            Event::ExperimentResumed { .. } => {
                resumes += 1;
                ended = None;
            }
            Event::ExperimentEnded { status, .. } => ended = Some(status.clone()),
            // Shown by `remote_recordings` (a local rig's files are read from disk).
            Event::ExperimentStarted { .. } | Event::Recorded { .. } => {}
        }
    }
    let done = plan
        .iter()
        .filter(|p| finished.contains(p.run_id()))
        .count();
    let holding: HashSet<&String> = holder.values().collect();
    let in_flight: Vec<&runs::Planned> = plan
        .iter()
        .filter(|p| started.contains_key(p.run_id()) && !finished.contains(p.run_id()))
        .collect();
    let leased = in_flight
        .iter()
        .filter(|p| holding.contains(&p.run_id().to_string()))
        .count();
    let queued = plan.len() - done - in_flight.len();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "experiment {}: {}",
        exp.name,
        ended.map_or(
            "running (or stopped without an end: `temper run --resume`)".into(),
            |s| s
        )
    );
    let _ = writeln!(
        out,
        "runs: {done} done, {} in flight ({leased} on a rig, {} between leases), {queued} queued, of {}",
        in_flight.len(),
        in_flight.len() - leased,
        plan.len()
    );
    for p in &in_flight {
        let _ = writeln!(
            out,
            "  in flight: {} ({}, seed {}) on {}",
            p.run_id(),
            p.setting(),
            p.seed_index(),
            started[p.run_id()]
        );
    }
    let _ = writeln!(out, "records: {trials} S0 trials, {episodes} S1 episodes");
    for (rig, (s, f)) in &rigs {
        let now = state.get(rig).map_or("", String::as_str);
        let _ = writeln!(out, "rig {rig}: {now}; {s} lease(s), {f} run(s) finished");
    }
    let _ = writeln!(
        out,
        "leases: {granted} granted, {revoked} revoked; self-tests failed: {tests_failed}"
    );
    let _ = writeln!(
        out,
        "actor failures: {failures}; aborted attempts: {aborted}; rig restarts: {restarts}; resumes: {resumes}"
    );
    if !quarantined.is_empty() {
        let _ = writeln!(out, "quarantined: {}", quarantined.join(", "));
    }
    for (host, (now, rigs)) in &hosts {
        let rigs: Vec<&str> = rigs.iter().map(String::as_str).collect();
        let _ = writeln!(
            out,
            "host {host}: {now}; rigs leased there: {}",
            rigs.join(", ")
        );
    }
    for (rig, why) in &recording_stopped {
        let _ = writeln!(out, "recording of rig {rig} stopped: {why}");
    }
    if refused + fenced > 0 {
        let _ = writeln!(
            out,
            "hosts refused: {refused}; records refused from revoked leases: {fenced}"
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_counts_done_in_flight_and_queued_runs() {
        let exp = Experiment::parse(
            "name = \"t\"\nkind = \"coin\"\nseed = 1\n[coin]\nepsilon = [1.0, 0.3, 0.1]\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n",
            "t",
        )
        .unwrap();
        let plan = runs::plan_all(&exp);
        let started = |i: usize| Event::RunStarted {
            run_id: plan[i].run_id().into(),
            setting: plan[i].setting(),
            seed_index: 0,
            rig: "rig0".into(),
        };
        let events = [
            started(0),
            Event::RunFinished {
                run_id: plan[0].run_id().into(),
                episodes: 500,
            },
            started(1),
            Event::ActorFailed {
                kind: "camera".into(),
                rig: "rig0".into(),
                pid: Some(9),
                host: None,
                status: "killed by signal 9".into(),
            },
        ];
        let text = describe(&exp, &events);
        assert!(
            text.contains(
                "runs: 1 done, 1 in flight (0 on a rig, 1 between leases), 1 queued, of 3"
            ),
            "{text}"
        );
        assert!(
            text.contains(&format!("in flight: {}", plan[1].run_id())),
            "{text}"
        );
        assert!(
            text.contains("rig rig0: ; 2 lease(s), 1 run(s) finished"),
            "{text}"
        );
        assert!(
            text.contains("actor failures: 1; aborted attempts: 0; rig restarts: 0; resumes: 0"),
            "{text}"
        );
        assert!(text.contains("running"), "{text}");
        assert!(!text.contains("host "), "{text}");
    }

    #[test]
    fn status_shows_hosts_up_lost_and_rejoined_with_their_rigs() {
        let exp = Experiment::parse(
            "name = \"t\"\nkind = \"coin\"\nseed = 1\n[coin]\nepsilon = [1.0]\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n",
            "t",
        )
        .unwrap();
        let joined = |host: &str, rejoined| Event::HostJoined {
            host: host.into(),
            labels: vec!["sim".into()],
            cpus: 2,
            temper_version: "0.1.0".into(),
            rejoined,
        };
        let events = [
            joined("A", false),
            joined("B", false),
            Event::LeaseGranted {
                lease: 0,
                run_id: "r".into(),
                rig: "rig0".into(),
                object: "coin".into(),
                swapped_from: None,
                host: Some("B".into()),
            },
            Event::HostLost {
                host: "A".into(),
                processes: 6,
            },
            Event::HostLost {
                host: "B".into(),
                processes: 6,
            },
            joined("B", true),
            Event::HostRefused {
                peer: "C".into(),
                reason: "another version".into(),
            },
        ];
        let text = describe(&exp, &events);
        assert!(
            text.contains("host A: lost; rigs leased there: \n"),
            "{text}"
        );
        assert!(
            text.contains("host B: up (rejoined), 2 CPUs, labels [sim]; rigs leased there: rig0"),
            "{text}"
        );
        assert!(text.contains("hosts refused: 1; records refused"), "{text}");
    }

    #[test]
    fn status_shows_the_recordings_on_agents_hosts_as_their_recorders_last_told() {
        let on = |host: Option<&str>, run: &str, bytes: u64, lost: u64| Event::Recorded {
            rig: "rig1".into(),
            run_id: run.into(),
            host: host.map(Into::into),
            file: format!("/w/adoption-1/recordings/rig1/{run}.mcap"),
            bytes,
            messages: 10,
            lost,
        };
        // r1 twice (its second lease supersedes the first), r2 once; r3 is on this host.
        let events = [
            on(Some("A"), "r1", 1 << 20, 0),
            on(Some("A"), "r2", 1 << 20, 1),
            on(Some("A"), "r1", 2 << 20, 2),
            on(None, "r3", 1 << 30, 0),
        ];
        assert_eq!(
            remote_recordings(&events),
            "recording rig1: 2 run(s), 3.0 MiB, 3 lost, on host A in /w/adoption-1/recordings/rig1\n"
        );
    }
}
