//! A rig's placement from the experiment file: `cpus` pins its actors and the
//! learners that drive it to those CPUs, and `driver_spin_us` makes its drivers spin, while a
//! real experiment runs.

mod common;

use std::process::Stdio;
use std::time::Duration;

use common::*;

/// The CPUs `pid` may run on, as /proc says (`0`, `0-1`, …).
fn cpus_allowed(pid: u32) -> String {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
        .map(|v| v.trim().to_string())
        .unwrap_or_default()
}

#[test]
fn a_rigs_processes_run_on_its_cpus_and_its_drivers_spin() {
    let dir = scratch("placement");
    let cpu = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
                .and_then(|v| v.trim().split(['-', ',']).next().map(str::to_string))
        })
        .unwrap();
    let exp = dir.join("placement.toml");
    std::fs::write(
        &exp,
        format!(
            "name = \"placement\"\nkind = \"coin\"\nseed = 5\n\n[coin]\nepsilon = [1.0]\n\
             seeds = 1\nepisodes = 40\ngreedy_episodes = 2\n\n[[rigs]]\nid = \"rig0\"\n\
             kind = \"sim\"\ncpus = [{cpu}]\ndriver_spin_us = 20\n"
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let (mut orch, domain, _) = start_run_until(&exp, &out, "learner", Stdio::null());
    let procs = processes_with_arg(&domain);
    for kind in [
        "simulator",
        "gripper-driver",
        "arm-driver",
        "camera",
        "learner",
    ] {
        let (pid, argv) = procs
            .iter()
            .find(|(_, a)| a.iter().any(|x| x == kind))
            .unwrap_or_else(|| panic!("no {kind} among {procs:?}"));
        assert_eq!(cpus_allowed(*pid), cpu, "{kind} runs on the rig's cpu");
        let spin = argv
            .iter()
            .position(|a| a == "--spin-us")
            .and_then(|i| argv.get(i + 1))
            .cloned();
        let expected = if kind.ends_with("-driver") { "20" } else { "0" };
        assert_eq!(spin.as_deref(), Some(expected), "{kind}: {argv:?}");
    }
    assert!(orch.wait_for(Duration::from_secs(300)).success());
    assert!(processes_with_arg(&domain).is_empty());
    assert_eq!(shm_left(&domain), Vec::<String>::new());
}
