//! Which host runs which rig: a pure function of the rigs' `host` and `labels` and the hosts
//! registered, so the same hosts always give the same placement.
//!
//! A rig with `host = "…"` goes to that host. A rig with `labels` goes to a host that has all
//! of them and a CPU to spare (a host offers one rig per CPU it reported), the one with the
//! most to spare, then the first by name. A rig with neither stays on the orchestrator's host.
//! A real rig goes to its `host` only if that host's agent lists it among its real rigs (its
//! devices are wired to that PC).

use std::collections::BTreeMap;

use temper_cluster::wire::HostInfo;

use crate::experiment::{RigKind, RigSpec};

/// Rig id → host name, for the rigs that run on another host.
pub type Placement = BTreeMap<String, String>;

/// A rig no registered host can take.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}", .0.join("; "))]
pub struct Unplaced(pub Vec<String>);

/// Places every rig that names a host or labels on the hosts registered; the error names each
/// rig left over and what it waits for.
pub fn place(rigs: &[RigSpec], hosts: &BTreeMap<String, HostInfo>) -> Result<Placement, Unplaced> {
    let mut taken: BTreeMap<&str, u32> = BTreeMap::new();
    let mut placed = Placement::new();
    let mut missing = Vec::new();
    for rig in rigs {
        if let (Some(host), _) = rig.placement() {
            match hosts.get(host) {
                // A real rig's devices are wired to one PC: its agent must say it has them.
                Some(h)
                    if rig.kind() == RigKind::Real
                        && !h.real_rigs.iter().any(|r| r == rig.id()) =>
                {
                    missing.push(format!(
                        "rig {} is a real rig, and host {host} does not list it among its real \
                         rigs (`temper agent --rigs`: [{}])",
                        rig.id(),
                        h.real_rigs.join(", ")
                    ))
                }
                Some(_) => {
                    *taken.entry(host).or_default() += 1;
                    placed.insert(rig.id().to_string(), host.to_string());
                }
                None => missing.push(format!("rig {} waits for host {host}", rig.id())),
            }
        }
    }
    for rig in rigs {
        let (None, labels) = rig.placement() else {
            continue;
        };
        if labels.is_empty() {
            continue;
        }
        let best = hosts
            .values()
            .filter(|h| labels.iter().all(|l| h.labels.contains(l)))
            .map(|h| {
                let free = h
                    .cpus
                    .saturating_sub(taken.get(h.name.as_str()).copied().unwrap_or(0));
                (free, h)
            })
            .filter(|(free, _)| *free > 0)
            // Most CPUs to spare first, then the first name.
            .max_by(|(fa, a), (fb, b)| fa.cmp(fb).then(b.name.cmp(&a.name)));
        match best {
            Some((_, h)) => {
                *taken.entry(h.name.as_str()).or_default() += 1;
                placed.insert(rig.id().to_string(), h.name.clone());
            }
            None => missing.push(format!(
                "rig {} needs a host with labels [{}] and a CPU to spare",
                rig.id(),
                labels.join(", ")
            )),
        }
    }
    if missing.is_empty() {
        Ok(placed)
    } else {
        Err(Unplaced(missing))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn host(name: &str, labels: &[&str], cpus: u32) -> (String, HostInfo) {
        (
            name.into(),
            HostInfo {
                name: name.into(),
                instance: 1,
                labels: labels.iter().map(|l| l.to_string()).collect(),
                cpus,
                memory_bytes: 0,
                temper_version: String::new(),
                real_rigs: vec![],
                pid: 1,
            },
        )
    }

    fn rigs(toml_rigs: &str) -> Vec<RigSpec> {
        #[derive(serde::Deserialize)]
        struct Rigs {
            rigs: Vec<RigSpec>,
        }
        toml::from_str::<Rigs>(toml_rigs).unwrap().rigs
    }

    #[test]
    fn labelled_rigs_fill_the_hosts_with_most_cpus_to_spare_and_named_ones_go_home() {
        let rigs = rigs(
            r#"
            [[rigs]]
            kind = "sim"
            id = "r0"
            labels = ["sim"]
            [[rigs]]
            kind = "sim"
            id = "r1"
            labels = ["sim"]
            [[rigs]]
            kind = "sim"
            id = "r2"
            labels = ["sim"]
            [[rigs]]
            kind = "sim"
            id = "r3"
            host = "B"
            [[rigs]]
            kind = "sim"
            id = "local"
            "#,
        );
        let hosts = BTreeMap::from([host("A", &["sim"], 2), host("B", &["sim", "cyton"], 2)]);
        let p = place(&rigs, &hosts).unwrap();
        // B has r3, so A has more to spare for r0; then a tie goes to A by name; then B.
        assert_eq!(p["r3"], "B");
        assert_eq!(p["r0"], "A");
        assert_eq!(p["r1"], "A");
        assert_eq!(p["r2"], "B");
        assert!(!p.contains_key("local"));
        // The same hosts give the same placement.
        assert_eq!(place(&rigs, &hosts).unwrap(), p);
    }

    #[test]
    fn a_rig_no_host_can_take_is_named_with_what_it_needs() {
        let rigs = rigs(
            r#"
            [[rigs]]
            kind = "sim"
            id = "r0"
            labels = ["gpu"]
            [[rigs]]
            kind = "sim"
            id = "r1"
            host = "C"
            "#,
        );
        let hosts = BTreeMap::from([host("A", &["sim"], 4)]);
        let err = place(&rigs, &hosts).unwrap_err().to_string();
        assert!(err.contains("rig r1 waits for host C"), "{err}");
        assert!(
            err.contains("rig r0 needs a host with labels [gpu]"),
            "{err}"
        );
        let full = BTreeMap::from([host("A", &["gpu"], 0)]);
        assert!(place(&rigs[..1], &full).is_err());
    }

    #[test]
    fn a_real_rig_goes_only_to_the_host_that_lists_it() {
        let rigs = rigs(
            r#"
            [[rigs]]
            kind = "real"
            id = "cyton0"
            host = "A"
            [rigs.gripper.bus]
            port = "/dev/ttyUSB0"
            [rigs.camera.udp]
            bind = "0.0.0.0:47000"
            "#,
        );
        let mut hosts = BTreeMap::from([host("A", &[], 2)]);
        let err = place(&rigs, &hosts).unwrap_err().to_string();
        assert!(
            err.contains("rig cyton0 is a real rig, and host A does not list it"),
            "{err}"
        );
        hosts.get_mut("A").unwrap().real_rigs = vec!["cyton0".into()];
        assert_eq!(place(&rigs, &hosts).unwrap()["cyton0"], "A");
    }
}
