//! One experiment run from start to end: the journal, the run's iceoryx2 domain and control
//! plane, one supervised stage per experiment kind, and the outputs.
//!
//! Once the run has started (its journal is open), it ends the same way whatever happens: a
//! complete run, a failed or interrupted one, an error of the orchestrator, even a panic. Every
//! process is stopped, the records still queued are journaled, the journal's end is written,
//! the run's iceoryx2 domain is cleaned, and `summary.csv`, the figures and `report.md` are
//! written from what the journal holds. Only then is an error returned.

use std::collections::HashSet;
use std::future::Future;
use std::panic::AssertUnwindSafe;
use std::path::Path;
use std::pin::Pin;
use std::process::ExitStatus;
use std::task::{Context, Poll};

use temper_protocol::PROTOCOL_VERSION;
use temper_runtime::Domain;
use tokio::sync::mpsc::{self, UnboundedReceiver};

use super::control_plane::{ControlPlane, Inbound};
use super::processes::Processes;
use super::stage::{Io, RunState, Seen, Stage, journal_record};
use super::{Outcome, clean_stale_domains};
use crate::experiment::Experiment;
use crate::record::journal::{Event, JOURNAL_FILE, Journal};
use crate::record::runs::{self, Planned};
use crate::reports::{self, Outputs};

/// How a run ended, and what it wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Ended {
    /// How it ended.
    pub outcome: Outcome,
    /// The outputs written from its journal.
    pub outputs: Outputs,
}

/// Runs `exp` with outputs in `out`; returns how it ended and the outputs it wrote. With
/// `resume`, `out` holds the journal of an earlier start: its finished runs are skipped,
/// unfinished ones run again from their seed (records already journaled are not journaled
/// twice), and runs the grid gained are added. The journal and (for the runs that finished)
/// the summary, figures and report are written whatever the outcome, and also when the run
/// fails with an error after its start (the error is returned after that).
pub async fn run(exp: &Experiment, out: &Path, resume: bool) -> anyhow::Result<Ended> {
    let (plan, journal, seen, finished_before) = prepare(exp, out, resume)?;
    static RUN_COUNTER: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let tag = format!(
        "e{}",
        RUN_COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
    );
    let domain = Domain::for_this_process(&tag)?;
    let (exit_tx, exits) = mpsc::unbounded_channel::<(usize, ExitStatus)>();
    let (in_tx, inbound) = mpsc::unbounded_channel();
    let mut live = Live {
        journal,
        seen,
        runs: plan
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
                failure: None,
                done: finished_before.contains(s.run_id()),
            })
            .collect(),
        procs: Processes::new(domain.prefix(), exit_tx.clone()),
        exits,
        inbound,
        control: None,
        cluster: None,
        lost_hosts: Default::default(),
    };
    let sinks = crate::cluster::Sinks {
        exits: exit_tx,
        inbound: in_tx.clone(),
    };
    let ran = match CatchUnwind(Box::pin(live.stages(exp, out, &domain, in_tx, sinks))).await {
        Ok(ran) => ran,
        Err(panic) => Err(anyhow::anyhow!("the orchestrator panicked: {panic}")),
    };
    let status = match &ran {
        Ok(Outcome::Complete) => "complete".to_string(),
        Ok(Outcome::Failed(m)) => format!("failed: {m}"),
        Ok(Outcome::Interrupted) => "interrupted".into(),
        Err(e) => format!("failed: {e:#}"),
    };
    let ended = live.end(exp, status).await;
    if let Some(c) = live.cluster.take() {
        c.close().await;
    }
    clean(&domain);
    let outputs = reports::write_outputs(out, exp);
    match (ran, ended, outputs) {
        (Ok(outcome), Ok(()), Ok(outputs)) => Ok(Ended { outcome, outputs }),
        (Err(e), ended, outputs) => {
            if let Err(why) = ended {
                tracing::warn!("while ending the failed run: {why:#}");
            }
            match outputs {
                Ok(_) => Err(e.context(format!(
                    "the experiment failed after it started; {} has what it ran",
                    out.join("report.md").display()
                ))),
                Err(why) => Err(e.context(format!("and its outputs cannot be written: {why:#}"))),
            }
        }
        (Ok(_), Err(e), _) | (Ok(_), Ok(()), Err(e)) => Err(e),
    }
}

/// Everything before the start: the output folder, what an earlier start left (with
/// `resume`), the copy of the experiment file, the plan, and the journal with its first line.
/// An error here has started nothing.
fn prepare(
    exp: &Experiment,
    out: &Path,
    resume: bool,
) -> anyhow::Result<(Vec<Planned>, Journal, Seen, HashSet<String>)> {
    if let Some(why) = crate::experiment::real_rig::undrivable(&exp.rigs) {
        anyhow::bail!(why);
    }
    clean_stale_domains();
    std::fs::create_dir_all(out)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    let earlier = if resume {
        Some(crate::record::resume::earlier(exp, out)?)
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
    Ok((plan, journal, seen, finished_before))
}

/// A started run: what its end needs, whatever stopped it.
struct Live {
    journal: Journal,
    seen: Seen,
    runs: Vec<RunState>,
    procs: Processes,
    exits: UnboundedReceiver<(usize, ExitStatus)>,
    inbound: UnboundedReceiver<Inbound>,
    control: Option<ControlPlane>,
    /// The lab's other hosts, when the experiment has a `[cluster]`.
    cluster: Option<crate::cluster::Cluster>,
    /// Hosts lost and not yet back.
    lost_hosts: std::collections::BTreeMap<String, std::time::Instant>,
}

impl Live {
    /// The control plane, then one stage per kind, in the file's order: its rigs start, its
    /// runs go, its rigs stop. A stage's fault is an [`Outcome::Failed`]; an error of the
    /// orchestrator itself is returned as one.
    async fn stages(
        &mut self,
        exp: &Experiment,
        out: &Path,
        domain: &Domain,
        reports: tokio::sync::mpsc::UnboundedSender<Inbound>,
        sinks: crate::cluster::Sinks,
    ) -> anyhow::Result<Outcome> {
        self.control = Some(ControlPlane::start(domain.prefix(), reports)?);
        let hosts = match &exp.cluster {
            Some(settings) => {
                let cluster = crate::cluster::Cluster::start(settings, sinks).await?;
                self.procs
                    .with_hosts(cluster.requests(), &std::path::absolute(out)?);
                self.cluster = Some(cluster);
                self.place_rigs(exp, settings).await?
            }
            None => Default::default(),
        };
        let mut outcome = Outcome::Complete;
        for kind in exp.kinds() {
            let stage = Stage {
                kind,
                out,
                runs: (0..self.runs.len())
                    .filter(|&i| self.runs[i].spec.kind() == kind && !self.runs[i].done)
                    .collect(),
                hosts: &hosts,
            };
            let io = Io {
                procs: &mut self.procs,
                seen: &mut self.seen,
                journal: &mut self.journal,
                inbound: &mut self.inbound,
                exits: &mut self.exits,
                lost_hosts: &mut self.lost_hosts,
            };
            outcome = match crate::supervision::supervise(exp, &stage, &mut self.runs, io).await {
                Ok(o) => o,
                Err(e) => Outcome::Failed(format!("{e:#}")),
            };
            self.procs
                .stop_all(&mut self.exits, exp.timeouts.stop_s.duration())
                .await;
            if outcome != Outcome::Complete {
                break;
            }
        }
        Ok(outcome)
    }

    /// Stops every process and the control plane, journals what was still queued (episodes
    /// that finished while the experiment was stopping are journaled too, never dropped), and
    /// writes the journal's end with `status`.
    async fn end(&mut self, exp: &Experiment, status: String) -> anyhow::Result<()> {
        self.procs
            .stop_all(&mut self.exits, exp.timeouts.stop_s.duration())
            .await;
        let stopped = self.control.take().map_or(Ok(()), ControlPlane::stop);
        while let Ok(msg) = self.inbound.try_recv() {
            let (report, host) = match msg {
                Inbound::Report(report) => (report, None),
                Inbound::Remote { report, host, .. } => (report, Some(host)),
                _ => continue,
            };
            match crate::record::journal::recorded(&report, host.as_deref()) {
                Some(event) => self.journal.append(&event)?,
                None => {
                    journal_record(&self.runs, &mut self.seen, &mut self.journal, report)?;
                }
            }
        }
        let finished = self.runs.iter().filter(|r| r.done).count();
        self.journal.append(&Event::ExperimentEnded {
            status,
            runs_finished: finished,
        })?;
        self.journal.sync()?;
        stopped
    }
}

impl Live {
    /// Waits for the hosts the rigs' placement needs, journaling each host that registers or
    /// is refused meanwhile; a rig no host has taken by `hosts_s` is an error naming it (and
    /// nothing has been started).
    async fn place_rigs(
        &mut self,
        exp: &Experiment,
        settings: &temper_cluster::ClusterSettings,
    ) -> anyhow::Result<crate::cluster::placement::Placement> {
        use crate::cluster::ClusterEvent;
        use tokio::signal::unix::{SignalKind, signal};
        let deadline = tokio::time::Instant::now() + settings.hosts_s.duration();
        let mut hosts = std::collections::BTreeMap::new();
        let (mut sigint, mut sigterm) = (
            signal(SignalKind::interrupt())?,
            signal(SignalKind::terminate())?,
        );
        loop {
            match crate::cluster::placement::place(&exp.rigs, &hosts) {
                Ok(p) => return Ok(p),
                Err(unplaced) if tokio::time::Instant::now() >= deadline => anyhow::bail!(
                    "after {} s, no host can take every rig: {unplaced} (hosts up: {})",
                    settings.hosts_s.get(),
                    if hosts.is_empty() {
                        "none".to_string()
                    } else {
                        hosts.keys().cloned().collect::<Vec<_>>().join(", ")
                    }
                ),
                Err(_) => {}
            }
            let msg = tokio::select! {
                _ = sigint.recv() => anyhow::bail!("interrupted while waiting for hosts"),
                _ = sigterm.recv() => anyhow::bail!("terminated while waiting for hosts"),
                m = tokio::time::timeout_at(deadline, self.inbound.recv()) => match m {
                    Ok(Some(msg)) => msg,
                    Ok(None) => anyhow::bail!("the cluster stopped while waiting for hosts"),
                    Err(_) => continue,
                },
            };
            match msg {
                Inbound::Cluster(ClusterEvent::Joined(info)) => {
                    println!(
                        "temper: host {} joined ({} CPUs, labels [{}])",
                        info.name,
                        info.cpus,
                        info.labels.join(", ")
                    );
                    self.journal.append(&Event::HostJoined {
                        host: info.name.clone(),
                        labels: info.labels.clone(),
                        cpus: info.cpus,
                        temper_version: info.temper_version.clone(),
                        rejoined: false,
                    })?;
                    hosts.insert(info.name.clone(), info);
                }
                Inbound::Cluster(ClusterEvent::Refused { peer, why }) => {
                    println!("temper: refused {peer}: {why}");
                    self.journal.append(&Event::HostRefused {
                        peer,
                        reason: why.to_string(),
                    })?;
                }
                Inbound::Cluster(ClusterEvent::Lost(host)) => {
                    hosts.remove(&host);
                }
                other => tracing::debug!("before the start: {other:?}"),
            }
        }
    }
}

/// Removes what the run's processes left of its iceoryx2 domain in /dev/shm.
fn clean(domain: &Domain) {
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
}

/// A future that turns a panic while it is polled into an error with the panic's message, so
/// a run that panics still ends as every other run does.
struct CatchUnwind<F>(Pin<Box<F>>);

/// A panic caught while polling, with its message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
struct Panicked(String);

impl<F: Future> Future for CatchUnwind<F> {
    type Output = Result<F::Output, Panicked>;

    fn poll(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        let inner = self.0.as_mut();
        match std::panic::catch_unwind(AssertUnwindSafe(|| inner.poll(cx))) {
            Ok(Poll::Ready(v)) => Poll::Ready(Ok(v)),
            Ok(Poll::Pending) => Poll::Pending,
            Err(payload) => Poll::Ready(Err(Panicked(panic_message(payload.as_ref())))),
        }
    }
}

/// The text a panic was raised with.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_while_polled_is_an_error_with_its_message_and_a_value_passes_through() {
        let rt = tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap();
        let fine = rt.block_on(CatchUnwind(Box::pin(async { 7 })));
        assert_eq!(fine, Ok(7));
        let late = rt.block_on(CatchUnwind(Box::pin(async {
            tokio::task::yield_now().await;
            if std::hint::black_box(true) {
                panic!("a value after the first poll");
            }
            7
        })));
        assert_eq!(late, Err(Panicked("a value after the first poll".into())));
        let formatted = rt.block_on(CatchUnwind(Box::pin(async {
            if true {
                panic!("run {} of {}", 3, 4);
            }
        })));
        assert_eq!(formatted, Err(Panicked("run 3 of 4".into())));
    }
}
