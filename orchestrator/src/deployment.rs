//! One experiment run: the rig processes, the learners on a first-come schedule, supervision,
//! the journal, and the outputs.

use std::collections::{HashSet, VecDeque};
use std::path::{Path, PathBuf};
use std::process::ExitStatus;
use std::time::Duration;

use temper_protocol::PROTOCOL_VERSION;
use temper_protocol::control::{ActorKind, EpisodeRecord, Phase, Report};
use temper_runtime::Domain;
use tokio::signal::unix::{SignalKind, signal};
use tokio::sync::mpsc;

use crate::control_plane::{ControlPlane, Inbound};
use crate::experiment::Experiment;
use crate::journal::{Event, JOURNAL_FILE, Journal};
use crate::processes::{Processes, Purpose, describe_status};
use crate::rig_setup;
use crate::runs::{self, RunSpec};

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
    spec: RunSpec,
    rig: Option<String>,
    finished_report: bool,
    /// When its learner exited cleanly.
    exited_at: Option<tokio::time::Instant>,
    done: bool,
}

/// Runs `exp` with outputs in `out`; returns how it ended. The journal and (for the runs that
/// finished) the summary, figures and report are written whatever the outcome.
pub async fn run(exp: &Experiment, out: &Path) -> anyhow::Result<Outcome> {
    clean_stale_domains();
    std::fs::create_dir_all(out)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    if out.join(JOURNAL_FILE).exists() {
        anyhow::bail!(
            "{} already holds a journal: choose another output folder (--out) or remove it",
            out.display()
        );
    }
    std::fs::write(out.join("experiment.toml"), toml::to_string(exp)?)?;
    let plan = runs::plan(exp);
    let mut journal = Journal::open(out)?;
    journal.append(&Event::ExperimentStarted {
        name: exp.name.clone(),
        seed: exp.seed,
        runs: plan.len(),
        protocol_version: PROTOCOL_VERSION,
        temper_version: env!("CARGO_PKG_VERSION").into(),
    })?;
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
            finished_report: false,
            exited_at: None,
            done: false,
        })
        .collect();

    let mut seen = Seen::new();
    let outcome = supervise(
        exp,
        &mut procs,
        &mut runs,
        &mut seen,
        &mut journal,
        &mut inbound,
        &mut exits,
    )
    .await;
    let outcome = match outcome {
        Ok(o) => o,
        Err(e) => Outcome::Failed(format!("{e:#}")),
    };
    procs
        .stop_all(&mut exits, Duration::from_secs_f64(exp.timeouts.stop_s))
        .await;
    // The control plane forwards what was still queued when it stops: episodes that finished
    // while the experiment was stopping are journaled too, never dropped.
    control.stop()?;
    while let Ok(msg) = inbound.try_recv() {
        if let Inbound::Report(Report::Episode(record)) = msg {
            journal_episode(&runs, &mut seen, &mut journal, record)?;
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

/// Episodes journaled so far: (run id, greedy phase, episode index).
type Seen = HashSet<(String, bool, u32)>;

/// Journals an episode once; a duplicate or a record of an unknown run is reported, not written.
fn journal_episode(
    runs: &[RunState],
    seen: &mut Seen,
    journal: &mut Journal,
    record: EpisodeRecord,
) -> std::io::Result<()> {
    let Some(state) = runs.iter().find(|r| r.spec.run_id == record.run_id) else {
        tracing::warn!("episode record of unknown run {}: ignored", record.run_id);
        return Ok(());
    };
    if !seen.insert((
        record.run_id.clone(),
        record.phase == Phase::Greedy,
        record.episode,
    )) {
        tracing::warn!(
            "duplicate episode {} of run {}: not journaled twice",
            record.episode,
            record.run_id
        );
        return Ok(());
    }
    let rig = state.rig.clone().unwrap_or_default();
    journal.append(&Event::Episode { rig, record })
}

async fn supervise(
    exp: &Experiment,
    procs: &mut Processes,
    runs: &mut [RunState],
    seen: &mut Seen,
    journal: &mut Journal,
    inbound: &mut mpsc::UnboundedReceiver<Inbound>,
    exits: &mut mpsc::UnboundedReceiver<(usize, ExitStatus)>,
) -> anyhow::Result<Outcome> {
    let mut sigint = signal(SignalKind::interrupt())?;
    let mut sigterm = signal(SignalKind::terminate())?;
    for rig in &exp.rigs {
        for (kind, config) in rig_setup::rig_actor_configs(rig, &exp.timeouts)? {
            procs.spawn(kind, &rig.id, &config, Purpose::Rig(rig.id.clone()))?;
        }
    }
    let mut free: VecDeque<String> = exp.rigs.iter().map(|r| r.id.clone()).collect();
    let mut queue: VecDeque<usize> = (0..runs.len()).collect();
    let settings = exp.coin_settings();
    let total = runs.len();
    let mut finished = 0usize;
    let activity = Duration::from_secs_f64(exp.timeouts.activity_s);
    let mut activity_check = tokio::time::interval(Duration::from_secs(1));
    loop {
        // First-come scheduling: the next queued run takes the next free rig.
        while let (Some(&run), Some(rig)) = (queue.front(), free.front()) {
            let rig = rig.clone();
            queue.pop_front();
            free.pop_front();
            let spec = &runs[run].spec;
            let config = rig_setup::learner_config(
                spec,
                settings,
                &exp.timeouts,
                rig_setup::camera_wait_s(&exp.rigs),
            )?;
            procs.spawn(
                ActorKind::Learner,
                &rig,
                &config,
                Purpose::Learner {
                    run,
                    rig: rig.clone(),
                },
            )?;
            journal.append(&Event::RunStarted {
                run_id: spec.run_id.clone(),
                epsilon: spec.epsilon,
                seed_index: spec.seed_index,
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
                match &p.purpose {
                    Purpose::Learner { run, .. } if status.success() => {
                        runs[*run].exited_at = Some(tokio::time::Instant::now());
                    }
                    _ => {
                        let why = format!("{} exited with {}", p.describe(), describe_status(&status));
                        journal.append(&Event::ActorFailed {
                            kind: p.kind.name().into(),
                            rig: p.scope().into(),
                            pid: p.pid,
                            status: describe_status(&status),
                        })?;
                        return Ok(Outcome::Failed(why));
                    }
                }
            }
            Some(msg) = inbound.recv() => match msg {
                Inbound::Report(Report::Episode(record)) => journal_episode(runs, seen, journal, record)?,
                Inbound::Report(Report::Started { run_id, pid }) => tracing::debug!("run {run_id} started (pid {pid})"),
                Inbound::Report(Report::Finished { run_id, episodes }) => {
                    if let Some(state) = runs.iter_mut().find(|r| r.spec.run_id == run_id) {
                        state.finished_report = true;
                        journal.append(&Event::RunFinished { run_id: run_id.clone(), episodes })?;
                        journal.sync()?;
                        // Journaled and synced: release the learner (it waits for this, so its
                        // reports cannot be lost to an early exit).
                        procs.signal_learner(state.spec.index, libc::SIGTERM);
                    }
                }
                Inbound::Heartbeat(hb) => procs.heartbeat(hb.pid),
                Inbound::Malformed(why) => tracing::warn!("malformed control message: {why}"),
            },
            _ = activity_check.tick() => {
                if let Some(p) = procs.silent_for(activity) {
                    let why = format!("{} sent no heartbeat for {activity:?}: it hangs", p.describe());
                    journal.append(&Event::ActorFailed {
                        kind: p.kind.name().into(),
                        rig: p.scope().into(),
                        pid: p.pid,
                        status: "no heartbeat".into(),
                    })?;
                    return Ok(Outcome::Failed(why));
                }
            }
            _ = sleep_until(grace_deadline) => {
                if let Some(r) = runs.iter().filter(|r| !r.finished_report && r.exited_at.is_some()).min_by_key(|r| r.exited_at) {
                    return Ok(Outcome::Failed(format!("the learner of run {} exited without reporting its end", r.spec.run_id)));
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
                "[{finished}/{total}] run {} (ε = {}, seed {}) finished on {rig}",
                r.spec.run_id, r.spec.epsilon, r.spec.seed_index
            );
            free.push_back(rig);
        }
    }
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
