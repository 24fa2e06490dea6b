//! Helpers of the end-to-end tests: start real `temper` processes and always clean up.
#![allow(dead_code)]

pub mod cyton;
pub mod hosts;

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A free UDP port on loopback (bound, read, released: the test's peer binds it next).
pub fn free_udp_port() -> std::net::SocketAddr {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
}

/// The `temper` binary that `cargo test` built.
pub fn temper() -> Command {
    Command::new(env!("CARGO_BIN_EXE_temper"))
}

/// A fresh, empty scratch folder for one test, removed when dropped, so a failing test leaves
/// none behind either. Declare it before the processes that write into it: they drop first.
pub fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("temper-e2e-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// A test's scratch folder (see [`scratch`]); derefs to its path.
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for Scratch {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A child process that is killed (with its process group) and reaped when dropped, so a
/// failing test leaves nothing behind.
pub struct Guard {
    pub child: Child,
}

impl Guard {
    /// Spawns `cmd` in its own process group.
    pub fn spawn(mut cmd: Command) -> Self {
        cmd.process_group(0).stdin(Stdio::null());
        Self {
            child: cmd.spawn().expect("start temper"),
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Sends `sig` to the child's whole process group (what a terminal's Ctrl-C does).
    pub fn signal_group(&self, sig: i32) {
        // SAFETY: kill() on our own child's process group.
        unsafe { libc::kill(-(self.child.id() as i32), sig) };
    }

    /// Sends `sig` to the child alone.
    pub fn signal(&self, sig: i32) {
        // SAFETY: kill() on our own, not yet reaped child.
        unsafe { libc::kill(self.child.id() as i32, sig) };
    }

    /// Waits up to `limit` for the exit; kills on timeout and panics.
    pub fn wait_for(&mut self, limit: Duration) -> std::process::ExitStatus {
        let start = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            if start.elapsed() > limit {
                self.signal_group(libc::SIGKILL);
                panic!("process {} did not exit within {limit:?}", self.child.id());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            self.signal_group(libc::SIGKILL);
            let _ = self.child.wait();
        }
    }
}

/// Runs `cmd` to completion (with a time limit) and returns (status, stdout, stderr).
pub fn run(cmd: Command, limit: Duration) -> (std::process::ExitStatus, String, String) {
    let mut cmd = cmd;
    cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut g = Guard::spawn(cmd);
    let mut out = g.child.stdout.take().unwrap();
    let mut err = g.child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut out, &mut s).ok();
        s
    });
    let t_err = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut err, &mut s).ok();
        s
    });
    let status = g.wait_for(limit);
    (status, t_out.join().unwrap(), t_err.join().unwrap())
}

/// Processes whose command line holds `needle` (as one argument), with their argv.
pub fn processes_with_arg(needle: &str) -> Vec<(u32, Vec<String>)> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(raw) = std::fs::read(entry.path().join("cmdline")) else {
            continue;
        };
        let argv: Vec<String> = raw
            .split(|b| *b == 0)
            .filter(|a| !a.is_empty())
            .map(|a| String::from_utf8_lossy(a).into_owned())
            .collect();
        if argv.iter().any(|a| a == needle) && !is_zombie(pid) {
            found.push((pid, argv));
        }
    }
    found
}

fn is_zombie(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| {
            s.rsplit(')')
                .next()
                .is_some_and(|rest| rest.trim_start().starts_with('Z'))
        })
        .unwrap_or(true)
}

/// The domain prefix an orchestrator with this pid uses for its first experiment.
pub fn orchestrator_domain(pid: u32) -> String {
    format!("temper_{pid}_e0_")
}

/// Files in /dev/shm of a domain, iceoryx2's persistent global_mgmt file excepted.
pub fn shm_left(prefix: &str) -> Vec<String> {
    std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|f| f.starts_with(prefix) && !f.ends_with("global_mgmt"))
        .collect()
}

/// Removes a domain's persistent global_mgmt file (the one file iceoryx2 keeps by design).
pub fn remove_global_mgmt(prefix: &str) {
    for e in std::fs::read_dir("/dev/shm").unwrap().flatten() {
        let f = e.file_name().to_string_lossy().into_owned();
        if f.starts_with(prefix) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// A short coin experiment file.
pub fn coin_experiment(
    dir: &Path,
    name: &str,
    episodes: u32,
    epsilon: &str,
    rigs_extra: &str,
) -> PathBuf {
    let text = format!(
        "name = \"{name}\"\nkind = \"coin\"\nseed = 7\n\n[coin]\nepisodes = {episodes}\nepsilon = {epsilon}\nseeds = 1\ngreedy_episodes = 3\n\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n{rigs_extra}"
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Journal lines as JSON values.
pub fn journal(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("journal.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Starts `temper run EXP --out OUT` (stdout discarded, stderr as given) and waits until a
/// process of `kind` (for `learner`: a run's, not a self-test) runs in its domain. Returns the
/// orchestrator, its domain and that pid.
pub fn start_run_until(exp: &Path, out: &Path, kind: &str, stderr: Stdio) -> (Guard, String, u32) {
    let mut cmd = temper();
    cmd.arg("run")
        .arg(exp)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(stderr);
    let orch = Guard::spawn(cmd);
    let domain = orchestrator_domain(orch.pid());
    let start = Instant::now();
    loop {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no {kind} started"
        );
        // A rig's self-test runs as a learner process too; a "learner" here is a run's.
        if let Some((pid, _)) = processes_with_arg(&domain).into_iter().find(|(_, a)| {
            a.iter().any(|x| x == kind) && !a.iter().any(|x| x.contains("\"kind\":\"self-test\""))
        }) {
            return (orch, domain, pid);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Rig actors started by hand in their own domain, stopped (SIGTERM) and checked on drop.
pub struct HandRig {
    pub domain: String,
    actors: Vec<Guard>,
}

impl HandRig {
    /// Starts `kinds` (each `(kind, config JSON)`) on rig0 in a fresh domain.
    pub fn start(tag: &str, kinds: &[(&str, &str)]) -> Self {
        let domain = format!("temper_{}_{tag}_", std::process::id());
        let actors = kinds
            .iter()
            .map(|(k, config)| {
                let mut cmd = temper();
                cmd.args([
                    "actor", k, "--domain", &domain, "--rig", "rig0", "--config", config,
                ]);
                Guard::spawn(cmd)
            })
            .collect();
        Self { domain, actors }
    }

    /// Stops every actor (SIGTERM), checks each exited cleanly and left no shared memory.
    pub fn stop(mut self) {
        for a in &self.actors {
            a.signal(libc::SIGTERM);
        }
        for a in &mut self.actors {
            let status = a.wait_for(Duration::from_secs(20));
            assert!(
                status.success(),
                "an actor failed to stop cleanly: {status:?}"
            );
        }
        assert_eq!(
            shm_left(&self.domain),
            Vec::<String>::new(),
            "shared memory left behind"
        );
        remove_global_mgmt(&self.domain);
    }
}
