//! The supervisor's hosts, in a lab of several: reports that come through an agent (fenced to
//! the learner that holds the run's lease, its checkpoint kept here), hosts joining and lost,
//! refusals, and the answers to start requests.

use super::*;
use crate::cluster::ClusterEvent;

impl Supervisor<'_> {
    /// A report from another host: refused (and journaled as refused) unless it comes from the
    /// learner that holds its run's lease now; otherwise the learner's checkpoint is kept as
    /// the run's, then the report is handled as a local one.
    pub(super) fn remote_report(
        &mut self,
        host: String,
        from: Option<usize>,
        report: Report,
        checkpoint: Option<Vec<u8>>,
    ) -> Step {
        if let Some(event) = journal::recorded(&report, Some(&host)) {
            self.journal.append(&event)?;
            return Ok(None);
        }
        let run = crate::cluster::agent::run_of(&report).and_then(|r| self.run_index(r));
        if let Some(run) = run {
            let holder = self.runs[run].learner;
            let live = from.is_some() && holder == from && self.runs[run].revoked.is_none();
            if !live {
                let reason = match (from, holder) {
                    (None, _) => "its host does not know which learner sent it".to_string(),
                    (Some(f), Some(h)) if f != h => format!(
                        "its learner (process {f}) no longer holds the run's lease (process {h} does)"
                    ),
                    _ => "its learner's lease was revoked".to_string(),
                };
                tracing::warn!(
                    "a record of run {} from host {host} refused: {reason}",
                    self.runs[run].spec.run_id()
                );
                self.journal.append(&Event::RecordRefused {
                    run_id: self.runs[run].spec.run_id().to_string(),
                    host,
                    reason,
                })?;
                return Ok(None);
            }
            if let Some(bytes) = checkpoint {
                // A real rig's trial cannot be replayed to the same bytes: its checkpoint is
                // written at once. A sim rig's is held, and written before the run's next
                // lease, every few seconds, and at the stage's end (see `write_held`).
                let real = self.runs[run]
                    .rig
                    .as_deref()
                    .and_then(|r| self.pool.kind(r))
                    == Some(crate::experiment::RigKind::Real);
                if real {
                    write_atomically(&self.checkpoint_path(run), &bytes)?;
                } else {
                    self.held.insert(run, bytes);
                }
            }
        }
        self.on_inbound(Inbound::Report(report))
    }

    /// A host joined, was refused or lost, or answered a start.
    pub(super) fn cluster_event(&mut self, event: ClusterEvent) -> Step {
        match event {
            ClusterEvent::Joined(info) => {
                let rejoined = self.lost_hosts.remove(&info.name).is_some();
                self.progress.note(&format!(
                    "host {} {} ({} CPUs, labels [{}])",
                    info.name,
                    if rejoined { "rejoined" } else { "joined" },
                    info.cpus,
                    info.labels.join(", ")
                ));
                self.journal.append(&Event::HostJoined {
                    host: info.name.clone(),
                    labels: info.labels,
                    cpus: info.cpus,
                    temper_version: info.temper_version,
                    rejoined,
                })?;
                if rejoined {
                    self.host_back(&info.name)?;
                }
            }
            ClusterEvent::Refused { peer, why } => {
                self.progress.note(&format!("refused {peer}: {why}"));
                self.journal.append(&Event::HostRefused {
                    peer,
                    reason: why.to_string(),
                })?;
            }
            ClusterEvent::Lost(host) => return self.host_lost(&host),
            ClusterEvent::Answered { host, id, answer } => {
                if let Some(why) = self.procs.answered(id as usize, answer) {
                    tracing::warn!("host {host} could not start process {id}: {why}");
                }
            }
        }
        Ok(None)
    }
}

impl Supervisor<'_> {
    /// The rigs placed on `host`.
    fn rigs_on(&self, host: &str) -> Vec<String> {
        self.stage
            .hosts
            .iter()
            .filter(|(_, h)| *h == host)
            .map(|(rig, _)| rig.clone())
            .collect()
    }

    /// `host` is lost, and whatever ran there with it: a host fault, never a failure of the
    /// experiment. Its rigs are unreachable; each run whose learner ran there has its lease
    /// revoked and its attempt aborted (not counted against the run's attempts), and asks for
    /// a lease again only once the host's agent has certainly stopped that learner: two link
    /// leases after the loss. The agent sees the orchestrator go about when the orchestrator
    /// sees it go (each side drops the link a lease after its last keep-alive, sent every
    /// quarter lease) and kills its learners at once; the second lease is the margin for a
    /// loaded host.
    fn host_lost(&mut self, host: &str) -> Step {
        if self.lost_hosts.contains_key(host) {
            return Ok(None);
        }
        let gone = self.procs.forget_host(host);
        self.progress.note(&format!(
            "host {host} lost, with {} process(es)",
            gone.len()
        ));
        self.journal.append(&Event::HostLost {
            host: host.to_string(),
            processes: gone.len(),
        })?;
        let why = format!("host {host} was lost");
        let fence = self
            .exp
            .cluster
            .as_ref()
            .map_or(Duration::ZERO, |c| 2 * c.lease_s.duration());
        let until = Instant::now() + fence;
        for p in &gone {
            if let Purpose::Learner { run, .. } = p.purpose
                && self.runs[run].learner == Some(p.id)
                && !self.runs[run].done
            {
                self.revoke(run, &why)?;
                self.journal_aborted(run, &why)?;
                self.reset_attempt(run);
                self.runs[run].revoked = None;
                self.fenced.push((until, run));
            }
        }
        for rig in self.rigs_on(host) {
            self.tests.remove(&rig);
            if self.pool.state(&rig) != RigState::Quarantined {
                self.pool.unreachable(&rig)?;
            }
        }
        self.journal.sync()?;
        self.lost_hosts.insert(host.to_string(), Instant::now());
        Ok(None)
    }

    /// `host` is back: each of its unreachable rigs starts its actors again there and tests
    /// itself before its next lease.
    fn host_back(&mut self, host: &str) -> anyhow::Result<()> {
        for rig in self.rigs_on(host) {
            if self.pool.state(&rig) != RigState::Unreachable {
                continue;
            }
            let spec = self
                .exp
                .rigs
                .iter()
                .find(|r| r.id() == rig)
                .ok_or_else(|| anyhow::anyhow!("rig {rig} is not in the experiment"))?
                .clone();
            self.pool.move_to(&rig, RigState::SelfTest)?;
            let ids = self.spawn_rig(&spec, &self.pool.instance(&rig))?;
            self.pool.restarted(&rig, ids)?;
            self.start_self_test(&rig)?;
        }
        Ok(())
    }

    /// Every rig still in the experiment is on a lost host, and the last of them was lost more
    /// than `hosts_s` ago: nothing can run, so the experiment fails, naming the hosts, rather
    /// than wait for ever.
    pub(super) fn stranded(&self, now: Instant) -> Option<Outcome> {
        let cluster = self.exp.cluster.as_ref()?;
        let mut left = self
            .exp
            .rigs
            .iter()
            .map(|r| self.pool.state(r.id()))
            .filter(|s| *s != RigState::Quarantined)
            .peekable();
        left.peek()?;
        if !left.all(|s| s == RigState::Unreachable) {
            return None;
        }
        let last = self.lost_hosts.values().max()?;
        let limit = cluster.hosts_s.duration();
        (now.duration_since(*last) > limit).then(|| {
            let hosts: Vec<&str> = self.lost_hosts.keys().map(String::as_str).collect();
            Outcome::Failed(format!(
                "every rig's host is lost ({}) and none came back within hosts_s = {} s",
                hosts.join(", "),
                cluster.hosts_s.get()
            ))
        })
    }

    /// Runs whose fence has passed ask for a lease again.
    pub(super) fn release_fenced(&mut self, now: Instant) {
        let (due, wait): (Vec<_>, Vec<_>) = self.fenced.drain(..).partition(|(t, _)| *t <= now);
        self.fenced = wait;
        for (_, run) in due {
            let object = object_of(&self.runs[run].spec);
            self.leases.request(run, &object);
        }
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename: the old file or the new
/// one, never half of one.
impl Supervisor<'_> {
    /// Writes the remote checkpoints held (of run `only`, or all). Holding them keeps a file
    /// rename off every record of a remote learner; the disk lags by a few seconds, and a
    /// checkpoint behind the journal is safe: its learner replays the records between, to the
    /// same bytes, and the journal takes none twice.
    pub(super) fn write_held(&mut self, only: Option<usize>) -> std::io::Result<()> {
        let runs: Vec<usize> = match only {
            Some(run) => self
                .held
                .contains_key(&run)
                .then_some(run)
                .into_iter()
                .collect(),
            None => self.held.keys().copied().collect(),
        };
        for run in runs {
            if let Some(bytes) = self.held.remove(&run) {
                write_atomically(&self.checkpoint_path(run), &bytes)?;
            }
        }
        Ok(())
    }
}

fn write_atomically(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = path.with_extension("incoming");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
