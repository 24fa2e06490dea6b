//! `temper replay FILE --actor KIND`: one actor, started as a real process of the same binary
//! in a fresh domain, fed its recorded inputs in recorded order through the services it uses
//! live, and each of its outputs compared with the recorded one.
//!
//! The replay walks the recording's messages of the actor's services in send order: an input
//! is sent, an output is awaited and compared in comparable form ([`ports`]). So an output is
//! compared against the inputs that came before it, whatever the actor's own pace. The
//! actor's configuration and every seed come from the recording (its metadata and the
//! messages' trace ids); nothing it decides depends on the wall clock, which only bounds its
//! waits. A recording with a gap in a channel the replay uses is refused before the actor
//! starts: the actor would be fed other inputs than it had.

pub mod diff;
pub mod into;
pub mod ports;
mod script;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use temper_protocol::control::ActorKind;
use temper_runtime::{Actor, ActorArgs, Domain};

pub use script::{Script, Step};

/// Why a replay could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The file cannot be read, or lacks what the replay needs.
    #[error("{0}")]
    Recording(String),
    /// A gap in a recorded channel's sequence numbers.
    #[error(
        "`{topic}` skips from message {after} to {next} ({} missing: lost while recording, or cut out); a replay would feed the actor other inputs than it had, so none is started",
        next - after - 1
    )]
    Gap {
        /// The channel.
        topic: String,
        /// The sequence number before the gap.
        after: u32,
        /// The one after it.
        next: u32,
    },
    /// This actor cannot be replayed from this recording.
    #[error("{0}")]
    Unsupported(String),
    /// Shared memory or a service failed.
    #[error("replay channels: {0}")]
    Ipc(String),
    /// The actor process failed.
    #[error("the {kind} under replay: {problem}")]
    Actor {
        /// The actor.
        kind: ActorKind,
        /// What happened.
        problem: String,
    },
}

/// How to replay.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// The recording.
    pub file: PathBuf,
    /// The actor to replay.
    pub actor: ActorKind,
    /// 1 = the recorded pace, 2 = twice as fast, 0 = as fast as the actor answers.
    pub rate: f64,
    /// Replay again and again, until Ctrl-C.
    pub repeat: bool,
    /// The `temper` binary to start the actor with.
    pub exe: PathBuf,
    /// The longest wait for one output.
    pub timeout: Duration,
}

/// The first output that differs from the recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// The channel.
    pub topic: String,
    /// Which of its messages (0-based, in this pass).
    pub index: usize,
    /// Its trace id (the trial or episode seed).
    pub trace_id: u64,
    /// The fields that differ: `path: recorded → replayed`.
    pub fields: Vec<String>,
}

/// What a replay found.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Every output was byte for byte the recorded one.
    Identical {
        /// Inputs fed per pass.
        inputs: usize,
        /// Outputs compared per pass.
        outputs: usize,
        /// Passes made.
        passes: usize,
    },
    /// An output differed (or was missing, or extra).
    Differs(Difference),
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Outcome::Identical {
                inputs,
                outputs,
                passes,
            } => write!(
                f,
                "byte-identical: {outputs} outputs from {inputs} recorded inputs, {passes} pass(es)"
            ),
            Outcome::Differs(d) => {
                writeln!(
                    f,
                    "differs: `{}` message {} (trace {}):",
                    d.topic, d.index, d.trace_id
                )?;
                for field in &d.fields {
                    writeln!(f, "  {field}")?;
                }
                Ok(())
            }
        }
    }
}

/// A child actor that is stopped (SIGTERM, then SIGKILL) and reaped when dropped.
struct ActorProcess {
    kind: ActorKind,
    child: Child,
}

impl ActorProcess {
    fn start(
        exe: &Path,
        kind: ActorKind,
        domain: &str,
        rig: &str,
        config: &str,
    ) -> Result<Self, ReplayError> {
        let child = Command::new(exe)
            .args([
                "actor",
                kind.name(),
                "--domain",
                domain,
                "--rig",
                rig,
                "--config",
                config,
            ])
            .stdin(Stdio::null())
            .spawn()
            .map_err(|e| ReplayError::Actor {
                kind,
                problem: format!("cannot start {}: {e}", exe.display()),
            })?;
        Ok(Self { kind, child })
    }

    /// An error if the process has ended.
    fn check(&mut self) -> Result<(), ReplayError> {
        match self.child.try_wait() {
            Ok(None) => Ok(()),
            Ok(Some(status)) => Err(ReplayError::Actor {
                kind: self.kind,
                problem: format!("exited ({status}) before the replay's end"),
            }),
            Err(e) => Err(ReplayError::Actor {
                kind: self.kind,
                problem: e.to_string(),
            }),
        }
    }

    fn stop(&mut self) {
        // SAFETY: kill() on our own, not yet reaped child.
        unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(5) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for ActorProcess {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Replays `opts.actor` from `opts.file`.
pub fn replay(opts: &ReplayOptions) -> Result<Outcome, ReplayError> {
    let recording =
        temper_recording::read(&opts.file).map_err(|e| ReplayError::Recording(e.to_string()))?;
    let script = Script::plan(&recording, opts.actor)?;
    let domain = Domain::for_this_process("replay").map_err(|e| ReplayError::Ipc(e.to_string()))?;
    let _ = domain.remove_leftovers();
    let result = run_passes(opts, &script, &domain);
    let _ = domain.remove_leftovers();
    result
}

fn run_passes(
    opts: &ReplayOptions,
    script: &Script,
    domain: &Domain,
) -> Result<Outcome, ReplayError> {
    let args = ActorArgs::new(domain.prefix(), &script.rig);
    let node =
        Actor::start(ActorKind::Recorder, &args).map_err(|e| ReplayError::Ipc(e.to_string()))?;
    let mut passes = 0;
    loop {
        let outcome = one_pass(opts, script, &node, domain)?;
        passes += 1;
        match outcome {
            Outcome::Identical {
                inputs, outputs, ..
            } => {
                if !opts.repeat || node.shutdown_requested() {
                    return Ok(Outcome::Identical {
                        inputs,
                        outputs,
                        passes,
                    });
                }
            }
            differs => return Ok(differs),
        }
    }
}

fn one_pass(
    opts: &ReplayOptions,
    script: &Script,
    node: &Actor,
    domain: &Domain,
) -> Result<Outcome, ReplayError> {
    let ports = script.open_ports(node)?;
    let mut actor = ActorProcess::start(
        &opts.exe,
        opts.actor,
        domain.prefix(),
        &script.rig,
        &script.config,
    )?;
    let mut ready = vec![false; ports.len()];
    let mut seen = vec![0usize; ports.len()];
    let (mut inputs, mut outputs) = (0, 0);
    let start = Instant::now();
    let first_ns = script.steps.first().map_or(0, |s| s.publish_ns);
    for step in &script.steps {
        let port = &ports[step.port];
        if node.shutdown_requested() {
            break;
        }
        if step.input {
            if !ready[step.port] {
                port.wait_ready(node, opts.timeout)?;
                ready[step.port] = true;
            }
            if opts.rate > 0.0 {
                let due =
                    Duration::from_nanos(((step.publish_ns - first_ns) as f64 / opts.rate) as u64);
                if let Some(wait) = due.checked_sub(start.elapsed()) {
                    std::thread::sleep(wait);
                }
            }
            port.send(&step.raw)?;
            inputs += 1;
            continue;
        }
        let recorded = port.recorded(&step.raw)?;
        let index = seen[step.port];
        seen[step.port] += 1;
        let waited = Instant::now();
        let replayed = loop {
            if let Some(m) = port.recv()? {
                break m;
            }
            actor.check()?;
            if waited.elapsed() >= opts.timeout || node.shutdown_requested() {
                return Ok(Outcome::Differs(Difference {
                    topic: port.path().to_string(),
                    index,
                    trace_id: recorded.trace_id,
                    fields: vec![format!(
                        "missing: the actor sent nothing within {:?}",
                        opts.timeout
                    )],
                }));
            }
            node.heartbeat();
            std::thread::sleep(Duration::from_micros(100));
        };
        outputs += 1;
        if replayed.bytes != recorded.bytes {
            return Ok(Outcome::Differs(Difference {
                topic: port.path().to_string(),
                index,
                trace_id: recorded.trace_id,
                fields: diff::fields(&recorded.json, &replayed.json, 8),
            }));
        }
    }
    // Anything more the actor sends is a message the recording does not have.
    std::thread::sleep(Duration::from_millis(200));
    for (i, port) in ports.iter().enumerate() {
        if let Some(extra) = port.recv()? {
            return Ok(Outcome::Differs(Difference {
                topic: port.path().to_string(),
                index: seen[i],
                trace_id: extra.trace_id,
                fields: vec!["extra: the recording has no such message".into()],
            }));
        }
    }
    actor.stop();
    Ok(Outcome::Identical {
        inputs,
        outputs,
        passes: 1,
    })
}
