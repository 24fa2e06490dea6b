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

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use temper_protocol::control::ActorKind;
use temper_runtime::{Actor, ActorArgs, Domain};

pub use script::{Script, Startup, Step};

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
    /// Ctrl-C came before the first pass ended.
    #[error("interrupted before the first pass ended")]
    Interrupted,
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

/// One pass that ended byte-identical.
#[derive(Debug, Clone, PartialEq)]
pub struct Pass {
    /// Its number, from 1.
    pub number: usize,
    /// Inputs fed.
    pub inputs: usize,
    /// Outputs compared.
    pub outputs: usize,
    /// How long it took.
    pub took: Duration,
    /// The recorded time from its first message to its last input (what `--rate` paces).
    pub recorded: Duration,
}

impl std::fmt::Display for Pass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "pass {}: byte-identical, {} outputs from {} inputs in {:.3} s (recorded: {:.3} s)",
            self.number,
            self.outputs,
            self.inputs,
            self.took.as_secs_f64(),
            self.recorded.as_secs_f64()
        )
    }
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

/// Replays `opts.actor` from `opts.file`; `each_pass` hears of every pass that ended
/// byte-identical. With `opts.repeat` it goes on until Ctrl-C (a pass cut short by it is not
/// counted) or a difference.
pub fn replay(
    opts: &ReplayOptions,
    each_pass: &mut dyn FnMut(&Pass),
) -> Result<Outcome, ReplayError> {
    let recording =
        temper_recording::read(&opts.file).map_err(|e| ReplayError::Recording(e.to_string()))?;
    let script = Script::plan(&recording, opts.actor)?;
    let domain = Domain::for_this_process("replay").map_err(|e| ReplayError::Ipc(e.to_string()))?;
    let _ = domain.remove_leftovers();
    let result = run_passes(opts, &script, &domain, each_pass);
    let _ = domain.remove_leftovers();
    result
}

fn run_passes(
    opts: &ReplayOptions,
    script: &Script,
    domain: &Domain,
    each_pass: &mut dyn FnMut(&Pass),
) -> Result<Outcome, ReplayError> {
    let args = ActorArgs::new(domain.prefix(), &script.rig);
    let node =
        Actor::start(ActorKind::Recorder, &args).map_err(|e| ReplayError::Ipc(e.to_string()))?;
    // What `--rate` paces: from the first message to the last input.
    let last_input = script.steps.iter().rev().find(|s| s.input);
    let recorded = match (script.steps.first(), last_input) {
        (Some(a), Some(b)) => Duration::from_nanos(b.publish_ns.saturating_sub(a.publish_ns)),
        _ => Duration::ZERO,
    };
    let mut last: Option<Pass> = None;
    loop {
        let started = Instant::now();
        let outcome = one_pass(opts, script, &node, domain)?;
        match outcome {
            Some(Outcome::Identical {
                inputs, outputs, ..
            }) => {
                let pass = Pass {
                    number: last.as_ref().map_or(1, |p| p.number + 1),
                    inputs,
                    outputs,
                    took: started.elapsed(),
                    recorded,
                };
                each_pass(&pass);
                last = Some(pass);
                if opts.repeat && !node.shutdown_requested() {
                    continue;
                }
            }
            Some(differs) => return Ok(differs),
            // Cut short by Ctrl-C.
            None => {}
        }
        return match last {
            Some(p) => Ok(Outcome::Identical {
                inputs: p.inputs,
                outputs: p.outputs,
                passes: p.number,
            }),
            None => Err(ReplayError::Interrupted),
        };
    }
}

/// Answers the actor's start-up reads until it serves `startup.serves`; false when Ctrl-C
/// came first.
fn answer_startup(
    startup: &Startup,
    ports: &[Box<dyn ports::Port>],
    node: &Actor,
    actor: &mut ActorProcess,
    timeout: Duration,
) -> Result<bool, ReplayError> {
    let waited = Instant::now();
    loop {
        if let Some(read) = ports[startup.request].recv()? {
            ports[startup.reply].send(&startup.raw, Some(read.seq))?;
        }
        let last_try = waited.elapsed() >= timeout;
        let wait = if last_try {
            timeout
        } else {
            Duration::from_millis(5)
        };
        match ports[startup.serves].wait_ready(node, wait) {
            Ok(()) => return Ok(true),
            Err(e) if last_try => return Err(e),
            Err(_) => {}
        }
        actor.check()?;
        if node.shutdown_requested() {
            return Ok(false);
        }
    }
}

/// One pass over the script; `None` when Ctrl-C cut it short.
fn one_pass(
    opts: &ReplayOptions,
    script: &Script,
    node: &Actor,
    domain: &Domain,
) -> Result<Option<Outcome>, ReplayError> {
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
    // Per request port: each recorded `seq` and the replayed one (see `Script::echoes`).
    let mut seqs: HashMap<usize, HashMap<u64, u64>> = HashMap::new();
    let request_of = |reply: usize| script.echoes.iter().find(|e| e.0 == reply).map(|e| e.1);
    let is_request = |port: usize| script.echoes.iter().any(|e| e.1 == port);
    if let Some(startup) = &script.startup {
        if !answer_startup(startup, &ports, node, &mut actor, opts.timeout)? {
            return Ok(None);
        }
        ready[startup.serves] = true;
    }
    for step in &script.steps {
        let port = &ports[step.port];
        if node.shutdown_requested() {
            return Ok(None);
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
            let seq = match request_of(step.port) {
                Some(request) => {
                    let recorded = port.recorded(&step.raw)?.seq;
                    seqs.get(&request).and_then(|m| m.get(&recorded)).copied()
                }
                None => None,
            };
            port.send(&step.raw, seq)?;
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
            if node.shutdown_requested() {
                return Ok(None);
            }
            if waited.elapsed() >= opts.timeout {
                return Ok(Some(Outcome::Differs(Difference {
                    topic: port.path().to_string(),
                    index,
                    trace_id: recorded.trace_id,
                    fields: vec![format!(
                        "missing: the actor sent nothing within {:?}",
                        opts.timeout
                    )],
                })));
            }
            node.heartbeat();
            std::thread::sleep(Duration::from_micros(100));
        };
        outputs += 1;
        let (recorded, replayed) = if is_request(step.port) {
            seqs.entry(step.port)
                .or_default()
                .insert(recorded.seq, replayed.seq);
            (recorded.without_seq(), replayed.without_seq())
        } else {
            (recorded, replayed)
        };
        if replayed.bytes != recorded.bytes {
            return Ok(Some(Outcome::Differs(Difference {
                topic: port.path().to_string(),
                index,
                trace_id: recorded.trace_id,
                fields: diff::fields(&recorded.json, &replayed.json, 8),
            })));
        }
    }
    // Anything more the actor sends is a message the recording does not have.
    std::thread::sleep(Duration::from_millis(200));
    for (i, port) in ports.iter().enumerate() {
        if let Some(extra) = port.recv()? {
            return Ok(Some(Outcome::Differs(Difference {
                topic: port.path().to_string(),
                index: seen[i],
                trace_id: extra.trace_id,
                fields: vec!["extra: the recording has no such message".into()],
            })));
        }
    }
    actor.stop();
    Ok(Some(Outcome::Identical {
        inputs,
        outputs,
        passes: 1,
    }))
}
