//! Supervision of one stage (one experiment kind): its rigs and their self-tests, the leases
//! of its runs' learners, the records they report, and every fault.
//!
//! Everything here reacts to one event at a time (a process exit, a report, a heartbeat, a
//! tick) and then grants what leases it can. The lifecycle rules live in [`RigPool`], the
//! scheduling in [`Leases`]; this file wires them to processes and the journal.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitStatus;
use std::time::{Duration, Instant};

use temper_learner::lease::{Checkpoint, LeaseTerms};
use temper_learner::self_test::{RigProblem, SelfTestConfig};
use temper_learner::{LearnerConfig, PairSourceSetting as LearnerPairSource};
use temper_protocol::control::{ActorKind, Report};
use tokio::signal::unix::{SignalKind, signal};

use crate::control_plane::Inbound;
use crate::deployment::{Io, Outcome, RunState, Stage, journal_record, learner_config, rig_actors};
use crate::experiment::{
    Experiment, ExperimentKind, GraspabilitySettings, Restart, RigSpec, ServoBusKind,
};
use crate::graspability::PairSourceSetting;
use crate::journal::{Event, Journal};
use crate::lease::{Grant, Leases};
use crate::processes::{Proc, Processes, Purpose, describe_status};
use crate::progress::Progress;
use crate::rig_pool::{Fault, RigPool, RigState, wait_dead};
use crate::runs::Planned;
use crate::servo_bus::EmulatedBus;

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
    } = io;
    let mut sigint = signal(SignalKind::interrupt())?;
    let mut sigterm = signal(SignalKind::terminate())?;
    if stage.runs.is_empty() {
        return Ok(Outcome::Complete);
    }
    let deadline = Duration::try_from_secs_f64(exp.leases.deadline_s)
        .ok()
        .filter(|d| !d.is_zero());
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
    };
    for rig in &exp.rigs {
        let ids = s.spawn_rig(rig, &rig.id)?;
        s.pool.add(&rig.id, rig.kind, None, ids);
        s.start_self_test(&rig.id)?;
    }
    for &run in &stage.runs {
        let object = object_of(&s.runs[run].spec);
        s.leases.request(run, &object);
    }
    let mut tick = tokio::time::interval(Duration::from_secs(1));
    loop {
        if let Some(o) = s.grant_leases()? {
            return Ok(o);
        }
        if s.finished == stage.runs.len() {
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
            s.progress.done();
            return Ok(o);
        }
    }
}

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
    /// Starts the actors of `rig` serving as `instance` (see [`RigPool::instance`]); returns
    /// their process-table ids.
    fn spawn_rig(&mut self, rig: &RigSpec, instance: &str) -> anyhow::Result<Vec<usize>> {
        let bus = match rig.servo_bus {
            ServoBusKind::Sim => None,
            ServoBusKind::EmulatedDynamixel => {
                Some(EmulatedBus::new(self.stage.out, instance, self.stage.kind)?)
            }
        };
        let mut ids = Vec::new();
        // The simulator comes first: an emulated bus's driver needs the terminal it opens.
        for (kind, config) in rig_actors(self.exp, self.stage.kind, rig, self.stage.out)? {
            let config = match (&bus, kind) {
                (Some(b), ActorKind::Simulator) => b.simulator_config(&config)?,
                (Some(b), ActorKind::GripperDriver) => {
                    let wait = Duration::from_secs_f64(self.exp.timeouts.connect_s);
                    b.gripper_config(&config, &b.wait_for_port(wait)?)?
                }
                _ => config,
            };
            let p = self
                .procs
                .spawn(kind, instance, &config, Purpose::Rig(rig.id.clone()))?;
            ids.push(p.id);
        }
        Ok(ids)
    }

    /// Starts `rig`'s self-test process (the rig is in `SelfTest` until it ends).
    fn start_self_test(&mut self, rig: &str) -> anyhow::Result<()> {
        let g: Option<GraspabilitySettings> = (self.stage.kind == ExperimentKind::Graspability)
            .then(|| self.exp.graspability_settings());
        let config = LearnerConfig::SelfTest(SelfTestConfig {
            rig: match self.stage.kind {
                ExperimentKind::Graspability => RigProblem::Graspability,
                ExperimentKind::Coin => RigProblem::Coin,
            },
            connect_timeout_s: self.exp.timeouts.connect_s,
            reply_timeout_s: self.exp.timeouts.reply_s,
            pair_source: match g.map(|g| g.pair_source) {
                Some(PairSourceSetting::Live) => LearnerPairSource::Live,
                _ => LearnerPairSource::Fixture,
            },
        });
        let instance = self.pool.instance(rig);
        let p = self.procs.spawn(
            ActorKind::Learner,
            &instance,
            &serde_json::to_string(&config)?,
            Purpose::SelfTest(rig.to_string()),
        )?;
        self.tests.insert(
            rig.to_string(),
            SelfTestRun {
                proc: p.id,
                instance,
                passed: None,
            },
        );
        self.pool.set_state(rig, RigState::SelfTest);
        Ok(())
    }

    /// Grants every lease it can and starts their learners.
    fn grant_leases(&mut self) -> Step {
        while let Some(grant) = self.leases.grant(&mut self.pool, Instant::now()) {
            self.start_learner(grant)?;
        }
        if self.pool.usable() == 0 {
            return Ok(Some(Outcome::Failed(
                "every rig is quarantined: no rig is left to run on".into(),
            )));
        }
        self.progress.rigs(&self.pool, &self.leases, self.runs);
        Ok(None)
    }

    /// The checkpoint file of run `run`.
    fn checkpoint_path(&self, run: usize) -> PathBuf {
        self.stage
            .out
            .join("checkpoints")
            .join(format!("{}.ckpt", self.runs[run].spec.run_id()))
    }

    /// Makes the run's checkpoint agree with the journal before a learner restores from it: a
    /// record the checkpoint holds and the journal lacks (it was in flight when the learner or
    /// the orchestrator died) is journaled from the checkpoint; a checkpoint further ahead than
    /// that (records lost) is set aside, and the run goes on from its seed instead.
    fn reconcile_checkpoint(&mut self, run: usize, path: &std::path::Path) -> anyhow::Result<()> {
        let run_id = self.runs[run].spec.run_id().to_string();
        let checkpoint = match Checkpoint::read(path, &run_id) {
            Ok(c) => c,
            Err(e) => {
                tracing::warn!("{e}: the run goes on from its seed");
                std::fs::rename(path, path.with_extension("unusable"))?;
                return Ok(());
            }
        };
        let Some(c) = checkpoint else { return Ok(()) };
        let journaled = self.seen.get(&run_id).map_or(0, |s| s.len() as u32);
        if c.records == journaled + 1 {
            journal_record(self.runs, self.seen, self.journal, c.last)?;
        } else if c.records > journaled + 1 {
            tracing::warn!(
                "checkpoint of run {run_id} holds {} records, the journal {journaled}: the run goes \
                 on from its seed",
                c.records
            );
            std::fs::rename(path, path.with_extension("ahead"))?;
        }
        Ok(())
    }

    /// Starts the learner of a granted lease, from the run's checkpoint when it has one.
    fn start_learner(&mut self, g: Grant) -> anyhow::Result<()> {
        let path = self.checkpoint_path(g.run);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        self.reconcile_checkpoint(g.run, &path)?;
        let terms = LeaseTerms {
            trials: self.exp.leases.quantum_trials,
            seconds: self.exp.leases.quantum_s,
            checkpoint: Some(std::path::absolute(&path)?),
            durable: self.pool.kind(&g.rig) == Some(crate::experiment::RigKind::Real),
        };
        let spec = self.runs[g.run].spec.clone();
        let mut config: serde_json::Value =
            serde_json::from_str(&learner_config(self.exp, &spec)?)?;
        if let Some(o) = config.as_object_mut() {
            o.insert("lease".into(), serde_json::to_value(&terms)?);
        }
        let id = self
            .procs
            .spawn(
                ActorKind::Learner,
                &self.pool.instance(&g.rig),
                &config.to_string(),
                Purpose::Learner {
                    run: g.run,
                    rig: g.rig.clone(),
                },
            )?
            .id;
        self.journal.append(&Event::LeaseGranted {
            lease: g.lease,
            run_id: spec.run_id().to_string(),
            rig: g.rig.clone(),
            object: object_of(&spec),
            swapped_from: g.swapped_from,
        })?;
        self.journal.append(&Event::RunStarted {
            run_id: spec.run_id().to_string(),
            setting: spec.setting(),
            seed_index: spec.seed_index(),
            rig: g.rig.clone(),
        })?;
        let r = &mut self.runs[g.run];
        r.rig = Some(g.rig);
        r.learner = Some(id);
        r.exited_at = None;
        r.finished_report = false;
        r.yielded = false;
        Ok(())
    }

    /// The restart policy of process `p`'s kind.
    fn policy(&self, p: &Proc) -> Restart {
        self.exp.supervision.policy(p.kind)
    }

    /// Journals that process `p` ended with `status`; returns the description.
    fn actor_failed(&mut self, p: &Proc, status: &str) -> anyhow::Result<String> {
        self.journal.append(&Event::ActorFailed {
            kind: p.kind.name().into(),
            rig: p.scope().into(),
            pid: p.pid,
            status: status.into(),
        })?;
        Ok(format!("{} exited with {status}", p.describe()))
    }

    async fn on_exit(&mut self, id: usize, status: ExitStatus) -> Step {
        let Some(p) = self.procs.exited(id, status) else {
            return Ok(None);
        };
        match p.purpose.clone() {
            Purpose::SelfTest(rig) => self.self_test_exited(&rig, id, &status).await,
            Purpose::Learner { run, .. } if self.runs[run].learner != Some(id) => Ok(None),
            // After its end was reported, the run's records are all journaled: however its
            // learner goes, the lease is over.
            Purpose::Learner { run, rig }
                if status.success() || self.runs[run].finished_report || self.runs[run].yielded =>
            {
                self.runs[run].exited_at = Some(tokio::time::Instant::now());
                self.lease_over(run, &rig)
            }
            Purpose::Learner { run, rig } => {
                let why = self.actor_failed(&p, &describe_status(&status))?;
                if self.policy(&p) == Restart::Never {
                    return Ok(Some(Outcome::Failed(why)));
                }
                self.revoke(run, &why)?;
                if let Some(o) = self.abort(run, &why)? {
                    return Ok(Some(o));
                }
                // The trial may have failed because of the rig: it tests itself first.
                if self.pool.state(&rig) == RigState::SelfTest && !self.tests.contains_key(&rig) {
                    self.start_self_test(&rig)?;
                }
                Ok(None)
            }
            Purpose::Rig(rig) => {
                if self.pool.rig_of(id).is_none() {
                    return Ok(None); // an actor of an earlier start, killed with its rig
                }
                self.rig_actor_exited(&p, &rig, &status).await
            }
        }
    }

    /// A rig's self-test process ended: the rig is `Idle` if it passed (it was quarantined
    /// when it reported a failure); a test that died without a verdict is a fault of the rig.
    async fn self_test_exited(&mut self, rig: &str, id: usize, status: &ExitStatus) -> Step {
        if self.tests.get(rig).is_none_or(|t| t.proc != id) {
            return Ok(None); // the self-test of a rig that has been restarted since
        }
        let test = self.tests.remove(rig).map(|t| t.passed);
        match test {
            Some(Some(true)) => {
                self.pool.set_state(rig, RigState::Idle);
                Ok(None)
            }
            Some(Some(false)) => Ok(None), // quarantined when it reported
            _ => {
                let why = format!(
                    "the self-test of {rig} exited with {} without a verdict",
                    describe_status(status)
                );
                self.restart_rig(rig, why).await
            }
        }
    }

    /// A leased learner exited cleanly: with its end reported, the lease is over and the rig
    /// is free again (its learner is gone); a finished run is done, a yielded one waits for its
    /// next lease.
    fn lease_over(&mut self, run: usize, rig: &str) -> Step {
        let r = &self.runs[run];
        if !(r.finished_report || r.yielded) || r.exited_at.is_none() {
            return Ok(None);
        }
        let how = if r.finished_report {
            "finished"
        } else {
            "quantum"
        };
        if let Some(lease) = self.leases.end(&mut self.pool, run) {
            self.journal.append(&Event::LeaseEnded {
                lease: lease.id,
                run_id: self.runs[run].spec.run_id().to_string(),
                rig: rig.to_string(),
                served: lease.served,
                how: how.into(),
            })?;
        }
        if self.pool.state(rig) == RigState::Resetting {
            self.pool.set_state(rig, RigState::Idle);
        }
        let r = &mut self.runs[run];
        r.learner = None;
        if r.finished_report {
            r.done = true;
            self.seen.remove(r.spec.run_id());
            self.finished += 1;
            self.progress.finished(self.finished, &r.spec, rig);
        } else {
            let object = object_of(&r.spec);
            self.leases.request(run, &object);
        }
        Ok(None)
    }

    /// Takes back `run`'s lease (its learner died or must go), journaled with `why`.
    fn revoke(&mut self, run: usize, why: &str) -> anyhow::Result<()> {
        if let Some(lease) = self.leases.revoke(&mut self.pool, run) {
            self.journal.append(&Event::LeaseRevoked {
                lease: lease.id,
                run_id: self.runs[run].spec.run_id().to_string(),
                rig: lease.rig,
                served: lease.served,
                reason: why.to_string(),
            })?;
        }
        Ok(())
    }

    /// Aborts the current attempt of `run` (journaled with `why`): it asks for a lease again
    /// and goes on from its checkpoint. Fails the experiment once it used its attempts.
    fn abort(&mut self, run: usize, why: &str) -> Step {
        let r = &mut self.runs[run];
        r.aborted += 1;
        self.journal.append(&Event::RunAborted {
            run_id: r.spec.run_id().to_string(),
            rig: r.rig.clone().unwrap_or_default(),
            reason: why.to_string(),
            attempt: r.aborted,
        })?;
        self.journal.sync()?;
        if r.aborted >= self.exp.supervision.max_attempts {
            return Ok(Some(Outcome::Failed(format!(
                "run {} was aborted {} times; the last: {why}",
                r.spec.run_id(),
                r.aborted
            ))));
        }
        r.learner = None;
        r.exited_at = None;
        r.finished_report = false;
        r.yielded = false;
        let object = object_of(&r.spec);
        self.leases.request(run, &object);
        Ok(None)
    }

    /// Takes `rig` out of the experiment for `why`.
    fn quarantine(&mut self, rig: &str, why: &str) -> Step {
        if let Some(t) = self.tests.remove(rig) {
            self.procs.signal(t.proc, libc::SIGKILL);
        }
        self.pool.quarantine(rig, self.procs);
        self.journal.append(&Event::RigQuarantined {
            rig: rig.to_string(),
            reason: why.to_string(),
        })?;
        self.progress.note(&format!("{rig} quarantined: {why}"));
        if self.pool.usable() == 0 {
            return Ok(Some(Outcome::Failed(format!(
                "every rig is quarantined; the last, {rig}: {why}"
            ))));
        }
        Ok(None)
    }

    /// An actor of `rig` ended: the run on it is aborted, and the rig is restarted (it then
    /// tests itself) or quarantined, as the policy and the restart budget say.
    async fn rig_actor_exited(&mut self, p: &Proc, rig: &str, status: &ExitStatus) -> Step {
        let policy = self.policy(p);
        let why = self.actor_failed(p, &describe_status(status))?;
        if policy == Restart::Never {
            return Ok(Some(Outcome::Failed(why)));
        }
        // The run on this rig is aborted: its learner goes too (unless it has reported its
        // lease's end and is leaving anyway).
        if let Some(run) = self
            .leases
            .on_rig(rig)
            .map(|l| l.run)
            .filter(|&r| !(self.runs[r].finished_report || self.runs[r].yielded))
        {
            if let Some(l) = self.runs[run].learner {
                self.procs.signal(l, libc::SIGKILL);
            }
            self.revoke(run, &why)?;
            if let Some(o) = self.abort(run, &why)? {
                return Ok(Some(o));
            }
        }
        if let Some(t) = self.tests.remove(rig) {
            self.procs.signal(t.proc, libc::SIGKILL);
        }
        if status.success() && policy == Restart::OnFailure {
            return self.quarantine(rig, &format!("{why} on its own (restart = on-failure)"));
        }
        self.restart_rig(rig, why).await
    }

    /// Restarts the actors of a faulty `rig` (it then tests itself), or quarantines it past
    /// its restart budget.
    async fn restart_rig(&mut self, rig: &str, why: String) -> Step {
        let old: Vec<u32> = self
            .procs
            .running()
            .filter(|q| q.scope() == rig)
            .map(|q| q.pid)
            .collect();
        let sup = &self.exp.supervision;
        let window = Duration::from_secs_f64(sup.restart_window_s);
        match self.pool.fault(rig, self.procs, sup.max_restarts, window) {
            Fault::Quarantined => self.quarantine(
                rig,
                &format!(
                    "{why}: more than {} restarts within {window:?}",
                    sup.max_restarts
                ),
            ),
            Fault::Restart(n) => {
                wait_dead(&old, Duration::from_secs(5)).await;
                let backoff = sup.backoff_s * f64::from(1u32 << (n - 1).min(6));
                tokio::time::sleep(Duration::from_secs_f64(backoff)).await;
                let spec = self
                    .exp
                    .rigs
                    .iter()
                    .find(|r| r.id == rig)
                    .ok_or_else(|| anyhow::anyhow!("rig {rig} is not in the experiment"))?;
                let ids = self.spawn_rig(spec, &self.pool.instance(rig))?;
                self.pool.restarted(rig, ids);
                self.journal.append(&Event::RigRestarted {
                    rig: rig.to_string(),
                    restarts: n,
                    reason: why.clone(),
                })?;
                tracing::warn!("{rig} restarted ({n}): {why}");
                self.start_self_test(rig)?;
                Ok(None)
            }
        }
    }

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
                    self.leases.running(&mut self.pool, run);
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
            Inbound::Heartbeat(hb) => self.procs.heartbeat(hb.pid),
            Inbound::Malformed(why) => tracing::warn!("malformed control message: {why}"),
        }
        Ok(None)
    }

    /// The run with id `run_id`, if it is one of this stage's.
    fn run_index(&self, run_id: &str) -> Option<usize> {
        self.stage
            .runs
            .iter()
            .copied()
            .find(|&i| self.runs[i].spec.run_id() == run_id)
    }

    /// The learner of `run` reported its lease's end: journaled and synced, it is released
    /// (it waits for this, so its reports cannot be lost to an early exit), and its rig is
    /// `Resetting` until the process is gone.
    fn leaving(&mut self, run: usize) -> anyhow::Result<()> {
        self.journal.sync()?;
        if let Some(rig) = self.leases.of_run(run).map(|l| l.rig.clone()) {
            self.pool.set_state(&rig, RigState::Resetting);
        }
        if let Some(l) = self.runs[run].learner {
            self.procs.signal(l, libc::SIGTERM);
        }
        if let (Some(_), Some(rig)) = (self.runs[run].exited_at, self.runs[run].rig.clone()) {
            // The learner exited before its report arrived.
            self.lease_over(run, &rig)?;
        }
        Ok(())
    }

    /// A self-test reported: journaled; a failure quarantines the rig, a pass releases the
    /// test process (the rig is idle once it is gone).
    fn self_test_reported(&mut self, instance: &str, passed: bool, detail: String) -> Step {
        let Some(rig) = self
            .tests
            .iter()
            .find(|(_, t)| t.instance == instance)
            .map(|(r, _)| r.clone())
        else {
            return Ok(None); // a stale test of an earlier start of the rig
        };
        self.journal.append(&Event::SelfTest {
            rig: rig.clone(),
            passed,
            detail: detail.clone(),
        })?;
        if !passed {
            return self.quarantine(&rig, &format!("self-test failed: {detail}"));
        }
        if let Some(t) = self.tests.get_mut(&rig) {
            t.passed = Some(true);
            self.procs.signal(t.proc, libc::SIGTERM);
        }
        Ok(None)
    }

    /// Once a second: hung or late processes are killed (a learner's lease is revoked
    /// first), and overdue leases are revoked.
    fn on_tick(&mut self) -> Step {
        let activity = Duration::from_secs_f64(self.exp.timeouts.activity_s);
        let startup = Duration::from_secs_f64(self.exp.supervision.startup_s);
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
            }
            self.procs.signal(p.id, libc::SIGKILL);
            self.procs.heard(p.id);
        }
        for lease in self.leases.overdue(Instant::now()) {
            let why = format!(
                "lease {} on {} passed its deadline of {} s",
                lease.id, lease.rig, self.exp.leases.deadline_s
            );
            self.progress.note(&why);
            self.revoke(lease.run, &why)?;
            if let Some(l) = self.runs[lease.run].learner {
                self.procs.signal(l, libc::SIGKILL);
            }
        }
        self.progress.rigs(&self.pool, &self.leases, self.runs);
        Ok(None)
    }
}
