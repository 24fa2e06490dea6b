//! The peer process: the bench re-executes its own binary with [`PEER_ENV`] set, so every
//! two-process path is two real OS processes. The peer announces on stdout when it is ready;
//! it dies with its parent (`PR_SET_PDEATHSIG`), and [`PeerProcess`] kills it when dropped.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, ExitCode, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use crate::path::{Transport, WaitMode};
use crate::{BenchError, iox, placement, socket};

/// The environment variable that makes a process a peer; its value is a [`PeerRole`].
pub const PEER_ENV: &str = "TEMPER_BENCH_PEER";
const PARENT_ENV: &str = "TEMPER_BENCH_PARENT";
const PIN_ENV: &str = "TEMPER_BENCH_PIN_CPU";
const READY: &str = "TEMPER_BENCH_READY";
/// How long a peer may take to start and open its end.
const READY_TIMEOUT: Duration = Duration::from_secs(30);

/// What a peer process does: the echoing end of one path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PeerRole {
    /// The transport of the path.
    pub transport: Transport,
    /// How the peer waits.
    pub mode: WaitMode,
    /// The request size, bytes.
    pub size: usize,
    /// Where to meet: iceoryx2 domain prefix and service base (`prefix/base`), or a socket path.
    pub rendezvous: String,
}

impl PeerRole {
    /// `transport;mode;size;rendezvous`.
    pub fn encode(&self) -> String {
        format!(
            "{};{};{};{}",
            self.transport.code(),
            self.mode.encode(),
            self.size,
            self.rendezvous
        )
    }

    /// Parses [`PeerRole::encode`]'s form.
    pub fn decode(s: &str) -> Result<Self, BenchError> {
        let mut parts = s.splitn(4, ';');
        let mut next = |what: &str| {
            parts
                .next()
                .ok_or_else(|| BenchError::Option(format!("peer role `{s}` has no {what}")))
        };
        let transport = Transport::from_code(next("transport")?)?;
        let mode = WaitMode::decode(next("wait mode")?)?;
        let size_text = next("size")?;
        let size = size_text
            .parse()
            .map_err(|_| BenchError::Option(format!("peer role size `{size_text}`")))?;
        let rendezvous = next("rendezvous")?.to_string();
        Ok(Self {
            transport,
            mode,
            size,
            rendezvous,
        })
    }
}

/// Call first thing in `main`: when this process was started as a peer, serve its role and
/// return the exit code; otherwise `None`.
pub fn serve_if_peer() -> Option<ExitCode> {
    let spec = std::env::var(PEER_ENV).ok()?;
    Some(match serve(&spec) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("temper-bench peer ({spec}): {e}");
            ExitCode::FAILURE
        }
    })
}

fn serve(spec: &str) -> Result<(), BenchError> {
    die_with_parent()?;
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    if let Ok(cpu) = std::env::var(PIN_ENV) {
        let cpu = cpu
            .parse()
            .map_err(|_| BenchError::Option(format!("{PIN_ENV}=`{cpu}`")))?;
        placement::pin_current(cpu)?;
    }
    let role = PeerRole::decode(spec)?;
    match role.transport {
        Transport::Iceoryx2 | Transport::Iceoryx2Handoff => iox::serve(&role),
        Transport::UnixSocket => socket::serve_unix(&role),
        Transport::Udp => socket::serve_udp(&role),
        Transport::InProcess | Transport::TemperS1 | Transport::TemperS0(_) => {
            Err(BenchError::Option(format!(
                "`{}` has no self peer process",
                role.transport.name()
            )))
        }
    }
}

/// Asks the kernel to kill this process when its parent dies, and exits if it already has.
fn die_with_parent() -> Result<(), BenchError> {
    // SAFETY: prctl with PR_SET_PDEATHSIG takes a signal number and no pointers.
    if unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) } != 0 {
        return Err(BenchError::Io {
            what: "PR_SET_PDEATHSIG".into(),
            source: std::io::Error::last_os_error(),
        });
    }
    let expected: Option<u32> = std::env::var(PARENT_ENV).ok().and_then(|p| p.parse().ok());
    // SAFETY: getppid has no preconditions.
    let actual = unsafe { libc::getppid() } as u32;
    match expected {
        Some(p) if p != actual => Err(BenchError::Peer(format!(
            "parent {p} is gone before the peer started"
        ))),
        _ => Ok(()),
    }
}

/// Tells the parent that this peer's end is open; `info` travels with it (a bound address).
pub fn announce_ready(info: &str) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    // A parent that stopped reading is gone; the death signal ends this process then.
    let _ = writeln!(out, "{READY} {info}");
    let _ = out.flush();
}

/// A running peer process; killed (and reaped) when dropped.
pub struct PeerProcess {
    child: Child,
    info: String,
}

impl PeerProcess {
    /// Starts this binary again (same arguments) as the peer `role`, optionally pinned to
    /// `cpu`, and waits until it announces that it is ready.
    pub fn spawn(role: &PeerRole, cpu: Option<usize>) -> Result<Self, BenchError> {
        let exe = std::env::current_exe().map_err(BenchError::io("finding this executable"))?;
        let mut cmd = Command::new(&exe);
        cmd.args(std::env::args_os().skip(1))
            .env(PEER_ENV, role.encode())
            .env(PARENT_ENV, std::process::id().to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        match cpu {
            Some(c) => cmd.env(PIN_ENV, c.to_string()),
            None => cmd.env_remove(PIN_ENV),
        };
        let mut child = cmd
            .spawn()
            .map_err(BenchError::io(format!("starting {}", exe.display())))?;
        let stdout = child.stdout.take();
        let mut peer = Self {
            child,
            info: String::new(),
        };
        let stdout = stdout.ok_or_else(|| BenchError::Peer("no stdout pipe".into()))?;
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { return };
                if let Some(info) = line.strip_prefix(READY) {
                    let _ = tx.send(info.trim().to_string());
                }
            }
        });
        match rx.recv_timeout(READY_TIMEOUT) {
            Ok(info) => peer.info = info,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                return Err(BenchError::Peer(format!(
                    "`{}` not ready within {READY_TIMEOUT:?}",
                    role.encode()
                )));
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                let status = peer.child.wait().map(|s| s.to_string());
                return Err(BenchError::Peer(format!(
                    "`{}` exited before it was ready ({})",
                    role.encode(),
                    status.unwrap_or_else(|e| e.to_string())
                )));
            }
        }
        Ok(peer)
    }

    /// What the peer announced with its ready line.
    pub fn info(&self) -> &str {
        &self.info
    }

    /// Waits (up to 10 s) for the peer to exit after it was told to stop; a failed exit is
    /// an error.
    pub fn finish(mut self) -> Result<(), BenchError> {
        let start = Instant::now();
        loop {
            match self.child.try_wait() {
                Ok(Some(status)) if status.success() => return Ok(()),
                Ok(Some(status)) => {
                    return Err(BenchError::Peer(format!("exited with {status}")));
                }
                Ok(None) if start.elapsed() < Duration::from_secs(10) => {
                    std::thread::sleep(Duration::from_millis(2));
                }
                Ok(None) => return Err(BenchError::Peer("did not stop within 10 s".into())),
                Err(e) => return Err(BenchError::io("waiting for the peer")(e)),
            }
        }
    }
}

impl Drop for PeerProcess {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_role_round_trips_through_its_encoding() {
        let role = PeerRole {
            transport: Transport::Iceoryx2,
            mode: WaitMode::SpinThenBlock(Duration::from_micros(20)),
            size: 3_686_400,
            rendezvous: "temper_1_bench_/bench/3;odd".into(),
        };
        assert_eq!(PeerRole::decode(&role.encode()).unwrap(), role);
    }

    #[test]
    fn a_malformed_role_names_what_is_missing() {
        let e = PeerRole::decode("uds;block").unwrap_err().to_string();
        assert!(e.contains("size"), "{e}");
        assert!(PeerRole::decode("uds;block;many;/tmp/x").is_err());
    }
}
