//! One experiment run: the journal, the control plane, one supervised stage per experiment
//! kind ([`crate::supervisor`]), and the outputs.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::process::ExitStatus;
use std::time::Duration;

use temper_protocol::PROTOCOL_VERSION;
use temper_protocol::control::{ActorKind, Phase, Report};
use temper_protocol::s0_record::TrialRecord;
use temper_runtime::Domain;
use tokio::sync::mpsc;

use crate::control_plane::{ControlPlane, Inbound};
use crate::experiment::{Experiment, ExperimentKind};
use crate::journal::{Event, JOURNAL_FILE, Journal};
use crate::processes::Processes;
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

/// One run's bookkeeping.
pub(crate) struct RunState {
    /// What it is.
    pub spec: Planned,
    /// The rig of its current (or last) lease.
    pub rig: Option<String>,
    /// Process-table id of its current learner.
    pub learner: Option<usize>,
    /// Attempts aborted by a fault.
    pub aborted: u32,
    /// Its learner reported the run's end.
    pub finished_report: bool,
    /// Its learner reported that its lease's quantum is used.
    pub yielded: bool,
    /// When its learner exited cleanly.
    pub exited_at: Option<tokio::time::Instant>,
    /// Why its lease was taken back while its learner still ran (it is being killed).
    pub revoked: Option<String>,
    /// Finished and journaled.
    pub done: bool,
}

/// Runs `exp` with outputs in `out`; returns how it ended. With `resume`, `out` holds the
/// journal of an earlier start: its finished runs are skipped, unfinished ones run again from
/// their seed (records already journaled are not journaled twice), and runs the grid gained
/// are added. The journal and (for the runs that finished) the summary, figures and report
/// are written whatever the outcome.
pub async fn run(exp: &Experiment, out: &Path, resume: bool) -> anyhow::Result<Outcome> {
    if let Some(why) = crate::real_rig::undrivable(&exp.rigs) {
        anyhow::bail!(why);
    }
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
            yielded: false,
            exited_at: None,
            revoked: None,
            done: finished_before.contains(s.run_id()),
        })
        .collect();

    let mut outcome = Outcome::Complete;
    // One phase per kind, in the file's order: its rigs start, its runs go, its rigs stop.
    for kind in exp.kinds() {
        let stage = Stage {
            kind,
            out,
            domain: domain.prefix(),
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
        outcome = match crate::supervisor::supervise(exp, &stage, &mut runs, io).await {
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

/// The records journaled of each unfinished run: (what, index) with what = 0 training,
/// 1 greedy, 2 trial. A finished run's entry is dropped, so this stays as small as the runs
/// in flight however many have finished.
pub(crate) type Seen = HashMap<String, HashSet<(u8, u32)>>;

/// Journals an episode or trial record once and returns its run; a duplicate, a record of a
/// finished run or of an unknown run is reported, not written. Other reports are ignored here.
pub(crate) fn journal_record(
    runs: &[RunState],
    seen: &mut Seen,
    journal: &mut Journal,
    report: Report,
) -> std::io::Result<Option<usize>> {
    let (run_id, key) = match &report {
        Report::Episode(r) => (
            r.run_id.clone(),
            (u8::from(r.phase == Phase::Greedy), r.episode),
        ),
        Report::Trial { run_id, record } => (run_id.clone(), (2, record.trial)),
        _ => return Ok(None),
    };
    let Some(run) = runs.iter().position(|r| r.spec.run_id() == run_id) else {
        tracing::warn!("record of unknown run {run_id}: ignored");
        return Ok(None);
    };
    if runs[run].done || !seen.entry(run_id.clone()).or_default().insert(key) {
        tracing::warn!(
            "duplicate record {} of run {run_id}: not journaled twice",
            key.1
        );
        return Ok(None);
    }
    let rig = runs[run].rig.clone().unwrap_or_default();
    match report {
        Report::Episode(record) => journal.append(&Event::Episode { rig, record })?,
        Report::Trial { run_id, record } => journal.append(&trial_event(rig, run_id, record))?,
        _ => {}
    }
    Ok(Some(run))
}

fn trial_event(rig: String, run_id: String, record: TrialRecord) -> Event {
    Event::Trial {
        rig,
        run_id,
        record,
    }
}

/// One kind's part of the experiment.
pub(crate) struct Stage<'a> {
    /// The kind.
    pub kind: ExperimentKind,
    /// The output folder.
    pub out: &'a Path,
    /// The deployment's iceoryx2 domain.
    pub domain: &'a str,
    /// Indices into the runs, in plan order.
    pub runs: Vec<usize>,
}

/// What supervision reads and writes.
pub(crate) struct Io<'a> {
    /// The process table.
    pub procs: &'a mut Processes,
    /// Records journaled.
    pub seen: &'a mut Seen,
    /// The journal.
    pub journal: &'a mut Journal,
    /// Reports and heartbeats.
    pub inbound: &'a mut mpsc::UnboundedReceiver<Inbound>,
    /// Process exits.
    pub exits: &'a mut mpsc::UnboundedReceiver<(usize, ExitStatus)>,
}

/// The rig actors of `kind` for `rig`.
pub(crate) fn rig_actors(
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
pub(crate) fn learner_config(exp: &Experiment, spec: &Planned) -> anyhow::Result<String> {
    let operator = rig_setup::operator_wait_s(exp);
    match spec {
        Planned::Coin(s) => rig_setup::learner_config(
            s,
            exp.coin_settings(),
            &exp.timeouts,
            rig_setup::camera_wait_s(&exp.rigs).max(operator),
        ),
        Planned::Graspability(s) => {
            rig_setup::s0_learner_config(s, &exp.graspability_settings(), &exp.timeouts, operator)
        }
    }
}

/// A self-test's reply timeout, s: a real rig's self-test may wait for its operator.
pub(crate) fn self_test_reply_s(exp: &Experiment) -> f64 {
    exp.timeouts.reply_s.max(rig_setup::operator_wait_s(exp))
}

/// The presenter of a real rig serving as `instance` (None for a sim rig: its simulator
/// presents).
pub(crate) fn presenter(
    stage: &Stage<'_>,
    rig: &crate::experiment::RigSpec,
    instance: &str,
) -> anyhow::Result<Option<crate::presenter::Presenter>> {
    if rig.kind != crate::experiment::RigKind::Real {
        return Ok(None);
    }
    let spec = crate::presenter::PresenterSpec {
        domain: stage.domain.to_string(),
        rig: rig.id.clone(),
        instance: instance.to_string(),
        present: rig.presenter(),
        object: rig.own_object(),
        out: stage.out.to_path_buf(),
    };
    crate::presenter::Presenter::start(spec).map(Some)
}

/// The default output folder: `results/<name>-<UTC yyyymmdd-hhmmss>`.
pub fn default_output(exp: &Experiment) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    PathBuf::from("results").join(format!("{}-{}", exp.name, utc_stamp(secs)))
}

/// `yyyymmdd-hhmmss` of a Unix time (UTC).
fn utc_stamp(secs: u64) -> String {
    let (y, m, d, hh, mm, ss) = temper_runtime::clock::utc_civil(secs);
    format!("{y:04}{m:02}{d:02}-{hh:02}{mm:02}{ss:02}")
}

#[cfg(test)]
mod tests {
    #[test]
    fn utc_stamps() {
        assert_eq!(super::utc_stamp(0), "19700101-000000");
        assert_eq!(super::utc_stamp(1_797_190_459), "20261213-193419");
    }
}
