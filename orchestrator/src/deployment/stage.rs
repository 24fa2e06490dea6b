//! One kind's part of an experiment as supervision sees it: each run's bookkeeping, the records
//! journaled so far, the stage's runs, and the configurations of its rig actors and learners.

use std::collections::{HashMap, HashSet};
use std::path::Path;
use std::process::ExitStatus;

use temper_protocol::control::{ActorKind, Phase, Report};
use temper_protocol::s0_record::TrialRecord;
use tokio::sync::mpsc;

use crate::deployment::control_plane::Inbound;
use crate::deployment::processes::Processes;
use crate::deployment::rig_setup;
use crate::experiment::{Experiment, ExperimentKind};
use crate::record::journal::{Event, Journal};
use crate::record::runs::Planned;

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
    /// Why its learner said its attempt failed (a device's fault), before it exited.
    pub failure: Option<String>,
    /// Finished and journaled.
    pub done: bool,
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
    /// Indices into the runs, in plan order.
    pub runs: Vec<usize>,
    /// The rigs that run on other hosts, and their hosts.
    pub hosts: &'a crate::cluster::placement::Placement,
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
    /// Hosts lost and not yet back, and when they were lost (kept from stage to stage).
    pub lost_hosts: &'a mut std::collections::BTreeMap<String, std::time::Instant>,
}

/// The rig actors of `kind` for `rig`. A real rig's presenter comes first, in place of a
/// simulator: it serves the scene the others' self-test asks for.
pub(crate) fn rig_actors(
    exp: &Experiment,
    kind: ExperimentKind,
    rig: &crate::experiment::RigSpec,
    out: &Path,
) -> anyhow::Result<Vec<(ActorKind, String)>> {
    let mut actors = match kind {
        ExperimentKind::Coin => rig_setup::rig_actor_configs(rig, &exp.timeouts)?,
        ExperimentKind::Graspability => {
            let g = exp.graspability_settings();
            let fixtures = rig_setup::fixtures_dir(&g, out)?;
            rig_setup::s0_rig_actor_configs(rig, &exp.timeouts, &g, &fixtures)?
        }
    };
    if let crate::experiment::RigSpec::Real(real) = rig {
        let presenter = crate::deployment::presenter::PresenterConfig {
            rig: real.id.clone(),
            present: real.presenter(),
            object: real.own_object(),
            out: std::path::absolute(out)?,
        };
        actors.insert(
            0,
            (ActorKind::Presenter, serde_json::to_string(&presenter)?),
        );
    }
    // The recorder last: it taps the services the others serve.
    if let Some(record) = &exp.record {
        let mut cfg = record.recorder(rig.id(), out)?;
        cfg.rig_cpus = rig.cpus().to_vec();
        cfg.actors = actors
            .iter()
            .map(|(k, c)| (k.name().to_string(), c.clone()))
            .collect();
        actors.push((ActorKind::Recorder, serde_json::to_string(&cfg)?));
    }
    Ok(actors)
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
    exp.timeouts
        .reply_s
        .get()
        .max(rig_setup::operator_wait_s(exp))
}
