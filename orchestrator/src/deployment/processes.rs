//! Starting actor processes (`temper actor <kind> …` of this very binary) and stopping them.

use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{ExitStatus, Stdio};
use std::time::{Duration, Instant};

use temper_cluster::wire::{Answer, Request, StartProcess};

use crate::cluster::Requests;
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

/// How a process runs: its spin budget, the CPUs it may use, and its host.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Placement {
    /// `temper actor --spin-us`: how long it spins on an input before it blocks.
    pub spin_us: u64,
    /// The CPUs it may run on (its affinity mask); empty: any.
    pub cpus: Vec<usize>,
    /// The host whose agent runs it; None: this host.
    pub host: Option<String>,
}

impl Placement {
    /// On `cpus` of `host`, with no spin.
    pub fn on(cpus: &[usize], host: Option<&str>) -> Self {
        Self {
            spin_us: 0,
            cpus: cpus.to_vec(),
            host: host.map(str::to_string),
        }
    }
}

/// The agents of other hosts, for processes placed there.
struct Remote {
    requests: Requests,
    /// The output folder: files under it that a remote process reads travel with its start.
    out: PathBuf,
    /// Those files as first read, checkpoints aside: a stage writes its fixtures once, and
    /// every lease of a remote learner ships them.
    read: BTreeMap<PathBuf, Vec<u8>>,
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
    /// OS pid (on its host; 0 until a remote host has answered its start).
    pub pid: u32,
    /// The host it runs on; None: this one.
    pub host: Option<String>,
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

    /// "camera on rig0 (pid 123)", "… (pid 123 on host A)".
    pub fn describe(&self) -> String {
        let pid = match &self.host {
            None => format!("pid {}", self.pid),
            Some(h) => format!("pid {} on host {h}", self.pid),
        };
        match &self.purpose {
            Purpose::Rig(rig) => format!("{} on {rig} ({pid})", self.kind),
            Purpose::Learner { run, rig } => format!("learner of run #{run} on {rig} ({pid})"),
            Purpose::SelfTest(rig) => format!("self-test of {rig} ({pid})"),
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
    remote: Option<Remote>,
}

impl Processes {
    /// A table whose children join `domain` and report exits to `exits`.
    pub fn new(domain: &str, exits: UnboundedSender<(usize, ExitStatus)>) -> Self {
        Self {
            domain: domain.to_string(),
            procs: BTreeMap::new(),
            next_id: 0,
            exits,
            remote: None,
        }
    }

    /// Lets processes be placed on other hosts, through `requests`; `out` is the output
    /// folder, whose files a remote process reads travel with its start.
    pub fn with_hosts(&mut self, requests: Requests, out: &Path) {
        self.remote = Some(Remote {
            requests,
            out: out.to_path_buf(),
            read: BTreeMap::new(),
        });
    }

    /// A new entry of the table.
    fn insert(
        &mut self,
        kind: ActorKind,
        purpose: Purpose,
        pid: u32,
        host: Option<String>,
    ) -> &Proc {
        let id = self.next_id;
        self.next_id += 1;
        self.procs.entry(id).or_insert(Proc {
            id,
            kind,
            purpose,
            pid,
            host,
            last_heard: Instant::now(),
            started: false,
        })
    }

    /// Starts `temper actor <kind> --domain … --rig <rig> --config <json> --spin-us …`, on
    /// the placement's CPUs of its host (another host's agent starts it in its own domain).
    pub fn spawn(
        &mut self,
        kind: ActorKind,
        rig: &str,
        config_json: &str,
        placement: &Placement,
        purpose: Purpose,
    ) -> anyhow::Result<&Proc> {
        if let Some(host) = &placement.host {
            return self.spawn_remote(host, kind, rig, config_json, placement, purpose);
        }
        let (program, prefix) = actor_command()?;
        let mut cmd = tokio::process::Command::new(program);
        cmd.args(prefix);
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
        let tx = self.exits.clone();
        tokio::spawn(async move {
            if let Ok(status) = child.wait().await {
                let _ = tx.send((id, status));
            }
        });
        tracing::debug!("started {kind} for {rig}: pid {pid}");
        Ok(self.insert(kind, purpose, pid, None))
    }

    /// Asks `host`'s agent to start the process; its pid comes with the answer
    /// ([`Processes::answered`]). Files of the output folder the config names travel along.
    fn spawn_remote(
        &mut self,
        host: &str,
        kind: ActorKind,
        rig: &str,
        config_json: &str,
        placement: &Placement,
        purpose: Purpose,
    ) -> anyhow::Result<&Proc> {
        let remote = self.remote.as_mut().ok_or_else(|| {
            anyhow::anyhow!(
                "{kind} for {rig} is placed on host {host}, but this run has no cluster"
            )
        })?;
        let config: serde_json::Value = serde_json::from_str(config_json)?;
        let (files, checkpoint) = files_to_ship(&config, &remote.out, &mut remote.read)?;
        let start = StartProcess {
            id: self.next_id as u64,
            kind,
            rig: rig.to_string(),
            config_json: config_json.to_string(),
            spin_us: placement.spin_us,
            cpus: placement.cpus.clone(),
            out_dir: remote.out.display().to_string(),
            files,
            checkpoint,
        };
        remote.requests.send(host, Request::Start(start));
        tracing::debug!("asked host {host} to start {kind} for {rig}");
        Ok(self.insert(kind, purpose, 0, Some(host.to_string())))
    }

    /// A host answered the start of process `id`: its pid, or why it did not start (then
    /// the process counts as exited with code 127, as a shell says of a command it cannot
    /// run, and the reason is returned).
    pub fn answered(&mut self, id: usize, answer: Answer) -> Option<String> {
        match answer {
            Answer::Started { pid } => {
                if let Some(p) = self.procs.get_mut(&id) {
                    p.pid = pid;
                }
                None
            }
            Answer::Failed(why) => {
                let _ = self.exits.send((id, ExitStatus::from_raw(127 << 8)));
                Some(why)
            }
            Answer::Signalled => None,
        }
    }

    /// The processes running on `host`.
    pub fn on_host(&self, host: &str) -> Vec<usize> {
        self.running()
            .filter(|p| p.host.as_deref() == Some(host))
            .map(|p| p.id)
            .collect()
    }

    /// Forgets every process of `host` (the host is lost, and with it whatever ran there);
    /// returns them. An exit that still arrives for one of them is ignored.
    pub fn forget_host(&mut self, host: &str) -> Vec<Proc> {
        self.on_host(host)
            .into_iter()
            .filter_map(|id| self.procs.remove(&id))
            .collect()
    }

    /// Sends `signal` to process `p`, here or through its host's agent.
    fn send_signal(&self, p: &Proc, signal: i32) {
        match (&p.host, &self.remote) {
            (None, _) => {
                // SAFETY: kill() with a pid we spawned and have not yet reaped, and a valid
                // signal.
                unsafe { libc::kill(p.pid as i32, signal) };
            }
            (Some(host), Some(remote)) => remote.requests.send(
                host,
                Request::Signal {
                    id: p.id as u64,
                    signal,
                },
            ),
            (Some(_), None) => {}
        }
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
            self.send_signal(p, signal);
        }
    }

    /// Sends `signal` to process `id` if it is still running.
    pub fn signal(&self, id: usize, signal: i32) {
        if let Some(p) = self.procs.get(&id) {
            self.send_signal(p, signal);
        }
    }

    /// The pid of process `id`.
    pub fn pid(&self, id: usize) -> Option<u32> {
        self.procs.get(&id).map(|p| p.pid)
    }

    /// Sends `signal` to every running process.
    pub fn signal_all(&self, signal: i32) {
        for p in self.running() {
            self.send_signal(p, signal);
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
                    // A local process's exit always comes once it is killed; a remote one's
                    // comes while its host is reachable, so those are waited for a grace more.
                    let deadline = tokio::time::Instant::now() + grace;
                    while self.running().next().is_some() {
                        let remote_only = self.running().all(|p| p.host.is_some());
                        let next = if remote_only {
                            tokio::time::timeout_at(deadline, exits.recv()).await
                        } else {
                            Ok(exits.recv().await)
                        };
                        match next {
                            Ok(Some((id, status))) => {
                                self.exited(id, status);
                            }
                            Ok(None) => break,
                            Err(_) => {
                                for p in self.running() {
                                    tracing::warn!(
                                        "{}: its host never reported its exit",
                                        p.describe()
                                    );
                                }
                                self.procs.clear();
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Files to send with a start (relative path, bytes), and a learner's checkpoint path.
type Shipped = (Vec<(String, Vec<u8>)>, Option<String>);

/// The files under `out` that `config` names (a file, or each file of a folder), relative to
/// `out` with their bytes; and the learner's checkpoint file (`lease.checkpoint`), relative,
/// which is shipped when it exists and comes back with every report. Files other than the
/// checkpoint are read once, into `read`.
fn files_to_ship(
    config: &serde_json::Value,
    out: &Path,
    read: &mut BTreeMap<PathBuf, Vec<u8>>,
) -> anyhow::Result<Shipped> {
    fn strings<'v>(v: &'v serde_json::Value, into: &mut Vec<&'v str>) {
        match v {
            serde_json::Value::String(s) => into.push(s),
            serde_json::Value::Array(a) => a.iter().for_each(|v| strings(v, into)),
            serde_json::Value::Object(o) => o.values().for_each(|v| strings(v, into)),
            _ => {}
        }
    }
    let mut paths = Vec::new();
    strings(config, &mut paths);
    let relative =
        |p: &Path| -> Option<String> { Some(p.strip_prefix(out).ok()?.to_str()?.to_string()) };
    let checkpoint = config
        .get("lease")
        .and_then(|l| l.get("checkpoint"))
        .and_then(serde_json::Value::as_str)
        .and_then(|c| relative(Path::new(c)));
    let mut files = Vec::new();
    // The output folder itself (a presenter's) is where the process writes, not a file it reads.
    for path in paths
        .iter()
        .map(Path::new)
        .filter(|p| p.starts_with(out) && *p != out)
    {
        let mut add = |p: &Path| -> anyhow::Result<()> {
            if let Some(rel) = relative(p)
                && !files.iter().any(|(r, _)| *r == rel)
            {
                if checkpoint.as_ref() == Some(&rel) {
                    if p.is_file() {
                        files.push((rel, std::fs::read(p)?));
                    }
                } else if let Some(bytes) = read.get(p) {
                    files.push((rel, bytes.clone()));
                } else if p.is_file() {
                    let bytes = std::fs::read(p)?;
                    read.insert(p.to_path_buf(), bytes.clone());
                    files.push((rel, bytes));
                }
            }
            Ok(())
        };
        if path.is_dir() {
            for entry in std::fs::read_dir(path)? {
                add(&entry?.path())?;
            }
        } else {
            add(path)?;
        }
    }
    Ok((files, checkpoint))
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

/// The environment variable naming the command that runs an actor, as a JSON array
/// (`["/usr/bin/python3", "-m", "temper._actor"]`: the Python package's orchestrator runs its
/// actors in Python processes); unset: this executable's `actor` subcommand.
pub const ACTOR_COMMAND_ENV: &str = "TEMPER_ACTOR_COMMAND";

/// The program that runs an actor and the arguments before its kind.
fn actor_command() -> anyhow::Result<(std::path::PathBuf, Vec<String>)> {
    match std::env::var(ACTOR_COMMAND_ENV) {
        Ok(json) => parse_actor_command(&json),
        Err(_) => Ok((std::env::current_exe()?, vec!["actor".into()])),
    }
}

/// [`ACTOR_COMMAND_ENV`]'s value as a program and its first arguments.
fn parse_actor_command(json: &str) -> anyhow::Result<(std::path::PathBuf, Vec<String>)> {
    let words: Vec<String> = serde_json::from_str(json).map_err(|e| {
        anyhow::anyhow!("{ACTOR_COMMAND_ENV} = {json:?} is not a JSON array of strings: {e}")
    })?;
    let (program, rest) = words
        .split_first()
        .ok_or_else(|| anyhow::anyhow!("{ACTOR_COMMAND_ENV} is an empty command"))?;
    Ok((program.into(), rest.to_vec()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_actor_command_is_a_json_array_and_a_bad_one_is_named() {
        let (p, rest) =
            parse_actor_command(r#"["/usr/bin/python3", "-m", "temper._actor"]"#).unwrap();
        assert_eq!(
            (p.to_str(), rest),
            (
                Some("/usr/bin/python3"),
                vec!["-m".into(), "temper._actor".into()]
            )
        );
        let e = parse_actor_command("python3 -m temper._actor")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "TEMPER_ACTOR_COMMAND = \"python3 -m temper._actor\" is not a JSON array"
            ),
            "{e}"
        );
        let e = parse_actor_command("[]").unwrap_err().to_string();
        assert_eq!(e, "TEMPER_ACTOR_COMMAND is an empty command");
    }

    #[test]
    fn a_remote_start_ships_fixtures_read_once_its_checkpoint_fresh_and_never_the_output_folder() {
        let out = std::env::temp_dir().join(format!("temper-ship-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(out.join("fixtures")).unwrap();
        std::fs::create_dir_all(out.join("checkpoints")).unwrap();
        std::fs::write(out.join("fixtures/cube.json"), "v1").unwrap();
        std::fs::write(out.join("checkpoints/r.ckpt"), "c1").unwrap();
        std::fs::write(out.join("journal.jsonl"), "{}").unwrap();
        let config = serde_json::json!({
            "fixtures": out.join("fixtures"),
            "lease": {"checkpoint": out.join("checkpoints/r.ckpt")},
            "out": out,
            "elsewhere": "/etc",
        });
        let mut read = BTreeMap::new();
        let (files, checkpoint) = files_to_ship(&config, &out, &mut read).unwrap();
        assert_eq!(checkpoint.as_deref(), Some("checkpoints/r.ckpt"));
        let names: Vec<&str> = files.iter().map(|(r, _)| r.as_str()).collect();
        assert_eq!(names, ["fixtures/cube.json", "checkpoints/r.ckpt"]);
        // The next lease: the checkpoint as it stands now, the fixture as first read.
        std::fs::write(out.join("fixtures/cube.json"), "v2").unwrap();
        std::fs::write(out.join("checkpoints/r.ckpt"), "c2").unwrap();
        let (files, _) = files_to_ship(&config, &out, &mut read).unwrap();
        assert_eq!(
            files,
            [
                ("fixtures/cube.json".to_string(), b"v1".to_vec()),
                ("checkpoints/r.ckpt".to_string(), b"c2".to_vec())
            ]
        );
        std::fs::remove_dir_all(&out).unwrap();
    }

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
