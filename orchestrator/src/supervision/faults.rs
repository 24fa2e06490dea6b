//! The supervisor's rigs and faults: starting a rig and its self-test, process exits, aborted
//! attempts, revoked leases, restarts and quarantine.

use super::*;

impl Supervisor<'_> {
    /// Starts the actors of `rig` serving as `instance` (see [`RigPool::instance`]); returns
    /// their process-table ids.
    pub(super) fn spawn_rig(
        &mut self,
        rig: &RigSpec,
        instance: &str,
    ) -> anyhow::Result<Vec<usize>> {
        let bus = match rig {
            RigSpec::Sim(sim) if sim.servo_bus == ServoBusKind::EmulatedDynamixel => {
                Some(EmulatedBus::new(self.stage.out, instance, self.stage.kind)?)
            }
            _ => None,
        };
        let mut ids = Vec::new();
        // The simulator (a real rig's presenter) comes first: an emulated bus's driver needs
        // the terminal it opens, and the self-test the scene it serves.
        for (kind, config) in rig_actors(self.exp, self.stage.kind, rig, self.stage.out)? {
            let config = match (&bus, kind) {
                (Some(b), ActorKind::Simulator) => b.simulator_config(&config)?,
                (Some(b), ActorKind::GripperDriver) => {
                    let wait = self.exp.timeouts.connect_s.duration();
                    b.gripper_config(&config, &b.wait_for_port(wait)?)?
                }
                (Some(b), ActorKind::ArmDriver) => {
                    b.arm_config(&config, self.exp.timeouts.connect_s.duration())?
                }
                _ => config,
            };
            // The learner sets its own spin (`spin_us`); of the rig, only the drivers spin.
            let placement = Placement {
                spin_us: match kind {
                    ActorKind::GripperDriver | ActorKind::ArmDriver => rig.driver_spin_us(),
                    _ => 0,
                },
                // The recorder places itself, off the rig's CPUs (see its `rig_cpus`).
                cpus: match kind {
                    ActorKind::Recorder => Vec::new(),
                    _ => rig.cpus().to_vec(),
                },
                host: self.stage.hosts.get(rig.id()).cloned(),
            };
            let p = self.procs.spawn(
                kind,
                instance,
                &config,
                &placement,
                Purpose::Rig(rig.id().to_string()),
            )?;
            ids.push(p.id);
        }
        Ok(ids)
    }

    /// Where `rig`'s learners and self-tests run: on the rig's CPUs, with no spin of the
    /// runtime's (a learner spins as its `spin_us` says).
    pub(super) fn rig_placement(&self, rig: &str) -> Placement {
        let cpus = self
            .exp
            .rigs
            .iter()
            .find(|r| r.id() == rig)
            .map(RigSpec::cpus);
        Placement::on(
            cpus.unwrap_or_default(),
            self.stage.hosts.get(rig).map(String::as_str),
        )
    }

    /// Starts `rig`'s self-test process (the rig is in `SelfTest` until it ends).
    pub(super) fn start_self_test(&mut self, rig: &str) -> anyhow::Result<()> {
        let live = self.stage.kind == ExperimentKind::Graspability
            && self.exp.graspability_settings().pair_source == PairSourceSetting::Live;
        let config = LearnerConfig::SelfTest(SelfTestConfig {
            rig: match self.stage.kind {
                ExperimentKind::Graspability => RigProblem::Graspability,
                ExperimentKind::Coin => RigProblem::Coin,
            },
            connect_timeout_s: self.exp.timeouts.connect_s,
            reply_timeout_s: temper_protocol::Seconds::new(crate::deployment::self_test_reply_s(
                self.exp,
            ))?,
            pair_source: if live {
                LearnerPairSource::Live
            } else {
                LearnerPairSource::Fixture
            },
            // A real rig is checked on the object on its table; a sim rig on the cube.
            object: self
                .exp
                .rigs
                .iter()
                .find(|r| r.id() == rig)
                .and_then(RigSpec::object)
                .unwrap_or(temper_protocol::s0_world::ObjectKind::Cube),
        });
        let instance = self.pool.instance(rig);
        let p = self.procs.spawn(
            ActorKind::Learner,
            &instance,
            &serde_json::to_string(&config)?,
            &self.rig_placement(rig),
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
        self.pool.move_to(rig, RigState::SelfTest)?;
        Ok(())
    }

    /// The restart policy of process `p`'s kind.
    pub(super) fn policy(&self, p: &Proc) -> Restart {
        self.exp.supervision.policy(p.kind)
    }

    /// Journals that process `p` ended with `status`; returns the description.
    pub(super) fn actor_failed(&mut self, p: &Proc, status: &str) -> anyhow::Result<String> {
        self.journal.append(&Event::ActorFailed {
            kind: p.kind.name().into(),
            rig: p.scope().into(),
            // A process another host never started has no pid.
            pid: (p.pid != 0).then_some(p.pid),
            host: p.host.clone(),
            status: status.into(),
        })?;
        Ok(format!("{} exited with {status}", p.describe()))
    }

    pub(super) async fn on_exit(&mut self, id: usize, status: ExitStatus) -> Step {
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
                let died = self.actor_failed(&p, &describe_status(&status))?;
                // A learner killed because its lease was taken back died of that.
                let why = match self.runs[run].revoked.take() {
                    Some(cause) => format!("{cause}; its learner was killed"),
                    None => died,
                };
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
    pub(super) async fn self_test_exited(
        &mut self,
        rig: &str,
        id: usize,
        status: &ExitStatus,
    ) -> Step {
        if self.tests.get(rig).is_none_or(|t| t.proc != id) {
            return Ok(None); // the self-test of a rig that has been restarted since
        }
        let test = self.tests.remove(rig).map(|t| t.passed);
        match test {
            Some(Some(true)) => {
                self.pool.move_to(rig, RigState::Idle)?;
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

    /// Takes back `run`'s lease (its learner died or must go), journaled with `why`.
    pub(super) fn revoke(&mut self, run: usize, why: &str) -> anyhow::Result<()> {
        if let Some(lease) = self.leases.revoke(&mut self.pool, run)? {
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
    pub(super) fn abort(&mut self, run: usize, why: &str) -> Step {
        self.runs[run].aborted += 1;
        self.journal_aborted(run, why)?;
        self.journal.sync()?;
        let r = &self.runs[run];
        if r.aborted >= self.exp.supervision.max_attempts {
            return Ok(Some(Outcome::Failed(format!(
                "run {} was aborted {} times; the last: {why}",
                r.spec.run_id(),
                r.aborted
            ))));
        }
        self.reset_attempt(run);
        let object = object_of(&self.runs[run].spec);
        self.leases.request(run, &object);
        Ok(None)
    }

    /// Journals that `run`'s current attempt was aborted for `why`.
    pub(super) fn journal_aborted(&mut self, run: usize, why: &str) -> std::io::Result<()> {
        let r = &self.runs[run];
        let reason = match &r.failure {
            Some(f) => format!("{why}: {f}"),
            None => why.to_string(),
        };
        self.journal.append(&Event::RunAborted {
            run_id: r.spec.run_id().to_string(),
            rig: r.rig.clone().unwrap_or_default(),
            reason,
            attempt: r.aborted,
        })
    }

    /// Forgets `run`'s aborted attempt: no learner, nothing reported; it goes on from its
    /// checkpoint with its next lease.
    pub(super) fn reset_attempt(&mut self, run: usize) {
        let r = &mut self.runs[run];
        r.learner = None;
        r.exited_at = None;
        r.finished_report = false;
        r.yielded = false;
    }

    /// Takes `rig` out of the experiment for `why`.
    pub(super) fn quarantine(&mut self, rig: &str, why: &str) -> Step {
        if let Some(t) = self.tests.remove(rig) {
            self.procs.signal(t.proc, libc::SIGKILL);
        }
        for id in self.pool.quarantine(rig)? {
            self.procs.signal(id, libc::SIGKILL);
        }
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
    pub(super) async fn rig_actor_exited(
        &mut self,
        p: &Proc,
        rig: &str,
        status: &ExitStatus,
    ) -> Step {
        let why = self.actor_failed(p, &describe_status(status))?;
        let history = self.pool.history(rig).cloned().unwrap_or_default();
        let decision = RestartPolicy::of(&self.exp.supervision).after_exit(
            self.policy(p),
            status.success(),
            &history,
            Instant::now(),
        );
        if decision == Decision::FailExperiment {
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
        self.act_on(rig, decision, why).await
    }

    /// A fault of `rig` (its self-test died): restarted or quarantined as the restart policy
    /// decides.
    pub(super) async fn restart_rig(&mut self, rig: &str, why: String) -> Step {
        let history = self.pool.history(rig).cloned().unwrap_or_default();
        let decision =
            RestartPolicy::of(&self.exp.supervision).after_fault(&history, Instant::now());
        self.act_on(rig, decision, why).await
    }

    /// Carries out the restart policy's `decision` about a fault of `rig` (`why`): restarts
    /// its actors after the backoff (it then tests itself), or quarantines it.
    pub(super) async fn act_on(&mut self, rig: &str, decision: Decision, why: String) -> Step {
        let sup = &self.exp.supervision;
        let window = sup.restart_window_s.duration();
        match decision {
            Decision::FailExperiment => Ok(Some(Outcome::Failed(why))),
            Decision::Quarantine(Why::ExitedOnItsOwn) => {
                self.quarantine(rig, &format!("{why} on its own (restart = on-failure)"))
            }
            Decision::Quarantine(Why::TooManyRestarts) => self.quarantine(
                rig,
                &format!(
                    "{why}: more than {} restarts within {window:?}",
                    sup.max_restarts
                ),
            ),
            Decision::Restart { n, backoff } => {
                let old: Vec<u32> = self
                    .procs
                    .running()
                    .filter(|q| q.scope() == rig && q.host.is_none())
                    .map(|q| q.pid)
                    .collect();
                for id in self.pool.restarting(rig, n, Instant::now(), window)? {
                    self.procs.signal(id, libc::SIGKILL);
                }
                wait_dead(&old, Duration::from_secs(5)).await;
                tokio::time::sleep(backoff).await;
                let spec = self
                    .exp
                    .rigs
                    .iter()
                    .find(|r| r.id() == rig)
                    .ok_or_else(|| anyhow::anyhow!("rig {rig} is not in the experiment"))?;
                let ids = self.spawn_rig(spec, &self.pool.instance(rig))?;
                self.pool.restarted(rig, ids)?;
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

    /// A self-test reported: journaled; a failure quarantines the rig, a pass releases the
    /// test process (the rig is idle once it is gone).
    pub(super) fn self_test_reported(
        &mut self,
        instance: &str,
        passed: bool,
        detail: String,
    ) -> Step {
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
}
