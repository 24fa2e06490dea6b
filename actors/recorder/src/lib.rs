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

use std::sync::atomic::{AtomicI32, AtomicU64, AtomicUsize, Ordering};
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
/// The pause between two passes over the taps: well below the time a tap's queue (256
/// messages, 8 clouds) takes to fill.
const IDLE: Duration = Duration::from_millis(1);
/// Samples read in one pass from which the next pass follows at once (a burst may be filling
/// a queue).
const BUSY_PASS: usize = 32;
/// How often the files are flushed (a chunk ends, the counts are written).
const FLUSH_EVERY: Duration = Duration::from_secs(1);
/// Batches queued for the writer before the tapping thread waits for it.
const QUEUED_BATCHES: usize = 4096;
/// Bytes waiting for the writer beyond which it stops yielding to the rig.
const BEHIND: usize = 64 << 20;
/// Bytes waiting below which it yields again.
const CAUGHT_UP: usize = 8 << 20;
/// The age of the oldest batch waiting for the writer beyond which it stops yielding (what
/// a crash would lose stays near the flush interval).
const LATE: Duration = Duration::from_millis(250);
/// The age below which it yields again.
const ON_TIME: Duration = Duration::from_millis(50);

/// Runs the recorder of one rig until shutdown.
///
/// The tapping thread only copies each sample out of shared memory, at the normal priority:
/// a tap's queue is short, and a starved tapping thread would lose samples. The writer (views,
/// compression, the files) runs at `SCHED_IDLE` while it keeps up, so it takes only a core no
/// rig actor wants and a waking actor preempts it at once; it is raised to the normal
/// priority while more than [`BEHIND`] bytes, or a batch older than [`LATE`], wait for it,
/// and when the recorder stops. A busy machine never starves it. A rig placed on some CPUs
/// (`[[rigs]] cpus`) has its recorder on the others.
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    let cfg: RecorderConfig = args.parse_config()?;
    cfg.validate()?;
    let actor = Actor::start(ActorKind::Recorder, args)?;
    // Before the writer starts: it inherits the placement.
    away_from(&cfg.rig_cpus)?;
    let mut sources = topics::sources(&actor, |p| cfg.keeps_topic(p))?;
    let (tx, rx) = mpsc::sync_channel::<Vec<Captured>>(QUEUED_BATCHES);
    // What the writer has to tell the orchestrator (each run's file as the run leaves).
    let (told_tx, told) = mpsc::channel::<Report>();
    let mut reports = Reports::default();
    let mut backlog = Backlog::default();
    let writer_tid = Arc::new(AtomicI32::new(0));
    let rig = actor.rig().to_string();
    let writer = std::thread::Builder::new()
        .name("recorder-writer".into())
        .spawn({
            let (written, tid) = (backlog.written.clone(), writer_tid.clone());
            move || {
                tid.store(gettid(), Ordering::Relaxed);
                write_all(Recording::new(&rig, cfg), rx, &written, &told_tx)
            }
        })?;
    let mut writer_priority = Priority::of(writer_tid);
    let mut attached = vec![false; sources.len()];
    let mut pending: Vec<Captured> = Vec::new();
    let (mut looked, mut look_now) = (Instant::now(), true);
    loop {
        let last = actor.shutdown_requested();
        if look_now || looked.elapsed() >= ATTACH_EVERY {
            (looked, look_now) = (Instant::now(), false);
            for (s, a) in sources.iter_mut().zip(attached.iter_mut()) {
                if !*a {
                    *a = s.attach(&actor)?;
                    // Subscribing maps the service's memory (some 2 ms): one a pass, so the
                    // taps attached already are read in between, and the next pass goes on.
                    if *a {
                        look_now = true;
                        break;
                    }
                }
            }
        }
        // Everything sent before this pass began is read by its end (each tap is drained once
        // in the pass): that much goes to the writer, in send order, so a run's `Started`
        // comes before its first request whatever tap each was read from. The rest waits for
        // the next pass.
        let began = temper_runtime::now_ns();
        let before = pending.len();
        for s in &mut sources {
            s.drain(&mut pending)?;
        }
        let pass = pending.len() - before;
        pending.sort_by_key(|c| c.stamp_ns);
        let ready = pending.partition_point(|c| c.stamp_ns < began || last);
        if ready > 0 {
            let batch: Vec<Captured> = pending.drain(..ready).collect();
            let bytes: usize = batch.iter().map(|c| c.raw.len()).sum();
            let (waiting, oldest) = backlog.queued(bytes);
            if waiting > BEHIND || oldest > LATE {
                writer_priority.set(false);
            } else if waiting < CAUGHT_UP && oldest < ON_TIME {
                writer_priority.set(true);
            }
            if tx.send(batch).is_err() {
                return writer_stopped(&actor, &mut reports, writer);
            }
        }
        for report in told.try_iter() {
            reports.tell(&actor, &report);
        }
        // A failed write ends the writer: said at once, not with the next batch.
        if writer.is_finished() {
            return writer_stopped(&actor, &mut reports, writer);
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
    writer_priority.set(false);
    drop(tx);
    let joined = writer.join();
    // The last runs' files, told before the publisher goes (the orchestrator reads its
    // reports until every rig process has exited).
    let mut last_words = 0;
    for report in told.try_iter() {
        reports.tell(&actor, &report);
        last_words += 1;
    }
    let result = match joined {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => {
            // At the stage's end: the log says it; the orchestrator may be gone already.
            stopped(&actor, &mut reports, &e);
            last_words += 1;
            Ok(())
        }
        Err(_) => Err(anyhow::anyhow!("the recorder's writer thread panicked")),
    };
    if last_words > 0 {
        // Time for the orchestrator to read them while their publisher lives.
        std::thread::sleep(Duration::from_millis(100));
    }
    result
}

/// Moves this thread (and the threads it starts) off `rig_cpus`, onto the CPUs it may use
/// that the rig does not; stays put when there are none.
fn away_from(rig_cpus: &[usize]) -> anyhow::Result<()> {
    use temper_runtime::placement;
    if rig_cpus.is_empty() {
        return Ok(());
    }
    let others: Vec<usize> = placement::allowed_cpus()
        .into_iter()
        .filter(|c| !rig_cpus.contains(c))
        .collect();
    if others.is_empty() {
        tracing::info!("the rig has every CPU here: the recorder shares them");
        return Ok(());
    }
    let set = placement::cpu_set(&others)
        .map_err(|c| anyhow::anyhow!("cpu {c} is beyond what an affinity set holds"))?;
    placement::apply(&set)?;
    tracing::debug!(?others, "the recorder runs off the rig's CPUs");
    Ok(())
}

/// What waits for the writer, as the tapping thread sees it.
#[derive(Default)]
struct Backlog {
    /// Batches and bytes the writer has written (it counts them).
    written: Arc<Written>,
    /// Batches queued.
    queued: u64,
    /// Each waiting batch: its number and when it was queued.
    waiting: std::collections::VecDeque<(u64, Instant)>,
    /// Bytes queued.
    bytes: usize,
}

/// The writer's count of what it has written.
#[derive(Default)]
struct Written {
    batches: AtomicU64,
    bytes: AtomicUsize,
}

impl Backlog {
    /// A batch of `bytes` is queued; returns the bytes waiting and the oldest batch's age.
    fn queued(&mut self, bytes: usize) -> (usize, Duration) {
        self.queued += 1;
        self.bytes += bytes;
        let now = Instant::now();
        self.waiting.push_back((self.queued, now));
        let written = self.written.batches.load(Ordering::Relaxed);
        while self.waiting.front().is_some_and(|w| w.0 <= written) {
            self.waiting.pop_front();
        }
        let waiting = self.bytes - self.written.bytes.load(Ordering::Relaxed);
        let oldest = self.waiting.front().map_or(Duration::ZERO, |w| now - w.1);
        (waiting, oldest)
    }
}

/// The calling thread's id.
fn gettid() -> i32 {
    // SAFETY: gettid(2) has no preconditions.
    unsafe { libc::gettid() }
}

/// A thread's scheduling class: `SCHED_IDLE` (it runs only on a core nothing else wants) or
/// the normal one.
struct Priority {
    /// The thread's id (0 until it has started).
    tid: Arc<AtomicI32>,
    idle: bool,
}

impl Priority {
    /// A thread at the normal priority.
    fn of(tid: Arc<AtomicI32>) -> Self {
        Self { tid, idle: false }
    }

    fn set(&mut self, idle: bool) {
        let tid = self.tid.load(Ordering::Relaxed);
        if self.idle == idle || tid == 0 {
            return;
        }
        self.idle = idle;
        if let Err(e) = set_idle(tid, idle) {
            tracing::warn!("a recorder thread cannot change its priority: {e}");
        }
    }
}

/// Moves thread `tid` to `SCHED_IDLE` or back to `SCHED_OTHER`.
fn set_idle(tid: i32, idle: bool) -> std::io::Result<()> {
    let policy = if idle {
        libc::SCHED_IDLE
    } else {
        libc::SCHED_OTHER
    };
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: sched_setscheduler(2) on a thread of this process with a valid parameter; moving
    // between SCHED_OTHER and SCHED_IDLE needs no privilege.
    if unsafe { libc::sched_setscheduler(tid, policy, &param) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

/// The writer thread: takes batches until the tapping thread hangs up, flushing once a
/// second; finishes every file. Returns the first write error, which ends it.
fn write_all(
    mut rec: Recording,
    rx: mpsc::Receiver<Vec<Captured>>,
    written: &Written,
    told: &mpsc::Sender<Report>,
) -> Result<(), String> {
    let mut flushed = Instant::now();
    loop {
        match rx.recv_timeout(FLUSH_EVERY) {
            Ok(batch) => {
                let bytes: usize = batch.iter().map(|c| c.raw.len()).sum();
                rec.take(batch).map_err(|e| e.to_string())?;
                for report in rec.reports() {
                    let _ = told.send(report);
                }
                written.bytes.fetch_add(bytes, Ordering::Relaxed);
                written.batches.fetch_add(1, Ordering::Relaxed);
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

/// The writer ended before the stop (a write failed): says why, then idles until shutdown
/// (with `reports` kept open: a sample of a publisher gone before the orchestrator connected
/// to it would never arrive).
fn writer_stopped(
    actor: &Actor,
    reports: &mut Reports,
    writer: std::thread::JoinHandle<Result<(), String>>,
) -> anyhow::Result<()> {
    stopped(actor, reports, &writer_error(writer)?);
    idle_until_shutdown(actor)
}

fn writer_error(writer: std::thread::JoinHandle<Result<(), String>>) -> anyhow::Result<String> {
    match writer.join() {
        Ok(Err(e)) => Ok(e),
        Ok(Ok(())) => Ok("the writer ended early".into()),
        Err(_) => anyhow::bail!("the recorder's writer thread panicked"),
    }
}

/// The reports service of the orchestrator (or of the agent on this host, which passes them
/// on): it journals what the recorder tells it. Opened when first needed, without waiting
/// (the tapping thread must not stall); a recorder with no orchestrator logs instead.
#[derive(Default)]
struct Reports {
    tx: Option<ControlSender<ReportTopic>>,
}

impl Reports {
    /// Tells the orchestrator `report`; a failure is logged (the recording goes on).
    fn tell(&mut self, actor: &Actor, report: &Report) {
        if self.tx.is_none() {
            match ControlSender::<ReportTopic>::open(actor, Role::Connect(Duration::ZERO)) {
                Ok(tx) => self.tx = Some(tx),
                Err(e) => {
                    tracing::error!("the orchestrator was not told {report:?}: {e}");
                    return;
                }
            }
        }
        if let Some(Err(e)) = self.tx.as_ref().map(|tx| tx.send(report)) {
            tracing::error!("the orchestrator was not told {report:?}: {e}");
        }
    }
}

/// Says why the recording stopped: in the log, and to the orchestrator, which journals it.
fn stopped(actor: &Actor, reports: &mut Reports, why: &str) {
    tracing::error!(rig = actor.rig(), "recording stopped: {why}");
    let report = Report::RecordingStopped {
        rig: actor.rig().to_string(),
        reason: why.to_string(),
    };
    reports.tell(actor, &report);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_recorder_moves_off_the_rigs_cpus_and_stays_when_it_has_no_other() {
        let allowed = temper_runtime::placement::allowed_cpus();
        std::thread::spawn(move || {
            // The rig on every CPU: nowhere to go.
            away_from(&allowed).unwrap();
            assert_eq!(temper_runtime::placement::allowed_cpus(), allowed);
            if let [rig, rest @ ..] = allowed.as_slice()
                && !rest.is_empty()
            {
                away_from(&[*rig]).unwrap();
                assert_eq!(temper_runtime::placement::allowed_cpus(), rest);
            }
        })
        .join()
        .unwrap();
    }
}
