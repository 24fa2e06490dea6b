//! The supervisor's leases: granting them, starting a lease's learner from its run's
//! checkpoint, and the end of a lease.

use super::*;

impl Supervisor<'_> {
    /// Grants every lease it can and starts their learners.
    pub(super) fn grant_leases(&mut self) -> anyhow::Result<()> {
        let mut granted = false;
        while let Some(grant) = self.leases.grant(&mut self.pool, Instant::now())? {
            self.start_learner(grant)?;
            granted = true;
        }
        // The rigs' lines change with a grant; otherwise the tick refreshes them, not every
        // record.
        if granted {
            self.progress.rigs(&self.pool, &self.leases, self.runs);
        }
        Ok(())
    }

    /// The checkpoint file of run `run`.
    pub(super) fn checkpoint_path(&self, run: usize) -> PathBuf {
        self.stage
            .out
            .join("checkpoints")
            .join(format!("{}.ckpt", self.runs[run].spec.run_id()))
    }

    /// Makes the run's checkpoint agree with the journal before a learner restores from it: a
    /// record the checkpoint holds and the journal lacks (it was in flight when the learner or
    /// the orchestrator died) is journaled from the checkpoint; a checkpoint further ahead than
    /// that (records lost) is set aside, and the run goes on from its seed instead.
    pub(super) fn reconcile_checkpoint(
        &mut self,
        run: usize,
        path: &std::path::Path,
    ) -> anyhow::Result<()> {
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
    pub(super) fn start_learner(&mut self, g: Grant) -> anyhow::Result<()> {
        self.write_held(Some(g.run))?;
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
                &self.rig_placement(&g.rig),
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
            host: self.stage.hosts.get(&g.rig).cloned(),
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
        r.revoked = None;
        r.failure = None;
        Ok(())
    }

    /// A leased learner exited cleanly: with its end reported, the lease is over and the rig
    /// is free again (its learner is gone); a finished run is done, a yielded one waits for its
    /// next lease.
    pub(super) fn lease_over(&mut self, run: usize, rig: &str) -> Step {
        let r = &self.runs[run];
        if !(r.finished_report || r.yielded) || r.exited_at.is_none() {
            return Ok(None);
        }
        let how = if r.finished_report {
            "finished"
        } else {
            "quantum"
        };
        if let Some(lease) = self.leases.end(&mut self.pool, run)? {
            self.journal.append(&Event::LeaseEnded {
                lease: lease.id,
                run_id: self.runs[run].spec.run_id().to_string(),
                rig: rig.to_string(),
                served: lease.served,
                how: how.into(),
            })?;
        }
        if self.pool.state(rig) == RigState::Resetting {
            self.pool.move_to(rig, RigState::Idle)?;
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

    /// The run with id `run_id`, if it is one of this stage's.
    pub(super) fn run_index(&self, run_id: &str) -> Option<usize> {
        self.stage
            .runs
            .iter()
            .copied()
            .find(|&i| self.runs[i].spec.run_id() == run_id)
    }

    /// The learner of `run` reported its lease's end: journaled and synced, it is released
    /// (it waits for this, so its reports cannot be lost to an early exit), and its rig is
    /// `Resetting` until the process is gone.
    pub(super) fn leaving(&mut self, run: usize) -> anyhow::Result<()> {
        self.journal.sync()?;
        // A rig that faulted meanwhile stays in its self-test (or out, if quarantined).
        if let Some(rig) = self.leases.of_run(run).map(|l| l.rig.clone())
            && matches!(self.pool.state(&rig), RigState::Leased | RigState::Running)
        {
            self.pool.move_to(&rig, RigState::Resetting)?;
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
}
