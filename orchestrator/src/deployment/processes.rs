//! Starting actor processes (`temper actor <kind> …` of this very binary) and stopping them.

use std::collections::BTreeMap;
use std::process::{ExitStatus, Stdio};
use std::time::{Duration, Instant};

use temper_protocol::control::ActorKind;
use temper_runtime::placement;
use tokio::sync::mpsc::UnboundedSender;

/// What a process is for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Purpose {
    /// Part of a rig.
    Rig(String),
    /// The learner of a run (index into the plan) on a rig.
    Learner {
        /// Run index.
        run: usize,
        /// The rig it drives.
        rig: String,
    },
    /// The self-test of a rig.
    SelfTest(String),
}

/// How a process runs: its spin budget and the CPUs it may use.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Placement {
    /// `temper actor --spin-us`: how long it spins on an input before it blocks.
    pub spin_us: u64,
    /// The CPUs it may run on (its affinity mask); empty: any.
    pub cpus: Vec<usize>,
}

impl Placement {
    /// On `cpus`, with no spin.
    pub fn on(cpus: &[usize]) -> Self {
        Self {
            spin_us: 0,
            cpus: cpus.to_vec(),
        }
    }
}

/// The affinity set of a rig's `cpus`: each must be one this machine lets temper run on.
fn affinity(cpus: &[usize]) -> anyhow::Result<libc::cpu_set_t> {
    let allowed = placement::allowed_cpus();
    match cpus.iter().find(|c| !allowed.contains(c)) {
        Some(cpu) => Err(*cpu),
        None => placement::cpu_set(cpus),
    }
    .map_err(|cpu| {
        anyhow::anyhow!(
            "cpu {cpu} in `cpus` is not one this machine lets temper run on ({allowed:?})"
        )
    })
}

/// A started process.
#[derive(Debug, Clone)]
pub struct Proc {
    /// Index in the process table.
    pub id: usize,
    /// Actor kind.
    pub kind: ActorKind,
    /// What it is for.
    pub purpose: Purpose,
    /// OS pid.
    pub pid: u32,
    /// When it was started or last sent a heartbeat.
    pub last_heard: Instant,
    /// Whether it has sent a heartbeat yet (it is still starting until then).
    pub started: bool,
}

impl Proc {
    /// Its rig, or for a learner the rig it drives.
    pub fn scope(&self) -> &str {
        match &self.purpose {
            Purpose::Rig(rig) | Purpose::Learner { rig, .. } | Purpose::SelfTest(rig) => rig,
        }
    }

    /// "camera on rig0 (pid 123)".
    pub fn describe(&self) -> String {
        match &self.purpose {
            Purpose::Rig(rig) => format!("{} on {rig} (pid {})", self.kind, self.pid),
            Purpose::Learner { run, rig } => {
                format!("learner of run #{run} on {rig} (pid {})", self.pid)
            }
            Purpose::SelfTest(rig) => format!("self-test of {rig} (pid {})", self.pid),
        }
    }
}

/// The process table: spawns children and reports their exits on a channel. An exited
/// process leaves the table, so it holds only the living, however long the experiment.
pub struct Processes {
    domain: String,
    procs: BTreeMap<usize, Proc>,
    next_id: usize,
    exits: UnboundedSender<(usize, ExitStatus)>,
}

impl Processes {
    /// A table whose children join `domain` and report exits to `exits`.
    pub fn new(domain: &str, exits: UnboundedSender<(usize, ExitStatus)>) -> Self {
        Self {
            domain: domain.to_string(),
            procs: BTreeMap::new(),
            next_id: 0,
            exits,
        }
    }

    /// Starts `temper actor <kind> --domain … --rig <rig> --config <json> --spin-us …`, on
    /// the placement's CPUs.
    pub fn spawn(
        &mut self,
        kind: ActorKind,
        rig: &str,
        config_json: &str,
        placement: &Placement,
        purpose: Purpose,
    ) -> anyhow::Result<&Proc> {
        let exe = std::env::current_exe()?;
        let mut cmd = tokio::process::Command::new(exe);
        if !placement.cpus.is_empty() {
            let set = affinity(&placement.cpus)?;
            // SAFETY: between fork and exec the closure only calls sched_setaffinity(2), which
            // is async-signal-safe, on a set built before the fork.
            unsafe {
                cmd.pre_exec(move || placement::apply(&set));
            }
        }
        let spin_us = placement.spin_us.to_string();
        let mut child = cmd
            .args([
                "actor",
                kind.name(),
                "--domain",
                &self.domain,
                "--rig",
                rig,
                "--config",
                config_json,
                "--spin-us",
                &spin_us,
            ])
            .env(
                temper_runtime::shutdown::PARENT_PID_ENV,
                std::process::id().to_string(),
            )
            .stdin(Stdio::null())
            .kill_on_drop(true)
            .spawn()
            .map_err(|e| anyhow::anyhow!("cannot start {kind} for {rig}: {e}"))?;
        let pid = child
            .id()
            .ok_or_else(|| anyhow::anyhow!("{kind} for {rig} exited at once"))?;
        let id = self.next_id;
        self.next_id += 1;
        let tx = self.exits.clone();
        tokio::spawn(async move {
            if let Ok(status) = child.wait().await {
                let _ = tx.send((id, status));
            }
        });
        tracing::debug!("started {kind} for {rig}: pid {pid}");
        let p = self.procs.entry(id).or_insert(Proc {
            id,
            kind,
            purpose,
            pid,
            last_heard: Instant::now(),
            started: false,
        });
        Ok(p)
    }

    /// Records an exit: the process leaves the table; returns it (None if it was not in it).
    pub fn exited(&mut self, id: usize, status: ExitStatus) -> Option<Proc> {
        tracing::debug!("process {id} exited: {}", describe_status(&status));
        self.procs.remove(&id)
    }

    /// Processes still running.
    pub fn running(&self) -> impl Iterator<Item = &Proc> {
        self.procs.values()
    }

    /// Notes a heartbeat of process `pid`.
    pub fn heartbeat(&mut self, pid: u32) {
        if let Some(p) = self.procs.values_mut().find(|p| p.pid == pid) {
            p.last_heard = Instant::now();
            p.started = true;
        }
    }

    /// A process that has not sent its first heartbeat within `limit` of its start.
    pub fn late_to_start(&self, limit: Duration) -> Option<&Proc> {
        self.running()
            .find(|p| !p.started && p.last_heard.elapsed() > limit)
    }

    /// Counts process `id` as heard of now (so a process being killed is not found silent
    /// again before its exit arrives).
    pub fn heard(&mut self, id: usize) {
        if let Some(p) = self.procs.get_mut(&id) {
            p.last_heard = Instant::now();
            p.started = true;
        }
    }

    /// A running process that has not been heard of for longer than `limit`.
    pub fn silent_for(&self, limit: Duration) -> Option<&Proc> {
        self.running().find(|p| p.last_heard.elapsed() > limit)
    }

    /// Sends `signal` to the running learner of run `run`.
    pub fn signal_learner(&self, run: usize, signal: i32) {
        for p in self
            .running()
            .filter(|p| matches!(&p.purpose, Purpose::Learner { run: r, .. } if *r == run))
        {
            // SAFETY: kill() with a pid we spawned and have not yet reaped, and a valid signal.
            unsafe { libc::kill(p.pid as i32, signal) };
        }
    }

    /// Sends `signal` to process `id` if it is still running.
    pub fn signal(&self, id: usize, signal: i32) {
        if let Some(p) = self.procs.get(&id) {
            // SAFETY: kill() with a pid we spawned and have not yet reaped, and a valid signal.
            unsafe { libc::kill(p.pid as i32, signal) };
        }
    }

    /// The pid of process `id`.
    pub fn pid(&self, id: usize) -> Option<u32> {
        self.procs.get(&id).map(|p| p.pid)
    }

    /// Sends `signal` to every running process.
    pub fn signal_all(&self, signal: i32) {
        for p in self.running() {
            // SAFETY: kill() with a pid we spawned and have not yet reaped, and a valid signal.
            unsafe { libc::kill(p.pid as i32, signal) };
        }
    }

    /// Asks every running process to stop (SIGTERM), waits up to `grace` for the exits on
    /// `exits`, then kills (SIGKILL) and reaps the rest.
    pub async fn stop_all(
        &mut self,
        exits: &mut tokio::sync::mpsc::UnboundedReceiver<(usize, ExitStatus)>,
        grace: Duration,
    ) {
        self.signal_all(libc::SIGTERM);
        let deadline = tokio::time::Instant::now() + grace;
        while self.running().next().is_some() {
            match tokio::time::timeout_at(deadline, exits.recv()).await {
                Ok(Some((id, status))) => {
                    self.exited(id, status);
                }
                Ok(None) => break,
                Err(_) => {
                    for p in self.running() {
                        tracing::warn!(
                            "{} did not stop within {grace:?}: killing it",
                            p.describe()
                        );
                    }
                    self.signal_all(libc::SIGKILL);
                    while self.running().next().is_some() {
                        match exits.recv().await {
                            Some((id, status)) => {
                                self.exited(id, status);
                            }
                            None => break,
                        }
                    }
                }
            }
        }
    }
}

/// Waits until none of `pids` is alive (or a zombie), up to `limit`.
pub async fn wait_dead(pids: &[u32], limit: Duration) {
    let alive = |pid: u32| {
        std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .ok()
            .and_then(|s| {
                let state = s.rsplit_once(')')?.1.split_whitespace().next()?.to_string();
                Some(state != "Z" && state != "X")
            })
            .unwrap_or(false)
    };
    let deadline = tokio::time::Instant::now() + limit;
    while pids.iter().any(|&p| alive(p)) && tokio::time::Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}

/// "exit code 3", "killed by signal 9".
pub fn describe_status(status: &ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit code {c}"),
        (None, Some(s)) => format!("killed by signal {s}"),
        _ => "unknown status".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rig_may_take_only_cpus_this_machine_offers() {
        let allowed = placement::allowed_cpus();
        assert!(affinity(&allowed).is_ok());
        let missing = (0..2 * libc::CPU_SETSIZE as usize)
            .find(|c| !allowed.contains(c))
            .expect("a cpu outside the mask");
        let err = affinity(&[missing]).unwrap_err().to_string();
        assert!(err.contains(&format!("cpu {missing} in `cpus`")), "{err}");
    }
}
