//! One experiment run: the rig processes, the learners on a first-come schedule, supervision,
//! the journal, and the outputs.

use std::collections::{HashSet, VecDeque};
use std::path::{Path, PathBuf};
use std::process::ExitStatus;
use std::time::Duration;

use temper_protocol::PROTOCOL_VERSION;
use temper_protocol::control::{ActorKind, Phase, Report};
use temper_protocol::s0_record::TrialRecord;
use temper_runtime::Domain;
use tokio::signal::unix::{SignalKind, signal};
use tokio::sync::mpsc;

use crate::control_plane::{ControlPlane, Inbound};
use crate::experiment::{Experiment, ExperimentKind, Restart};
use crate::journal::{Event, JOURNAL_FILE, Journal};
use crate::processes::{Processes, Purpose, describe_status};
use crate::rig_pool::{Fault, RigPool, wait_dead};
use crate::rig_setup;
use crate::runs::{self, Planned};

/// How an experiment run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// Every run finished.
    Complete,
    /// A process failed; the message says which and how.
    Failed(String),
    /// SIGINT or SIGTERM.
    Interrupted,
}

/// Removes the iceoryx2 leftovers of temper runs whose orchestrator is gone (a crash or a
/// kill -9). Returns the number of files removed.
pub fn clean_stale_domains() -> usize {
    let mut removed = 0;
    for d in Domain::all_on_host() {
        let Some(pid) = d.owner_pid() else { continue };
        if pid == std::process::id() || temper_runtime::domain::process_alive(pid) {
            continue;
        }
        match d.remove_leftovers() {
            Ok(n) => {
                if n > 0 {
                    tracing::info!(
                        "removed {n} leftover file(s) of crashed run domain {}",
                        d.prefix()
                    );
                }
                removed += n;
            }
            Err(e) => tracing::warn!("cannot clean leftovers of domain {}: {e}", d.prefix()),
        }
    }
    removed
}

struct RunState {
    spec: Planned,
    rig: Option<String>,
    /// Process-table id of its current learner.
    learner: Option<usize>,
    /// Attempts aborted by a fault.
    aborted: u32,
    finished_report: bool,
    /// When its learner exited cleanly.
    exited_at: Option<tokio::time::Instant>,
    done: bool,
}

/// Runs `exp` with outputs in `out`; returns how it ended. With `resume`, `out` holds the
/// journal of an earlier start: its finished runs are skipped, unfinished ones run again from
/// their seed (records already journaled are not journaled twice), and runs the grid gained
/// are added. The journal and (for the runs that finished) the summary, figures and report
/// are written whatever the outcome.
pub async fn run(exp: &Experiment, out: &Path, resume: bool) -> anyhow::Result<Outcome> {
    clean_stale_domains();
    std::fs::create_dir_all(out)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    let earlier = if resume {
        Some(crate::resume::earlier(exp, out)?)
    } else if out.join(JOURNAL_FILE).exists() {
        anyhow::bail!(
            "{} already holds a journal: resume it (--resume {}), choose another output folder \
             (--out) or remove it",
            out.display(),
            out.display()
        );
    } else {
        None
    };
    std::fs::write(out.join("experiment.toml"), toml::to_string(exp)?)?;
    let plan = runs::plan_all(exp);
    let mut journal = Journal::open(out)?;
    let mut seen = Seen::new();
    let mut finished_before = HashSet::new();
    match earlier {
        Some(e) => {
            let finished = plan
                .iter()
                .filter(|p| e.finished.contains(p.run_id()))
                .count();
            journal.append(&Event::ExperimentResumed {
                runs: plan.len(),
                finished,
                torn_bytes: e.torn_bytes,
            })?;
            println!(
                "temper: resuming {}: {finished} of {} runs finished before, {} to run",
                out.display(),
                plan.len(),
                plan.len() - finished
            );
            seen = e.seen;
            finished_before = e.finished;
        }
        None => journal.append(&Event::ExperimentStarted {
            name: exp.name.clone(),
            seed: exp.seed,
            runs: plan.len(),
            protocol_version: PROTOCOL_VERSION,
            temper_version: env!("CARGO_PKG_VERSION").into(),
        })?,
    }
    journal.sync()?;

    static RUN_COUNTER: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let tag = format!(
        "e{}",
        RUN_COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
    );
    let domain = Domain::for_this_process(&tag)?;
    let (in_tx, mut inbound) = mpsc::unbounded_channel();
    let control = ControlPlane::start(domain.prefix(), in_tx)?;
    let (exit_tx, mut exits) = mpsc::unbounded_channel::<(usize, ExitStatus)>();
    let mut procs = Processes::new(domain.prefix(), exit_tx);
    let mut runs: Vec<RunState> = plan
        .iter()
        .map(|s| RunState {
            spec: s.clone(),
            rig: None,
            learner: None,
            aborted: 0,
            finished_report: false,
            exited_at: None,
            done: finished_before.contains(s.run_id()),
        })
        .collect();

    let mut outcome = Outcome::Complete;
    // One phase per kind, in the file's order: its rigs start, its runs go, its rigs stop.
    for kind in exp.kinds() {
        let stage = Stage {
            kind,
            out,
            runs: (0..runs.len())
                .filter(|&i| runs[i].spec.kind() == kind && !runs[i].done)
                .collect(),
        };
        let io = Io {
            procs: &mut procs,
            seen: &mut seen,
            journal: &mut journal,
            inbound: &mut inbound,
            exits: &mut exits,
        };
        outcome = match supervise(exp, &stage, &mut runs, io).await {
            Ok(o) => o,
            Err(e) => Outcome::Failed(format!("{e:#}")),
        };
        procs
            .stop_all(&mut exits, Duration::from_secs_f64(exp.timeouts.stop_s))
            .await;
        if outcome != Outcome::Complete {
            break;
        }
    }
    procs
        .stop_all(&mut exits, Duration::from_secs_f64(exp.timeouts.stop_s))
        .await;
    // The control plane forwards what was still queued when it stops: episodes that finished
    // while the experiment was stopping are journaled too, never dropped.
    control.stop()?;
    while let Ok(msg) = inbound.try_recv() {
        if let Inbound::Report(report) = msg {
            journal_record(&runs, &mut seen, &mut journal, report)?;
        }
    }
    let finished = runs.iter().filter(|r| r.done).count();
    journal.append(&Event::ExperimentEnded {
        status: match &outcome {
            Outcome::Complete => "complete".into(),
            Outcome::Failed(m) => format!("failed: {m}"),
            Outcome::Interrupted => "interrupted".into(),
        },
        runs_finished: finished,
    })?;
    journal.sync()?;
    if let Err(e) = domain.remove_leftovers() {
        tracing::warn!("cannot clean domain {}: {e}", domain.prefix());
    }
    let left = domain.shm_segments();
    if !left.is_empty() {
        tracing::warn!(
            "{} shared-memory file(s) of {} left in /dev/shm: {left:?}",
            left.len(),
            domain.prefix()
        );
    }
    Ok(outcome)
}

/// How long a cleanly exited learner's `Finished` report may lag behind its exit.
const EXIT_GRACE: Duration = Duration::from_secs(5);

/// Records journaled so far: (run id, what, index) with what = 0 training, 1 greedy, 2 trial.
pub(crate) type Seen = HashSet<(String, u8, u32)>;

/// Journals an episode or trial record once; a duplicate or a record of an unknown run is
/// reported, not written. Other reports are ignored here.
fn journal_record(
    runs: &[RunState],
    seen: &mut Seen,
    journal: &mut Journal,
    report: Report,
) -> std::io::Result<()> {
    let (run_id, key) = match &report {
        Report::Episode(r) => (
            r.run_id.clone(),
            (u8::from(r.phase == Phase::Greedy), r.episode),
        ),
        Report::Trial { run_id, record } => (run_id.clone(), (2, record.trial)),
        Report::Started { .. } | Report::Finished { .. } => return Ok(()),
    };
    let Some(state) = runs.iter().find(|r| r.spec.run_id() == run_id) else {
        tracing::warn!("record of unknown run {run_id}: ignored");
        return Ok(());
    };
    if !seen.insert((run_id.clone(), key.0, key.1)) {
        tracing::warn!(
            "duplicate record {} of run {run_id}: not journaled twice",
            key.1
        );
        return Ok(());
    }
    let rig = state.rig.clone().unwrap_or_default();
    match report {
        Report::Episode(record) => journal.append(&Event::Episode { rig, record }),
        Report::Trial { run_id, record } => journal.append(&trial_event(rig, run_id, record)),
        Report::Started { .. } | Report::Finished { .. } => Ok(()),
    }
}

fn trial_event(rig: String, run_id: String, record: TrialRecord) -> Event {
    Event::Trial {
        rig,
        run_id,
        record,
    }
}

/// One kind's part of the experiment.
struct Stage<'a> {
    kind: ExperimentKind,
    out: &'a Path,
    /// Indices into the runs, in plan order.
    runs: Vec<usize>,
}

/// What supervision reads and writes.
struct Io<'a> {
    procs: &'a mut Processes,
    seen: &'a mut Seen,
    journal: &'a mut Journal,
    inbound: &'a mut mpsc::UnboundedReceiver<Inbound>,
    exits: &'a mut mpsc::UnboundedReceiver<(usize, ExitStatus)>,
}

/// The rig actors of `kind` for `rig`.
fn rig_actors(
    exp: &Experiment,
    kind: ExperimentKind,
    rig: &crate::experiment::RigSpec,
    out: &Path,
) -> anyhow::Result<Vec<(ActorKind, String)>> {
    match kind {
        ExperimentKind::Coin => rig_setup::rig_actor_configs(rig, &exp.timeouts),
        ExperimentKind::Graspability => {
            let g = exp.graspability_settings();
            let fixtures = rig_setup::fixtures_dir(&g, out)?;
            rig_setup::s0_rig_actor_configs(rig, &exp.timeouts, &g, &fixtures)
        }
    }
}

/// The learner configuration of `spec`.
fn learner_config(exp: &Experiment, spec: &Planned) -> anyhow::Result<String> {
    match spec {
        Planned::Coin(s) => rig_setup::learner_config(
            s,
            exp.coin_settings(),
            &exp.timeouts,
            rig_setup::camera_wait_s(&exp.rigs),
        ),
        Planned::Graspability(s) => {
            rig_setup::s0_learner_config(s, &exp.graspability_settings(), &exp.timeouts)
        }
    }
}

async fn supervise(
    exp: &Experiment,
    stage: &Stage<'_>,
    runs: &mut [RunState],
    io: Io<'_>,
) -> anyhow::Result<Outcome> {
    let Io {
        procs,
        seen,
        journal,
        inbound,
        exits,
    } = io;
    let mut sigint = signal(SignalKind::interrupt())?;
    let mut sigterm = signal(SignalKind::terminate())?;
    if stage.runs.is_empty() {
        return Ok(Outcome::Complete);
    }
    let mut pool = RigPool::default();
    for rig in &exp.rigs {
        let ids = spawn_rig(exp, stage, rig, &rig.id, procs)?;
        pool.add(&rig.id, ids);
    }
    let mut queue: VecDeque<usize> = stage.runs.iter().copied().collect();
    let total = stage.runs.len();
    let mut finished = 0usize;
    let activity = Duration::from_secs_f64(exp.timeouts.activity_s);
    let mut activity_check = tokio::time::interval(Duration::from_secs(1));
    loop {
        // First-come scheduling: the next queued run takes the next free rig.
        while let (Some(&run), true) = (queue.front(), pool.has_free()) {
            let Some(rig) = pool.take() else { break };
            queue.pop_front();
            let spec = &runs[run].spec;
            let config = learner_config(exp, spec)?;
            let id = procs
                .spawn(
                    ActorKind::Learner,
                    &pool.instance(&rig),
                    &config,
                    Purpose::Learner {
                        run,
                        rig: rig.clone(),
                    },
                )?
                .id;
            runs[run].learner = Some(id);
            journal.append(&Event::RunStarted {
                run_id: spec.run_id().to_string(),
                setting: spec.setting(),
                seed_index: spec.seed_index(),
                rig: rig.clone(),
            })?;
            runs[run].rig = Some(rig);
        }
        if finished == total {
            return Ok(Outcome::Complete);
        }
        // A learner that exited cleanly must have reported its end within the grace time.
        let waiting_end = runs
            .iter()
            .filter(|r| !r.finished_report)
            .filter_map(|r| r.exited_at)
            .min();
        let grace_deadline = waiting_end.map(|t| t + EXIT_GRACE);
        tokio::select! {
            // Signals first: on Ctrl-C the children see SIGINT too, and their exits must not be
            // mistaken for failures.
            biased;
            _ = sigint.recv() => return Ok(Outcome::Interrupted),
            _ = sigterm.recv() => return Ok(Outcome::Interrupted),
            Some((id, status)) = exits.recv() => {
                let p = procs.exited(id, status).clone();
                let never = exp.supervision.restart == Restart::Never;
                let failed = |journal: &mut Journal| -> anyhow::Result<String> {
                    journal.append(&Event::ActorFailed {
                        kind: p.kind.name().into(),
                        rig: p.scope().into(),
                        pid: p.pid,
                        status: describe_status(&status),
                    })?;
                    Ok(format!("{} exited with {}", p.describe(), describe_status(&status)))
                };
                match &p.purpose {
                    Purpose::Learner { run, .. } if runs[*run].learner != Some(id) => {}
                    Purpose::Learner { run, .. } if status.success() => {
                        runs[*run].exited_at = Some(tokio::time::Instant::now());
                    }
                    Purpose::Learner { run, rig } => {
                        let why = failed(journal)?;
                        if never {
                            return Ok(Outcome::Failed(why));
                        }
                        if let Some(o) = abort(exp, runs, *run, &why, journal, &mut queue)? {
                            return Ok(o);
                        }
                        pool.release(rig);
                    }
                    Purpose::Rig(rig) => {
                        if pool.rig_of(id).is_none() {
                            continue; // an actor of an earlier start, killed with its rig
                        }
                        let why = failed(journal)?;
                        if never {
                            return Ok(Outcome::Failed(why));
                        }
                        // The run on this rig is aborted: its learner goes too.
                        if let Some(run) = (0..runs.len()).find(|&i| {
                            runs[i].rig.as_deref() == Some(rig.as_str())
                                && !runs[i].done
                                && !runs[i].finished_report
                                && runs[i].learner.is_some()
                        }) {
                            if let Some(l) = runs[run].learner {
                                procs.signal(l, libc::SIGKILL);
                            }
                            if let Some(o) = abort(exp, runs, run, &why, journal, &mut queue)? {
                                return Ok(o);
                            }
                        }
                        let old: Vec<u32> = procs
                            .running()
                            .filter(|q| matches!(&q.purpose, Purpose::Rig(r) if r == rig))
                            .map(|q| q.pid)
                            .collect();
                        match pool.fault(rig, procs, exp.supervision.max_restarts) {
                            Fault::Quarantined => {
                                journal.append(&Event::RigQuarantined {
                                    rig: rig.clone(),
                                    reason: why.clone(),
                                })?;
                                eprintln!("temper: {rig} quarantined: {why}");
                                if pool.usable() == 0 {
                                    return Ok(Outcome::Failed(format!(
                                        "every rig is quarantined; the last: {why}"
                                    )));
                                }
                            }
                            Fault::Restart(n) => {
                                wait_dead(&old, Duration::from_secs(5)).await;
                                let backoff = exp.supervision.backoff_s * f64::from(1u32 << (n - 1).min(6));
                                tokio::time::sleep(Duration::from_secs_f64(backoff)).await;
                                let spec = exp.rigs.iter().find(|r| &r.id == rig).expect("a rig of the experiment");
                                let ids = spawn_rig(exp, stage, spec, &pool.instance(rig), procs)?;
                                pool.add(rig, ids);
                                journal.append(&Event::RigRestarted {
                                    rig: rig.clone(),
                                    restarts: n,
                                    reason: why.clone(),
                                })?;
                                tracing::warn!("{rig} restarted ({n}): {why}");
                            }
                        }
                    }
                }
            }
            Some(msg) = inbound.recv() => match msg {
                Inbound::Report(r @ (Report::Episode(_) | Report::Trial { .. })) => journal_record(runs, seen, journal, r)?,
                Inbound::Report(Report::Started { run_id, pid }) => tracing::debug!("run {run_id} started (pid {pid})"),
                Inbound::Report(Report::Finished { run_id, episodes }) => {
                    if let Some(i) = runs.iter().position(|r| r.spec.run_id() == run_id) {
                        runs[i].finished_report = true;
                        journal.append(&Event::RunFinished { run_id: run_id.clone(), episodes })?;
                        journal.sync()?;
                        // Journaled and synced: release the learner (it waits for this, so its
                        // reports cannot be lost to an early exit).
                        procs.signal_learner(i, libc::SIGTERM);
                    }
                }
                Inbound::Heartbeat(hb) => procs.heartbeat(hb.pid),
                Inbound::Malformed(why) => tracing::warn!("malformed control message: {why}"),
            },
            _ = activity_check.tick() => {
                if let Some(p) = procs.silent_for(activity) {
                    let why = format!("{} sent no heartbeat for {activity:?}: it hangs", p.describe());
                    if exp.supervision.restart == Restart::Never {
                        journal.append(&Event::ActorFailed {
                            kind: p.kind.name().into(),
                            rig: p.scope().into(),
                            pid: p.pid,
                            status: "no heartbeat".into(),
                        })?;
                        return Ok(Outcome::Failed(why));
                    }
                    // A hung process is a fault like a dead one: killed, its exit then aborts
                    // the run and restarts the rig as for any other death.
                    eprintln!("temper: {why}: killing it");
                    procs.signal(p.id, libc::SIGKILL);
                    procs.heard(p.id);
                }
            }
            _ = sleep_until(grace_deadline) => {
                if let Some(r) = runs.iter().filter(|r| !r.finished_report && r.exited_at.is_some()).min_by_key(|r| r.exited_at) {
                    return Ok(Outcome::Failed(format!("the learner of run {} exited without reporting its end", r.spec.run_id())));
                }
            }
        }
        // A run is done when its learner both reported its end and exited cleanly.
        for r in runs
            .iter_mut()
            .filter(|r| !r.done && r.finished_report && r.exited_at.is_some())
        {
            r.done = true;
            finished += 1;
            let rig = r.rig.clone().unwrap_or_default();
            println!(
                "[{finished}/{total}] run {} ({}, seed {}) finished on {rig}",
                r.spec.run_id(),
                r.spec.setting(),
                r.spec.seed_index()
            );
            pool.release(&rig);
        }
    }
}

/// Starts the actors of `rig` for the stage's kind, serving as `instance` (see
/// [`RigPool::instance`]); returns their process-table ids.
fn spawn_rig(
    exp: &Experiment,
    stage: &Stage<'_>,
    rig: &crate::experiment::RigSpec,
    instance: &str,
    procs: &mut Processes,
) -> anyhow::Result<Vec<usize>> {
    let mut ids = Vec::new();
    for (kind, config) in rig_actors(exp, stage.kind, rig, stage.out)? {
        ids.push(
            procs
                .spawn(kind, instance, &config, Purpose::Rig(rig.id.clone()))?
                .id,
        );
    }
    Ok(ids)
}

/// Aborts the current attempt of run `run` (journaled with `why`) and queues it first to run
/// again from its seed; fails the experiment once the run has used its attempts.
fn abort(
    exp: &Experiment,
    runs: &mut [RunState],
    run: usize,
    why: &str,
    journal: &mut Journal,
    queue: &mut VecDeque<usize>,
) -> anyhow::Result<Option<Outcome>> {
    let r = &mut runs[run];
    r.aborted += 1;
    journal.append(&Event::RunAborted {
        run_id: r.spec.run_id().to_string(),
        rig: r.rig.clone().unwrap_or_default(),
        reason: why.to_string(),
        attempt: r.aborted,
    })?;
    journal.sync()?;
    if r.aborted >= exp.supervision.max_attempts {
        return Ok(Some(Outcome::Failed(format!(
            "run {} was aborted {} times; the last: {why}",
            r.spec.run_id(),
            r.aborted
        ))));
    }
    r.rig = None;
    r.learner = None;
    r.exited_at = None;
    queue.push_front(run);
    Ok(None)
}

async fn sleep_until(deadline: Option<tokio::time::Instant>) {
    match deadline {
        Some(t) => tokio::time::sleep_until(t).await,
        None => std::future::pending().await,
    }
}

/// The default output folder: `results/<name>-<UTC yyyymmdd-hhmmss>`.
pub fn default_output(exp: &Experiment) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    PathBuf::from("results").join(format!("{}-{}", exp.name, utc_stamp(secs)))
}

/// `yyyymmdd-hhmmss` of a Unix time (UTC), by the civil-from-days algorithm.
fn utc_stamp(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn utc_stamps() {
        assert_eq!(super::utc_stamp(0), "19700101-000000");
        assert_eq!(super::utc_stamp(1_797_190_459), "20261213-193419");
    }
}
