//! Supervision of one stage (one experiment kind): its rigs and their self-tests, the leases
//! of its runs' learners, the records they report, and every fault.
//!
//! Everything here reacts to one event at a time (a process exit, a report, a heartbeat, a
//! tick) and then grants what leases it can. Three parts are pure bookkeeping, with no process
//! or clock of their own: the rigs' lifecycle ([`rig_pool`], `RigPool`), the lease scheduler
//! ([`scheduler`], `Leases`) and the restart policy ([`restart`]). The other files wire them to
//! processes and the journal: this one the event loop, reports and ticks, `leasing.rs` the
//! leases, `faults.rs` the rigs and faults, `hosts.rs` the hosts of a lab of several.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitStatus;
use std::time::{Duration, Instant};

use temper_learner::self_test::{RigProblem, SelfTestConfig};
use temper_learner::{Checkpoint, LeaseTerms};
use temper_learner::{LearnerConfig, PairSourceSetting as LearnerPairSource};
use temper_protocol::control::{ActorKind, Report};
use tokio::signal::unix::{SignalKind, signal};

use crate::deployment::control_plane::Inbound;
use crate::deployment::processes::wait_dead;
use crate::deployment::processes::{Placement, Proc, Processes, Purpose, describe_status};
use crate::deployment::servo_bus::EmulatedBus;
use crate::deployment::{Io, Outcome, RunState, Stage, journal_record, learner_config, rig_actors};
use crate::experiment::graspability::PairSourceSetting;
use crate::experiment::{Experiment, ExperimentKind, Restart, RigSpec, ServoBusKind};
use crate::record::journal::{self, Event, Journal};
use crate::record::progress::Progress;
use crate::record::runs::Planned;
use crate::supervision::restart::{Decision, RestartPolicy, Why};
use crate::supervision::rig_pool::{RigPool, RigState};
use crate::supervision::scheduler::{Grant, Leases};

mod faults;
mod hosts;
mod leasing;
pub mod restart;
pub mod rig_pool;
pub mod scheduler;

/// How long a cleanly exited learner's `Finished` report may lag behind its exit.
const EXIT_GRACE: Duration = Duration::from_secs(5);

/// What one event led to: go on, or end the stage.
type Step = anyhow::Result<Option<Outcome>>;

/// A rig's running self-test: its process, and its verdict once reported.
struct SelfTestRun {
    proc: usize,
    instance: String,
    passed: Option<bool>,
}

/// The stage's supervisor.
struct Supervisor<'a> {
    exp: &'a Experiment,
    stage: &'a Stage<'a>,
    runs: &'a mut [RunState],
    procs: &'a mut Processes,
    seen: &'a mut crate::deployment::Seen,
    journal: &'a mut Journal,
    pool: RigPool,
    leases: Leases,
    tests: BTreeMap<String, SelfTestRun>,
    finished: usize,
    progress: Progress,
    /// Hosts lost and not yet back, and when they were lost.
    lost_hosts: &'a mut BTreeMap<String, Instant>,
    /// Runs whose learner was on a lost host, and when they may ask for a lease again.
    fenced: Vec<(Instant, usize)>,
    /// Remote learners' newest checkpoints not yet on disk, by run (see `write_held`), and
    /// when they were last all written.
    held: BTreeMap<usize, Vec<u8>>,
    held_written: Instant,
}

/// Runs the stage's runs on its rigs until every run finished, a fault ends the experiment,
/// or a signal arrives.
pub(crate) async fn supervise(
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
        lost_hosts,
    } = io;
    let mut sigint = signal(SignalKind::interrupt())?;
    let mut sigterm = signal(SignalKind::terminate())?;
    if stage.runs.is_empty() {
        return Ok(Outcome::Complete);
    }
    let deadline = exp.leases.deadline_s.positive().map(|d| d.duration());
    let mut s = Supervisor {
        exp,
        stage,
        runs,
        procs,
        seen,
        journal,
        pool: RigPool::default(),
        leases: Leases::new(deadline),
        tests: BTreeMap::new(),
        finished: 0,
        progress: Progress::new(stage.runs.len()),
        lost_hosts,
        fenced: Vec::new(),
        held: BTreeMap::new(),
        held_written: Instant::now(),
    };
    for rig in &exp.rigs {
        // A rig whose host is lost waits for the host, and then starts and tests itself.
        if let Some(host) = stage.hosts.get(rig.id())
            && s.lost_hosts.contains_key(host)
        {
            s.pool
                .add(rig.id(), rig.kind(), rig.own_object(), Vec::new());
            s.pool.unreachable(rig.id())?;
            continue;
        }
        let ids = s.spawn_rig(rig, rig.id())?;
        s.pool.add(rig.id(), rig.kind(), rig.own_object(), ids);
        s.start_self_test(rig.id())?;
    }
    for &run in &stage.runs {
        let object = object_of(&s.runs[run].spec);
        s.leases.request(run, &object);
    }
    let mut tick = tokio::time::interval(Duration::from_secs(1));
    loop {
        s.grant_leases()?;
        if s.finished == stage.runs.len() {
            s.write_held(None)?;
            s.progress.done();
            return Ok(Outcome::Complete);
        }
        let grace_deadline = s
            .runs
            .iter()
            .filter(|r| !r.finished_report && !r.yielded)
            .filter_map(|r| r.exited_at)
            .min()
            .map(|t| t + EXIT_GRACE);
        let step = tokio::select! {
            // Signals first: on Ctrl-C the children see SIGINT too, and their exits must not be
            // mistaken for failures.
            biased;
            _ = sigint.recv() => Ok(Some(Outcome::Interrupted)),
            _ = sigterm.recv() => Ok(Some(Outcome::Interrupted)),
            Some((id, status)) = exits.recv() => s.on_exit(id, status).await,
            Some(msg) = inbound.recv() => s.on_inbound(msg),
            _ = tick.tick() => s.on_tick(),
            _ = sleep_until(grace_deadline) => Ok(s.runs.iter()
                .filter(|r| !r.finished_report && !r.yielded && r.exited_at.is_some())
                .min_by_key(|r| r.exited_at)
                .map(|r| Outcome::Failed(format!(
                    "the learner of run {} exited without reporting its end",
                    r.spec.run_id()
                )))),
        };
        if let Some(o) = step? {
            s.write_held(None)?;
            s.progress.done();
            return Ok(o);
        }
    }
}

/// How long a remote learner's newest checkpoint may wait in memory before it is written
/// (its run's next lease and the stage's end write it at once).
const HOLD_CHECKPOINTS: Duration = Duration::from_secs(5);

/// The object a run's learner needs on its rig.
fn object_of(spec: &Planned) -> String {
    match spec {
        Planned::Graspability(s) => s.object.name().to_string(),
        Planned::Coin(_) => "coin".into(),
    }
}

async fn sleep_until(deadline: Option<tokio::time::Instant>) {
    match deadline {
        Some(t) => tokio::time::sleep_until(t).await,
        None => std::future::pending().await,
    }
}

impl Supervisor<'_> {
    fn on_inbound(&mut self, msg: Inbound) -> Step {
        match msg {
            Inbound::Report(r @ (Report::Episode(_) | Report::Trial { .. })) => {
                if let Some(run) = journal_record(self.runs, self.seen, self.journal, r)? {
                    self.leases.served_one(run);
                    self.progress.record();
                }
            }
            Inbound::Report(Report::Started { run_id, pid }) => {
                tracing::debug!("run {run_id} started (pid {pid})");
                if let Some(run) = self.run_index(&run_id) {
                    self.leases.running(&mut self.pool, run)?;
                }
            }
            Inbound::Report(Report::Finished { run_id, episodes }) => {
                if let Some(run) = self.run_index(&run_id) {
                    self.runs[run].finished_report = true;
                    self.journal.append(&Event::RunFinished {
                        run_id: run_id.clone(),
                        episodes,
                    })?;
                    self.leaving(run)?;
                }
            }
            Inbound::Report(Report::Aborted { run_id, reason }) => {
                tracing::warn!("run {run_id}: {reason}");
                if let Some(run) = self.run_index(&run_id) {
                    self.runs[run].failure = Some(reason);
                }
            }
            Inbound::Report(Report::Yielded { run_id, records }) => {
                if let Some(run) = self.run_index(&run_id) {
                    tracing::debug!("run {run_id} yields its rig after {records} records");
                    self.runs[run].yielded = true;
                    self.leaving(run)?;
                }
            }
            Inbound::Report(Report::SelfTest {
                rig: instance,
                passed,
                detail,
            }) => return self.self_test_reported(&instance, passed, detail),
            Inbound::Report(report @ Report::Recorded { .. }) => {
                if let Some(event) = journal::recorded(&report, None) {
                    self.journal.append(&event)?;
                }
            }
            Inbound::Report(Report::RecordingStopped { rig, reason }) => {
                tracing::error!("the recording of rig {rig} stopped: {reason}");
                self.journal
                    .append(&Event::RecordingStopped { rig, reason })?;
            }
            Inbound::Heartbeat(hb) => self.procs.heartbeat(hb.pid),
            Inbound::Malformed(why) => tracing::warn!("malformed control message: {why}"),
            Inbound::Remote {
                host,
                from,
                report,
                checkpoint,
            } => return self.remote_report(host, from, report, checkpoint),
            Inbound::Beat(id) => self.procs.heard(id),
            Inbound::Cluster(event) => return self.cluster_event(event),
        }
        Ok(None)
    }

    /// Once a second: hung or late processes are killed (a learner's lease is revoked
    /// first), and overdue leases are revoked.
    fn on_tick(&mut self) -> Step {
        if self.held_written.elapsed() >= HOLD_CHECKPOINTS {
            self.write_held(None)?;
            self.held_written = Instant::now();
        }
        let activity = self.exp.timeouts.activity_s.duration();
        let startup = self.exp.supervision.startup_s.duration();
        let late = self
            .procs
            .late_to_start(startup)
            .map(|p| (p.clone(), format!("did not start within {startup:?}")));
        let silent = || {
            self.procs.silent_for(activity).map(|p| {
                (
                    p.clone(),
                    format!("sent no heartbeat for {activity:?}: it hangs"),
                )
            })
        };
        if let Some((p, what)) = late.or_else(silent) {
            let why = format!("{} {what}", p.describe());
            if self.policy(&p) == Restart::Never {
                self.actor_failed(&p, &what)?;
                return Ok(Some(Outcome::Failed(why)));
            }
            // A hung process is a fault like a dead one: killed, its exit then aborts the run
            // and restarts the rig as for any other death.
            self.progress.note(&format!("{why}: killing it"));
            if let Purpose::Learner { run, .. } = p.purpose {
                self.revoke(run, &why)?;
                self.runs[run].revoked = Some(why.clone());
            }
            self.procs.signal(p.id, libc::SIGKILL);
            self.procs.heard(p.id);
        }
        for lease in self.leases.overdue(Instant::now()) {
            let why = format!(
                "lease {} on {} passed its deadline of {} s",
                lease.id,
                lease.rig,
                self.exp.leases.deadline_s.get()
            );
            self.progress.note(&why);
            self.revoke(lease.run, &why)?;
            self.runs[lease.run].revoked = Some(why);
            if let Some(l) = self.runs[lease.run].learner {
                self.procs.signal(l, libc::SIGKILL);
            }
        }
        self.release_fenced(Instant::now());
        if let Some(o) = self.stranded(Instant::now()) {
            return Ok(Some(o));
        }
        self.progress.rigs(&self.pool, &self.leases, self.runs);
        Ok(None)
    }
}
