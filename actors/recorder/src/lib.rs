//! temper-recorder: a rig's recorder, an actor process of its own.
//!
//! It taps every service of its rig (`temper_runtime::tap`: read-only subscriptions that
//! never change how the rig behaves), copies each sample out of shared memory with its header,
//! and hands it to a writer thread, which sorts the messages into one MCAP file per learning
//! run (`<out>/recordings/<rig>/<run>.mcap`, see [`record`]). The copy is all the tapping
//! thread does, so the recorder keeps up with the loop; a sample it still missed shows as a
//! gap in its publisher's count and is counted as lost, never silently missing.
//!
//! A write that fails (a full disk) stops the recording: the recorder reports why to the
//! orchestrator, which journals it, and goes on heartbeating; the experiment goes on.
//!
//! `docs/recording.md` describes the channels and how a replay uses them.

#![warn(missing_docs)]

pub mod config;
pub mod record;
pub mod replay;
pub mod topics;

use std::sync::atomic::{AtomicI32, AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

use temper_protocol::control::{ActorKind, Report, ReportTopic};
use temper_runtime::channel::Role;
use temper_runtime::{Actor, ActorArgs, ControlSender};

pub use config::RecorderConfig;
use record::Recording;
use topics::Captured;

/// How often the recorder looks for services it has not tapped yet.
const ATTACH_EVERY: Duration = Duration::from_millis(20);
/// The pause between two passes over the taps: well below the time a tap's queue (64
/// messages, 8 clouds) takes to fill.
const IDLE: Duration = Duration::from_millis(1);
/// Samples read in one pass from which the next pass follows at once (a burst may be filling
/// a queue).
const BUSY_PASS: usize = 32;
/// How often the files are flushed (a chunk ends, the counts are written).
const FLUSH_EVERY: Duration = Duration::from_secs(1);
/// Batches queued for the writer before the tapping thread waits for it.
const QUEUED_BATCHES: usize = 4096;

/// Runs the recorder of one rig until shutdown.
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    let cfg: RecorderConfig = args.parse_config()?;
    cfg.validate()?;
    let actor = Actor::start(ActorKind::Recorder, args)?;
    let mut sources = topics::sources(&actor, |p| cfg.keeps_topic(p))?;
    let (tx, rx) = mpsc::sync_channel::<Vec<Captured>>(QUEUED_BATCHES);
    let backlog = Arc::new(AtomicUsize::new(0));
    let writer_tid = Arc::new(AtomicI32::new(0));
    let rig = actor.rig().to_string();
    let writer = std::thread::Builder::new()
        .name("recorder-writer".into())
        .spawn({
            let (backlog, tid) = (backlog.clone(), writer_tid.clone());
            move || {
                // SAFETY: gettid(2) has no preconditions.
                tid.store(unsafe { libc::gettid() }, Ordering::Relaxed);
                write_all(Recording::new(&rig, cfg), rx, &backlog)
            }
        })?;
    let mut priority = Priority {
        tid: writer_tid,
        idle: false,
    };
    let mut attached = vec![false; sources.len()];
    let mut looked = Instant::now() - ATTACH_EVERY;
    let mut writing = true;
    loop {
        let last = actor.shutdown_requested();
        if looked.elapsed() >= ATTACH_EVERY {
            looked = Instant::now();
            for (s, a) in sources.iter_mut().zip(attached.iter_mut()) {
                if !*a {
                    *a = s.attach(&actor)?;
                }
            }
        }
        let mut batch = Vec::new();
        for s in &mut sources {
            s.drain(&mut batch)?;
        }
        let pass = batch.len();
        if !batch.is_empty() && writing {
            // In send order, so a run's `Started` comes before its first request.
            batch.sort_by_key(|c| c.stamp_ns);
            priority.follow(backlog.fetch_add(1, Ordering::Relaxed) + 1);
            writing = tx.send(batch).is_ok();
            if !writing {
                // Kept open while idle: a sample of a publisher gone before the orchestrator
                // connected to it would never arrive.
                let _told = stopped(&actor, &writer_error(writer)?);
                return idle_until_shutdown(&actor);
            }
        }
        actor.heartbeat();
        if last {
            break;
        }
        // A pause after every pass that left every queue far from full: the recorder reads in
        // bursts, not a sample at a time, and keeps off the cores the loop is using.
        if pass < BUSY_PASS {
            std::thread::sleep(IDLE);
        }
    }
    // The rig stops: nothing to yield to any more, and the files must be finished in time.
    priority.set(false);
    drop(tx);
    match writer.join() {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => {
            // At the stage's end: the log says it; the orchestrator may be gone already.
            let _told = stopped(&actor, &e);
            std::thread::sleep(Duration::from_millis(100));
            Ok(())
        }
        Err(_) => anyhow::bail!("the recorder's writer thread panicked"),
    }
}

/// The writer's priority, set by the tapping thread (whose work is small, at the normal
/// priority): `SCHED_IDLE` while the writer keeps up, so it runs only on a core no rig actor
/// wants and a waking actor preempts it at once; the normal priority while more than
/// [`BEHIND`] batches wait, and when the recorder stops, so a busy machine never starves it.
struct Priority {
    /// The writer thread's id (0 until it has started).
    tid: Arc<AtomicI32>,
    idle: bool,
}

/// Batches waiting beyond which the writer stops yielding to the rig.
const BEHIND: usize = 256;
/// Batches waiting below which it yields again.
const CAUGHT_UP: usize = 16;

impl Priority {
    fn set(&mut self, idle: bool) {
        let tid = self.tid.load(Ordering::Relaxed);
        if self.idle == idle || tid == 0 {
            return;
        }
        self.idle = idle;
        let policy = if idle {
            libc::SCHED_IDLE
        } else {
            libc::SCHED_OTHER
        };
        let param = libc::sched_param { sched_priority: 0 };
        // SAFETY: sched_setscheduler(2) on a thread of this process with a valid parameter;
        // moving between SCHED_OTHER and SCHED_IDLE needs no privilege.
        if unsafe { libc::sched_setscheduler(tid, policy, &param) } != 0 {
            tracing::warn!(
                "the recorder's writer cannot change its priority: {}",
                std::io::Error::last_os_error()
            );
        }
    }

    /// Follows the backlog of `waiting` batches.
    fn follow(&mut self, waiting: usize) {
        if waiting > BEHIND {
            self.set(false);
        } else if waiting < CAUGHT_UP {
            self.set(true);
        }
    }
}

/// The writer thread: takes batches until the tapping thread hangs up, flushing once a
/// second; finishes every file. Returns the first write error, which ends it.
fn write_all(
    mut rec: Recording,
    rx: mpsc::Receiver<Vec<Captured>>,
    backlog: &AtomicUsize,
) -> Result<(), String> {
    let mut flushed = Instant::now();
    loop {
        match rx.recv_timeout(FLUSH_EVERY) {
            Ok(batch) => {
                backlog.fetch_sub(1, Ordering::Relaxed);
                rec.take(batch).map_err(|e| e.to_string())?;
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
        if flushed.elapsed() >= FLUSH_EVERY {
            flushed = Instant::now();
            rec.flush().map_err(|e| e.to_string())?;
        }
    }
    rec.finish().map_err(|e| e.to_string())
}

fn writer_error(writer: std::thread::JoinHandle<Result<(), String>>) -> anyhow::Result<String> {
    match writer.join() {
        Ok(Err(e)) => Ok(e),
        Ok(Ok(())) => Ok("the writer ended early".into()),
        Err(_) => anyhow::bail!("the recorder's writer thread panicked"),
    }
}

/// Says why the recording stopped: in the log, and to the orchestrator, which journals it.
/// Returns the sender, which must stay open until the orchestrator has read it.
fn stopped(actor: &Actor, why: &str) -> Option<ControlSender<ReportTopic>> {
    tracing::error!(rig = actor.rig(), "recording stopped: {why}");
    let report = Report::RecordingStopped {
        rig: actor.rig().to_string(),
        reason: why.to_string(),
    };
    let told = ControlSender::<ReportTopic>::open(actor, Role::Connect(Duration::from_secs(5)))
        .and_then(|tx| tx.send(&report).map(|_| tx));
    match told {
        Ok(tx) => Some(tx),
        Err(e) => {
            tracing::error!("the orchestrator was not told that the recording stopped: {e}");
            None
        }
    }
}

/// After a stopped recording: the rig's other actors go on, and so does the recorder's
/// heartbeat, until shutdown.
fn idle_until_shutdown(actor: &Actor) -> anyhow::Result<()> {
    while !actor.shutdown_requested() {
        actor.heartbeat();
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(())
}
