//! Stand-in rigs, for the cluster benchmarks (`temper agent --stand-in-record-ms MS`): an
//! agent that plays every process the orchestrator asks it for, and starts none. Its rig
//! actors only send heartbeats; its self-tests pass at once; its coin learners send one
//! synthetic episode every `MS` (with the checkpoint a learner would send), and yield or
//! finish as their lease says. So the orchestrator does all its work of a lab (registration,
//! leases, records, checkpoints, heartbeats, journal) against as many hosts as a bench wants,
//! with no actor process on this machine.
//!
//! A synthetic episode carries the time it was sent (Unix ns) in its `seed`, so a bench can
//! time the way from a learner to the journal. Each time a rig's next learner is asked for,
//! the agent appends the rig's idle time since its last learner ended to
//! `<work dir>/stand-in.jsonl` (`{"rig", "idle_us"}`): the lease grant latency as the rig sees
//! it.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use temper_cluster::wire::{HostEvent, StartProcess};
use temper_learner::{Checkpoint, CoinLearnerConfig, LearnerConfig};
use temper_protocol::control::{ActorKind, CoinEnding, EpisodeRecord, Phase, Report};
use tokio::sync::mpsc::UnboundedSender;

/// The events of one stand-in process, which stop for good once it has exited.
#[derive(Clone)]
struct Outbox {
    tx: UnboundedSender<HostEvent>,
    exited: Arc<Mutex<bool>>,
}

impl Outbox {
    /// Sends `ev` unless the process has exited; false once it has.
    fn send(&self, ev: HostEvent) -> bool {
        let exited = self.exited.lock().unwrap_or_else(|e| e.into_inner());
        !*exited && self.tx.send(ev).is_ok()
    }

    /// Sends its exit with `status` (a raw wait status), once; nothing it sends comes after.
    fn exit(&self, id: u64, status: i32) {
        let mut exited = self.exited.lock().unwrap_or_else(|e| e.into_inner());
        if !*exited {
            *exited = true;
            let _ = self.tx.send(HostEvent::Exit { id, status });
        }
    }
}

/// One stand-in process.
struct Playing {
    rig: String,
    learner: bool,
    outbox: Outbox,
    task: Option<tokio::task::JoinHandle<()>>,
}

/// The stand-in processes of one adoption.
pub struct StandIns {
    period: Duration,
    tx: UnboundedSender<HostEvent>,
    playing: BTreeMap<u64, Playing>,
    /// When each rig's last learner ended.
    idle_since: BTreeMap<String, Instant>,
    stats: Option<std::fs::File>,
}

/// The raw wait status of an exit with `code`.
fn exited_with(code: i32) -> i32 {
    code << 8
}

impl StandIns {
    /// Stand-ins sending a record every `period`, their events into `tx`, their statistics
    /// into `work_dir`.
    pub fn new(period: Duration, tx: UnboundedSender<HostEvent>, work_dir: &Path) -> Self {
        let stats = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(work_dir.join("stand-in.jsonl"))
            .map_err(|e| tracing::warn!("no stand-in statistics: {e}"))
            .ok();
        Self {
            period,
            tx,
            playing: BTreeMap::new(),
            idle_since: BTreeMap::new(),
            stats,
        }
    }

    /// Plays process `s` (its files already in the run folder, its checkpoint at
    /// `checkpoint`); Err names what a stand-in cannot play.
    pub fn start(&mut self, s: &StartProcess, checkpoint: Option<PathBuf>) -> anyhow::Result<()> {
        let outbox = Outbox {
            tx: self.tx.clone(),
            exited: Arc::new(Mutex::new(false)),
        };
        let learner = s.kind == ActorKind::Learner;
        let task = if learner {
            let config = LearnerConfig::parse(Some(&s.config_json))?;
            match config {
                // Passes at once, then waits for the orchestrator's signal, as a self-test does.
                LearnerConfig::SelfTest(_) => {
                    outbox.send(HostEvent::Report {
                        from: Some(s.id),
                        report: Report::SelfTest {
                            rig: s.rig.clone(),
                            passed: true,
                            detail: "a stand-in rig passes at once".into(),
                        },
                        checkpoint: None,
                    });
                    None
                }
                LearnerConfig::Coin(c) => {
                    if let Some(idle) = self.idle_since.remove(&s.rig)
                        && let Some(f) = &mut self.stats
                    {
                        let line = serde_json::json!({
                            "rig": s.rig,
                            "idle_us": idle.elapsed().as_secs_f64() * 1e6,
                        });
                        let _ = writeln!(f, "{line}");
                    }
                    Some(tokio::spawn(coin(
                        s.id,
                        c,
                        checkpoint,
                        self.period,
                        outbox.clone(),
                    )))
                }
                LearnerConfig::Graspability(_) => {
                    anyhow::bail!("a stand-in agent plays coin learners only")
                }
            }
        } else {
            None
        };
        self.playing.insert(
            s.id,
            Playing {
                rig: s.rig.clone(),
                learner,
                outbox,
                task,
            },
        );
        Ok(())
    }

    /// Whether `id` is one of its processes.
    pub fn plays(&self, id: u64) -> bool {
        self.playing.contains_key(&id)
    }

    /// Delivers `signal` to process `id`: it exits as the real one would (0 on SIGTERM or
    /// SIGINT once its work is done, 1 if it was cut short; killed by SIGKILL).
    pub fn signal(&mut self, id: u64, signal: i32) {
        let Some(p) = self.playing.remove(&id) else {
            return;
        };
        let done = p.task.as_ref().is_none_or(|t| t.is_finished());
        if let Some(t) = &p.task {
            t.abort();
        }
        let status = match signal {
            libc::SIGKILL => libc::SIGKILL,
            _ if done => 0,
            _ => exited_with(1),
        };
        p.outbox.exit(id, status);
        if p.learner {
            self.idle_since.insert(p.rig, Instant::now());
        }
    }

    /// The processes still playing (each sends its heartbeats).
    pub fn playing(&self) -> impl Iterator<Item = u64> + '_ {
        self.playing.keys().copied()
    }

    /// Ends every process (the orchestrator is gone).
    pub fn stop_all(&mut self) {
        for p in self.playing.values() {
            if let Some(t) = &p.task {
                t.abort();
            }
        }
        self.playing.clear();
    }
}

/// The Unix time now, ns.
fn unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// A coin learner's lease: `Started`, one synthetic episode (with its checkpoint) every
/// `period` from where the checkpoint left off, then `Yielded` when the lease is used up or
/// `Finished`; it then waits for the orchestrator's signal, as a learner does.
async fn coin(
    id: u64,
    c: CoinLearnerConfig,
    checkpoint: Option<PathBuf>,
    period: Duration,
    out: Outbox,
) {
    let total = c.episodes + c.greedy_episodes;
    let mut sent = checkpoint
        .and_then(|p| Checkpoint::read(&p, &c.run_id).ok().flatten())
        .map_or(0, |k| k.records);
    let report = |report: Report, checkpoint: Option<Vec<u8>>| {
        out.send(HostEvent::Report {
            from: Some(id),
            report,
            checkpoint,
        })
    };
    let started = Report::Started {
        run_id: c.run_id.clone(),
        pid: std::process::id(),
    };
    if !report(started, None) {
        return;
    }
    let mut lease = c.lease.start();
    let mut tick = tokio::time::interval(period.max(Duration::from_micros(1)));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    while sent < total {
        if lease.used_up() {
            let _ = report(
                Report::Yielded {
                    run_id: c.run_id.clone(),
                    records: sent,
                },
                None,
            );
            return;
        }
        tick.tick().await;
        let (phase, episode) = match sent.checked_sub(c.episodes) {
            None => (Phase::Train, sent),
            Some(greedy) => (Phase::Greedy, greedy),
        };
        let record = Report::Episode(EpisodeRecord {
            run_id: c.run_id.clone(),
            episode,
            phase,
            seed: unix_ns(),
            actions: 1,
            clamped: 0,
            episode_return: 20.0,
            ending: CoinEnding::ClosedCoinGone,
            grasp_time_s: 0.0,
            malformed_datagrams: 0,
        });
        sent += 1;
        lease.served_one();
        let bytes = Checkpoint::new(&c.run_id, sent, record.clone(), &())
            .ok()
            .and_then(|k| temper_protocol::codec::encode(&k).ok());
        if !report(record, bytes) {
            return;
        }
    }
    let _ = report(
        Report::Finished {
            run_id: c.run_id.clone(),
            episodes: sent,
        },
        None,
    );
}
