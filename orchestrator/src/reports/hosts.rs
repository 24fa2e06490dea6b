//! The hosts section of `report.md`, for a lab of several hosts: each host's share of the
//! leases and records, where each run's records were made, and every host fault, rejoin and
//! refusal. An experiment on one host has no such section.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::record::journal::Event;

/// One host's lines of the table.
#[derive(Default)]
struct Host {
    labels: Vec<String>,
    cpus: u32,
    leases: usize,
    records: usize,
    lost: usize,
    rejoined: usize,
}

/// The hosts section, or nothing when no host ever joined.
pub fn section(events: &[Event]) -> String {
    let mut hosts: BTreeMap<String, Host> = BTreeMap::new();
    let mut host_of_rig: BTreeMap<String, String> = BTreeMap::new();
    // Each run's records by host, in the order the hosts first served it.
    let mut runs: BTreeMap<String, Vec<(String, usize)>> = BTreeMap::new();
    let mut faults = Vec::new();
    let mut refused_records = 0usize;
    let local = "(orchestrator)".to_string();
    for e in events {
        match e {
            Event::HostJoined {
                host,
                labels,
                cpus,
                rejoined,
                ..
            } => {
                let h = hosts.entry(host.clone()).or_default();
                h.labels = labels.clone();
                h.cpus = *cpus;
                if *rejoined {
                    h.rejoined += 1;
                    faults.push(format!(
                        "- host {host} rejoined; its rigs tested themselves again"
                    ));
                }
            }
            Event::HostLost { host, processes } => {
                hosts.entry(host.clone()).or_default().lost += 1;
                faults.push(format!(
                    "- host {host} lost, with {processes} process(es); its attempts were aborted and \
                     went on from their checkpoints elsewhere"
                ));
            }
            Event::HostRefused { peer, reason } => {
                faults.push(format!("- refused {peer}: {reason}"));
            }
            Event::RecordRefused { .. } => refused_records += 1,
            Event::LeaseGranted { rig, host, .. } => {
                let host = host.clone().unwrap_or_else(|| local.clone());
                hosts.entry(host.clone()).or_default().leases += 1;
                host_of_rig.insert(rig.clone(), host);
            }
            Event::Trial { rig, run_id, .. } => {
                count(&mut hosts, &mut runs, &host_of_rig, &local, rig, run_id)
            }
            Event::Episode { rig, record } => count(
                &mut hosts,
                &mut runs,
                &host_of_rig,
                &local,
                rig,
                &record.run_id,
            ),
            _ => {}
        }
    }
    if hosts.keys().all(|h| *h == local) {
        return String::new();
    }
    let mut md = String::from(
        "\n## Hosts\n\n| host | labels | CPUs | leases | records | lost | rejoined |\n|---|---|---|---|---|---|---|\n",
    );
    for (name, h) in &hosts {
        let _ = writeln!(
            md,
            "| {name} | {} | {} | {} | {} | {} | {} |",
            h.labels.join(", "),
            h.cpus,
            h.leases,
            h.records,
            h.lost,
            h.rejoined
        );
    }
    md.push_str("\nWhere each run's records were made (records per host, in the order the hosts served it):\n\n");
    for (run, served) in &runs {
        let parts: Vec<String> = served.iter().map(|(h, n)| format!("{h} ({n})")).collect();
        let _ = writeln!(md, "- `{run}`: {}", parts.join(", "));
    }
    md.push('\n');
    if faults.is_empty() {
        md.push_str("No host was lost, and none was refused.\n");
    } else {
        md.push_str(&faults.join("\n"));
        md.push('\n');
    }
    if refused_records > 0 {
        let _ = writeln!(
            md,
            "\n{refused_records} record(s) arrived from learners whose lease had been revoked and \
             were refused (`record-refused` in the journal): no run had two live copies."
        );
    }
    md.push('\n');
    md
}

/// Counts one record of `run_id` made on `rig` for the rig's host.
fn count(
    hosts: &mut BTreeMap<String, Host>,
    runs: &mut BTreeMap<String, Vec<(String, usize)>>,
    host_of_rig: &BTreeMap<String, String>,
    local: &str,
    rig: &str,
    run_id: &str,
) {
    let host = host_of_rig.get(rig).map_or(local, String::as_str);
    hosts.entry(host.to_string()).or_default().records += 1;
    let served = runs.entry(run_id.to_string()).or_default();
    match served.iter_mut().find(|(h, _)| h == host) {
        Some((_, n)) => *n += 1,
        None => served.push((host.to_string(), 1)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use temper_graspability::Decision;

    fn granted(rig: &str, host: Option<&str>) -> Event {
        Event::LeaseGranted {
            lease: 0,
            run_id: "r1".into(),
            rig: rig.into(),
            object: "cube".into(),
            swapped_from: None,
            host: host.map(str::to_string),
        }
    }

    fn trial(on: &str) -> Event {
        match crate::reports::graspability::summary::tests::trial("r1", 1, true, Decision::None) {
            Event::Trial { run_id, record, .. } => Event::Trial {
                rig: on.into(),
                run_id,
                record,
            },
            other => other,
        }
    }

    #[test]
    fn one_host_has_no_hosts_section() {
        assert_eq!(section(&[granted("rig0", None), trial("rig0")]), "");
    }

    #[test]
    fn the_section_shows_each_hosts_share_where_runs_ran_and_the_host_faults() {
        let events = [
            Event::HostJoined {
                host: "A".into(),
                labels: vec!["sim".into()],
                cpus: 2,
                temper_version: "0.1.0".into(),
                rejoined: false,
            },
            granted("rig0", Some("A")),
            trial("rig0"),
            trial("rig0"),
            granted("rig1", Some("B")),
            trial("rig1"),
            Event::HostLost {
                host: "B".into(),
                processes: 6,
            },
            Event::RecordRefused {
                run_id: "r1".into(),
                host: "B".into(),
                reason: "revoked".into(),
            },
            Event::HostRefused {
                peer: "an agent".into(),
                reason: "the agent speaks temper protocol version 3, the orchestrator 2".into(),
            },
        ];
        let md = section(&events);
        assert!(md.starts_with("\n## Hosts\n"), "{md}");
        assert!(md.contains("| A | sim | 2 | 1 | 2 | 0 | 0 |"), "{md}");
        assert!(md.contains("| B |  | 0 | 1 | 1 | 1 | 0 |"), "{md}");
        assert!(md.contains("- `r1`: A (2), B (1)"), "{md}");
        assert!(md.contains("- host B lost, with 6 process(es)"), "{md}");
        assert!(
            md.contains("- refused an agent: the agent speaks temper protocol version 3"),
            "{md}"
        );
        assert!(
            md.contains("1 record(s) arrived from learners whose lease had been revoked"),
            "{md}"
        );
    }
}
