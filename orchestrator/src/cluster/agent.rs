//! `temper agent`: the process each rig PC or compute box of a lab runs.
//!
//! It dials the orchestrator, registers its host (name, labels, CPUs, memory, versions, real
//! rigs), and then does on its host what the orchestrator asks: it starts `temper actor …`
//! processes in an iceoryx2 domain of its own, sends their signals, and publishes their exits,
//! reports (a learner's with its checkpoint) and heartbeats, in order, on a reliable stream that
//! blocks rather than drops. The control loop of a rig never leaves the host.
//!
//! When the orchestrator is gone (its liveliness token is deleted: a crash, or a cut link after
//! zenoh's lease) the agent stops everything it started, so nothing runs unsupervised and no
//! learner lives on beside the copy the orchestrator will start elsewhere; it then waits to
//! register again. An agent refused at registration (another protocol version, a name already
//! taken) exits with the orchestrator's reason.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitStatus;
use std::time::Duration;

use serde_json::Value;
use temper_cluster::session::Role;
use temper_cluster::wire::{self, Answer, HostEvent, HostInfo, Refusal, Registered, Request};
use temper_cluster::zenoh;
use temper_cluster::{Endpoint, Session, WireError};
use temper_protocol::control::Report;
use temper_runtime::Domain;
use tokio::signal::unix::{SignalKind, signal};
use tokio::sync::mpsc;

use crate::deployment::clean_stale_domains;
use crate::deployment::control_plane::{ControlPlane, Inbound};
use crate::deployment::processes::{Placement, Processes, Purpose};

use super::stand_in::StandIns;

/// How an agent is started (`temper agent …`).
#[derive(Debug, Clone)]
pub struct AgentOptions {
    /// The orchestrator's endpoints.
    pub connect: Vec<Endpoint>,
    /// This host's name in the lab.
    pub name: String,
    /// What this host offers (`sim`, `cyton`, …).
    pub labels: Vec<String>,
    /// The real rigs attached to this host.
    pub real_rigs: Vec<String>,
    /// The lab's name (the orchestrator's `[cluster] lab`).
    pub lab: String,
    /// zenoh's link lease.
    pub lease: Duration,
    /// Where the agent keeps the files of the processes it runs.
    pub work_dir: PathBuf,
    /// The lab's credentials file (`user:password`; its first line is this agent's).
    pub credentials: Option<PathBuf>,
    /// The protocol version it claims: this build's, except in tests of the refusal.
    pub protocol_version: u32,
    /// This start of the agent ([`AgentOptions::new_instance`]).
    pub instance: u64,
    /// Benchmarks only: play every process with a stand-in that sends a synthetic record
    /// this often, and start none (see [`super::stand_in`]).
    pub stand_in: Option<Duration>,
}

impl AgentOptions {
    /// A number that tells this start of an agent from any other: the clock's nanoseconds
    /// mixed with the pid (not a random draw of any experiment's stream).
    pub fn new_instance() -> u64 {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0);
        nanos ^ (u64::from(std::process::id()) << 40)
    }
}

/// The real rigs wired to a host, as `temper agent --rigs FILE` lists them: `[[rigs]]`
/// tables, each with its rig's `id`. An id that is not one, a field it does not know, or the
/// same rig twice is an error naming it.
pub fn read_rigs_file(path: &Path) -> anyhow::Result<Vec<String>> {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Rig {
        id: String,
    }
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Rigs {
        #[serde(default)]
        rigs: Vec<Rig>,
    }
    let at = |e: &dyn std::fmt::Display| anyhow::anyhow!("--rigs {}: {e}", path.display());
    let text = std::fs::read_to_string(path).map_err(|e| at(&e))?;
    let file: Rigs = toml::from_str(&text).map_err(|e| at(&e))?;
    let mut ids: Vec<String> = Vec::new();
    for Rig { id } in file.rigs {
        crate::experiment::validate::check_rig_id(&id).map_err(|why| at(&why))?;
        if ids.contains(&id) {
            return Err(at(&format!("rig {id:?} appears twice")));
        }
        ids.push(id);
    }
    Ok(ids)
}

/// Why an agent stopped for good.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    /// The orchestrator refused this host.
    #[error("the orchestrator refused host `{host}`: {why}")]
    Refused {
        /// This host.
        host: String,
        /// Its reason.
        why: Refusal,
    },
    /// The cluster session could not be opened or used.
    #[error(transparent)]
    Cluster(#[from] anyhow::Error),
}

/// Runs the agent until SIGINT or SIGTERM (Ok) or a refusal (Err).
pub async fn run(opts: AgentOptions) -> Result<(), AgentError> {
    let removed = clean_stale_domains();
    if removed > 0 {
        tracing::info!("removed {removed} leftover file(s) of crashed runs");
    }
    std::fs::create_dir_all(&opts.work_dir).map_err(|e| {
        anyhow::anyhow!(
            "cannot create the work folder {}: {e}",
            opts.work_dir.display()
        )
    })?;
    let credentials = opts
        .credentials
        .as_deref()
        .map(temper_cluster::credentials::Credentials::read)
        .transpose()
        .map_err(anyhow::Error::from)?;
    // Before the session dials: its first handshake may be refused already, and Ctrl-C may
    // come while it dials.
    let mut refusals = temper_cluster::refusals::subscribe();
    let mut signals = Signals {
        int: signal(SignalKind::interrupt()).map_err(anyhow::Error::from)?,
        term: signal(SignalKind::terminate()).map_err(anyhow::Error::from)?,
    };
    let session = Session::open(
        Role::Agent {
            connect: &opts.connect,
            credentials: credentials.as_ref(),
        },
        &opts.lab,
        opts.lease,
    )
    .await
    .map_err(anyhow::Error::from)?;
    let mut adoption = 0u32;
    let ended = loop {
        adoption += 1;
        match adopt(&session, &opts, adoption, &mut signals, &mut refusals).await {
            Ok(Some(lost)) => println!(
                "temper agent {}: {lost}; its processes are stopped, waiting to register again",
                opts.name
            ),
            Ok(None) => break Ok(()),
            Err(e) => break Err(e),
        }
    };
    session.close().await;
    ended
}

/// SIGINT and SIGTERM.
struct Signals {
    int: tokio::signal::unix::Signal,
    term: tokio::signal::unix::Signal,
}

impl Signals {
    /// The next of either.
    async fn recv(&mut self) {
        tokio::select! {
            _ = self.int.recv() => {}
            _ = self.term.recv() => {}
        }
    }
}

/// One orchestrator's adoption of this host: serve what it may ask for, register, then run
/// its processes until it is gone (`Some(why)`) or a signal came (`None`); everything
/// started is stopped either way. What the orchestrator may ask for is served before the
/// registration, so its first request finds this host ready; the domain and control plane
/// exist only while registered, so an agent that waits leaves nothing in shared memory.
async fn adopt(
    session: &Session,
    opts: &AgentOptions,
    adoption: u32,
    signals: &mut Signals,
    refusals: &mut tokio::sync::mpsc::UnboundedReceiver<String>,
) -> Result<Option<String>, AgentError> {
    let keys = session.keys();
    let z = session.z();
    let zerr = |what: &'static str| move |e: zenoh::Error| anyhow::anyhow!("cannot {what}: {e}");
    let requests = z
        .declare_queryable(keys.host_ctl(&opts.name))
        .await
        .map_err(zerr("serve requests"))?;
    let events = z
        .declare_publisher(keys.host_events(&opts.name))
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .await
        .map_err(zerr("publish events"))?;
    let orchestrator = tokio::select! {
        _ = signals.recv() => return Ok(None),
        r = register(session, opts, refusals) => r?,
    };
    println!(
        "temper agent {}: registered with {orchestrator} (lab {})",
        opts.name, opts.lab
    );
    let mut host = Host::start(opts, adoption)?;
    let _token = z
        .liveliness()
        .declare_token(keys.host_alive(&opts.name))
        .await
        .map_err(zerr("declare this host alive"))?;
    let presence = z
        .liveliness()
        .declare_subscriber(keys.orchestrator_alive())
        .history(true)
        .await
        .map_err(zerr("watch the orchestrator"))?;
    let ended = tokio::select! {
        _ = signals.recv() => Ok(None),
        r = host.serve_registered(requests, events, presence) => r.map(Some),
    };
    host.stop(opts.lease).await;
    Ok(ended?)
}

/// What this host says of itself.
fn host_info(opts: &AgentOptions) -> HostInfo {
    HostInfo {
        name: opts.name.clone(),
        instance: opts.instance,
        labels: opts.labels.clone(),
        cpus: temper_runtime::placement::allowed_cpus().len() as u32,
        memory_bytes: memory_bytes(),
        temper_version: env!("CARGO_PKG_VERSION").into(),
        real_rigs: opts.real_rigs.clone(),
        pid: std::process::id(),
    }
}

/// The host's memory from /proc/meminfo (0 if unreadable).
fn memory_bytes() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|m| {
            let line = m.lines().find(|l| l.starts_with("MemTotal:"))?;
            let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kib * 1024)
        })
        .unwrap_or(0)
}

/// Registers until the orchestrator answers: its instance on acceptance, the refusal as an
/// error. Says once a while that it waits, naming the endpoints, so a host that connects to
/// nothing is never silent about it.
async fn register(
    session: &Session,
    opts: &AgentOptions,
    refusals: &mut tokio::sync::mpsc::UnboundedReceiver<String>,
) -> Result<String, AgentError> {
    let payload = wire::encode_as(opts.protocol_version, &host_info(opts))
        .map_err(|e| anyhow::anyhow!("cannot encode the registration: {e}"))?;
    let mut tries = 0u32;
    loop {
        // The orchestrator closes the handshake of an agent without the lab's credentials.
        if let Ok(line) = refusals.try_recv() {
            return Err(AgentError::Refused {
                host: opts.name.clone(),
                why: Refusal::Credentials(format!(
                    "{line}: this agent's --credentials are not the lab's, or it has none"
                )),
            });
        }
        let replies = session
            .z()
            .get(session.keys().register())
            .payload(payload.clone())
            .timeout(opts.lease.max(Duration::from_secs(1)))
            .await
            .map_err(|e| anyhow::anyhow!("cannot ask to register: {e}"))?;
        if let Ok(reply) = replies.recv_async().await {
            let bytes = match reply.result() {
                Ok(sample) => sample.payload().to_bytes().into_owned(),
                Err(e) => e.payload().to_bytes().into_owned(),
            };
            return match wire::decode::<Registered>(&bytes) {
                Ok(Registered::Accepted { orchestrator }) => Ok(orchestrator),
                Ok(Registered::Refused(why)) => Err(AgentError::Refused {
                    host: opts.name.clone(),
                    why,
                }),
                // An orchestrator of another build frames its refusal with its own version.
                Err(WireError::Version { theirs, .. }) => Err(AgentError::Refused {
                    host: opts.name.clone(),
                    why: Refusal::ProtocolVersion {
                        agent: opts.protocol_version,
                        orchestrator: theirs,
                    },
                }),
                Err(e) => Err(anyhow::anyhow!("the orchestrator's answer: {e}").into()),
            };
        }
        if tries.is_multiple_of(10) {
            let at: Vec<String> = opts.connect.iter().map(Endpoint::to_string).collect();
            println!(
                "temper agent {}: waiting for the orchestrator of lab {} at {}",
                opts.name,
                opts.lab,
                at.join(", ")
            );
        }
        tries += 1;
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

/// A process the orchestrator started here.
struct Started {
    /// The agent's process-table id.
    local: usize,
    /// A learner's run, once it reported that it started.
    run_id: Option<String>,
    /// A learner's checkpoint file, relative to the run folder.
    checkpoint: Option<String>,
}

/// What the agent runs for one orchestrator: a domain, the control plane, the processes.
struct Host {
    domain: Domain,
    /// The agent's work folder (`--work-dir`).
    work_dir: PathBuf,
    /// This adoption's folder in it, emptied when the adoption begins.
    run_dir: PathBuf,
    control: Option<ControlPlane>,
    procs: Processes,
    exits: mpsc::UnboundedReceiver<(usize, ExitStatus)>,
    inbound: mpsc::UnboundedReceiver<Inbound>,
    /// The orchestrator's process ids, by the agent's.
    by_local: BTreeMap<usize, u64>,
    started: BTreeMap<u64, Started>,
    /// A bench's stand-ins, which play the processes instead (see [`super::stand_in`]).
    stand_ins: Option<StandIns>,
    stand_in_events: mpsc::UnboundedReceiver<HostEvent>,
}

impl Host {
    fn start(opts: &AgentOptions, adoption: u32) -> anyhow::Result<Self> {
        let domain = Domain::for_this_process(&format!("a{adoption}"))?;
        let run_dir = opts.work_dir.join(format!("adoption-{adoption}"));
        let _ = std::fs::remove_dir_all(&run_dir);
        std::fs::create_dir_all(&run_dir)?;
        let (exit_tx, exits) = mpsc::unbounded_channel();
        let (in_tx, inbound) = mpsc::unbounded_channel();
        let control = ControlPlane::start(domain.prefix(), in_tx)?;
        let (stand_in_tx, stand_in_events) = mpsc::unbounded_channel();
        Ok(Self {
            stand_ins: opts
                .stand_in
                .map(|period| StandIns::new(period, stand_in_tx, &opts.work_dir)),
            stand_in_events,
            procs: Processes::new(domain.prefix(), exit_tx),
            domain,
            work_dir: opts.work_dir.clone(),
            run_dir,
            control: Some(control),
            exits,
            inbound,
            by_local: BTreeMap::new(),
            started: BTreeMap::new(),
        })
    }

    /// Serves a registered host's requests and publishes its events until the orchestrator
    /// is gone.
    async fn serve_registered(
        &mut self,
        requests: zenoh::query::Queryable<zenoh::handlers::FifoChannelHandler<zenoh::query::Query>>,
        events: zenoh::pubsub::Publisher<'_>,
        presence: zenoh::pubsub::Subscriber<
            zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>,
        >,
    ) -> anyhow::Result<String> {
        let publish = |ev: HostEvent| {
            let bytes = wire::encode(&ev);
            let events = &events;
            async move {
                events
                    .put(bytes?)
                    .await
                    .map_err(|e| anyhow::anyhow!("cannot publish an event: {e}"))
            }
        };
        // The heartbeats heard since the last batch, by the orchestrator's process ids.
        let mut beats = std::collections::BTreeSet::new();
        let mut beat = tokio::time::interval(wire::HEARTBEAT_BATCH);
        loop {
            tokio::select! {
                Some(ev) = self.stand_in_events.recv() => publish(ev).await?,
                _ = beat.tick() => {
                    if let Some(stand_ins) = &self.stand_ins {
                        beats.extend(stand_ins.playing());
                    }
                    if !beats.is_empty() {
                        let ids = std::mem::take(&mut beats).into_iter().collect();
                        publish(HostEvent::Heartbeats { ids }).await?;
                    }
                }
                q = requests.recv_async() => {
                    let Ok(query) = q else { anyhow::bail!("the request queryable closed") };
                    let answer = match query.payload().map(|p| p.to_bytes()) {
                        Some(bytes) => match wire::decode::<Request>(&bytes) {
                            Ok(r) => self.carry_out(r),
                            Err(e) => Answer::Failed(format!("a request that does not decode: {e}")),
                        },
                        None => Answer::Failed("a request with no payload".into()),
                    };
                    let bytes = wire::encode(&answer)?;
                    if let Err(e) = query.reply(query.key_expr().clone(), bytes).await {
                        tracing::warn!("cannot answer a request: {e}");
                    }
                }
                Some((local, status)) = self.exits.recv() => {
                    self.procs.exited(local, status);
                    if let Some(id) = self.by_local.remove(&local) {
                        self.started.remove(&id);
                        use std::os::unix::process::ExitStatusExt;
                        publish(HostEvent::Exit { id, status: status.into_raw() }).await?;
                    }
                }
                Some(msg) = self.inbound.recv() => {
                    if let Inbound::Report(Report::Started { run_id, pid }) = &msg {
                        self.learner_started(run_id, *pid);
                    }
                    if let Inbound::Heartbeat(hb) = &msg
                        && let Some(p) = self.procs.running().find(|p| p.pid == hb.pid)
                        && let Some(id) = self.by_local.get(&p.id)
                    {
                        beats.insert(*id);
                    }
                    if let Some(ev) = self.event_of(msg) {
                        publish(ev).await?;
                    }
                }
                s = presence.recv_async() => {
                    let Ok(sample) = s else { anyhow::bail!("the presence subscriber closed") };
                    if sample.kind() == zenoh::sample::SampleKind::Delete {
                        return Ok("the orchestrator is gone".into());
                    }
                }
            }
        }
    }

    /// Carries out one request.
    fn carry_out(&mut self, request: Request) -> Answer {
        match request {
            Request::Start(s) => {
                let id = s.id;
                let answer = match self.start_process(s) {
                    Ok(pid) => Answer::Started { pid },
                    Err(e) => Answer::Failed(format!("{e:#}")),
                };
                tracing::debug!("start of process {id}: {answer:?}");
                answer
            }
            Request::Signal { id, signal } => {
                if let Some(stand_ins) = self.stand_ins.as_mut().filter(|p| p.plays(id)) {
                    stand_ins.signal(id, signal);
                } else if let Some(s) = self.started.get(&id) {
                    self.procs.signal(s.local, signal);
                }
                Answer::Signalled
            }
        }
    }

    /// Writes the process's files into the run folder, maps its config's paths there, and
    /// starts it (or its stand-in); returns its pid.
    fn start_process(&mut self, mut s: wire::StartProcess) -> anyhow::Result<u32> {
        // A learner starts from the checkpoint the orchestrator holds, or from its seed: never
        // from one an earlier lease left here.
        if let Some(rel) = &s.checkpoint {
            let path = self.local_path(rel)?;
            if let Some(dir) = path.parent() {
                std::fs::create_dir_all(dir)?;
            }
            if !s.files.iter().any(|(f, _)| f == rel) {
                let _ = std::fs::remove_file(path);
            }
        }
        for (rel, bytes) in &s.files {
            let path = self.local_path(rel)?;
            if let Some(dir) = path.parent() {
                std::fs::create_dir_all(dir)?;
            }
            std::fs::write(&path, bytes)?;
        }
        let mut config: Value = serde_json::from_str(&s.config_json)?;
        if s.kind == temper_protocol::control::ActorKind::Recorder {
            keep_recordings(&mut config, &s.out_dir, &self.work_dir);
        }
        map_paths(&mut config, &s.out_dir, &self.run_dir);
        if let Some(stand_ins) = &mut self.stand_ins {
            s.config_json = config.to_string();
            let checkpoint = s.checkpoint.as_deref().map(|c| self.run_dir.join(c));
            stand_ins.start(&s, checkpoint)?;
            return Ok(std::process::id());
        }
        let placement = Placement {
            spin_us: s.spin_us,
            cpus: s.cpus.clone(),
            host: None,
        };
        let p = self.procs.spawn(
            s.kind,
            &s.rig,
            &config.to_string(),
            &placement,
            Purpose::Rig(s.rig.clone()),
        )?;
        let (local, pid) = (p.id, p.pid);
        self.by_local.insert(local, s.id);
        self.started.insert(
            s.id,
            Started {
                local,
                run_id: None,
                checkpoint: s.checkpoint,
            },
        );
        Ok(pid)
    }

    /// `rel` (a path relative to the orchestrator's output folder) in this run folder; a path
    /// that would leave it is refused.
    fn local_path(&self, rel: &str) -> anyhow::Result<PathBuf> {
        let p = Path::new(rel);
        if p.is_absolute()
            || p.components()
                .any(|c| !matches!(c, std::path::Component::Normal(_)))
        {
            anyhow::bail!("file `{rel}` is not a plain path inside the run folder");
        }
        Ok(self.run_dir.join(p))
    }

    /// A learner reported that it drives `run_id`: its reports are told by that from now on.
    fn learner_started(&mut self, run_id: &str, pid: u32) {
        let Some(local) = self.procs.running().find(|p| p.pid == pid).map(|p| p.id) else {
            return;
        };
        if let Some(s) = self
            .by_local
            .get(&local)
            .and_then(|id| self.started.get_mut(id))
        {
            s.run_id = Some(run_id.to_string());
        }
    }

    /// The event an actor's control message becomes: a report with its learner's id and its
    /// checkpoint as it stands now (the learner writes it before it reports), a heartbeat by
    /// the orchestrator's process id.
    fn event_of(&self, msg: Inbound) -> Option<HostEvent> {
        match msg {
            Inbound::Report(report) => {
                // The newest learner of the run: an earlier lease's may not have exited yet.
                let learner = run_of(&report).and_then(|run| {
                    self.started
                        .iter()
                        .rev()
                        .find(|(_, s)| s.run_id.as_deref() == Some(run))
                });
                let checkpoint = learner
                    .and_then(|(_, s)| s.checkpoint.as_deref())
                    .and_then(|rel| std::fs::read(self.local_path(rel).ok()?).ok());
                Some(HostEvent::Report {
                    from: learner.map(|(id, _)| *id),
                    report,
                    checkpoint,
                })
            }
            // Gathered by the caller into one `Heartbeats` event.
            Inbound::Heartbeat(_) => None,
            Inbound::Malformed(why) => Some(HostEvent::Malformed(why)),
            // Only the orchestrator's own cluster produces these; an agent's never does.
            Inbound::Remote { .. } | Inbound::Beat(_) | Inbound::Cluster(_) => None,
        }
    }

    /// Stops every process, the control plane, and removes the domain's shared memory. The
    /// learners are killed at once: the orchestrator starts their runs elsewhere a link lease
    /// after it lost this host, and two live copies of a run must never drive rigs. The rig's
    /// own actors get SIGTERM first, so the drivers leave a real rig safe (gripper open,
    /// torque off), then SIGKILL after the grace.
    async fn stop(&mut self, grace: Duration) {
        if let Some(stand_ins) = &mut self.stand_ins {
            stand_ins.stop_all();
        }
        let learners: Vec<usize> = self
            .procs
            .running()
            .filter(|p| p.kind == temper_protocol::control::ActorKind::Learner)
            .map(|p| p.id)
            .collect();
        for id in learners {
            self.procs.signal(id, libc::SIGKILL);
        }
        self.procs
            .stop_all(&mut self.exits, grace.max(Duration::from_secs(2)))
            .await;
        if let Some(Err(e)) = self.control.take().map(ControlPlane::stop) {
            tracing::warn!("stopping the agent's control plane: {e:#}");
        }
        if let Err(e) = self.domain.remove_leftovers() {
            tracing::warn!("cannot clean domain {}: {e}", self.domain.prefix());
        }
    }
}

/// The run a learner's report is of.
pub fn run_of(report: &Report) -> Option<&str> {
    match report {
        Report::Episode(e) => Some(&e.run_id),
        Report::Trial { run_id, .. }
        | Report::Finished { run_id, .. }
        | Report::Yielded { run_id, .. }
        | Report::Aborted { run_id, .. }
        | Report::Started { run_id, .. } => Some(run_id),
        Report::SelfTest { .. } | Report::RecordingStopped { .. } | Report::Recorded { .. } => None,
    }
}

/// Moves a recorder's folder (`<out>/recordings/<rig>`) to `<work>/recordings/<out's
/// name>/<rig>`: out of the run folder, which the agent's next adoption empties, since a
/// recording is data to keep.
fn keep_recordings(config: &mut Value, out: &str, work_dir: &Path) {
    let Some(Value::String(dir)) = config.get_mut("dir") else {
        return;
    };
    let (Some(experiment), Some(rig)) = (Path::new(out).file_name(), Path::new(dir).file_name())
    else {
        return;
    };
    let kept = work_dir.join("recordings").join(experiment).join(rig);
    *dir = kept.display().to_string();
}

/// Replaces, in every string of `config`, the orchestrator's output folder `out` by this
/// host's run folder: the paths an actor reads and writes are the run folder's here.
fn map_paths(config: &mut Value, out: &str, run_dir: &Path) {
    match config {
        Value::String(s) => {
            if let Some(rest) = s.strip_prefix(out)
                && (rest.is_empty() || rest.starts_with('/'))
            {
                *s = format!("{}{rest}", run_dir.display());
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|v| map_paths(v, out, run_dir)),
        Value::Object(o) => o.values_mut().for_each(|v| map_paths(v, out, run_dir)),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rigs_file_lists_ids_and_a_bad_one_is_named() {
        let dir = std::env::temp_dir().join(format!("temper-rigs-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("rigs.toml");
        let read = |text: &str| {
            std::fs::write(&file, text).unwrap();
            read_rigs_file(&file).map_err(|e| e.to_string())
        };
        assert_eq!(
            read("[[rigs]]\nid = \"cyton0\"\n[[rigs]]\nid = \"hand1\"\n").unwrap(),
            ["cyton0", "hand1"]
        );
        let e = read("[[rigs]]\nid = \"cyton 0\"\n").unwrap_err();
        assert!(e.contains("rig id \"cyton 0\" must be 1-32"), "{e}");
        let e = read("[[rigs]]\nid = \"a\"\n[[rigs]]\nid = \"a\"\n").unwrap_err();
        assert!(e.contains("rig \"a\" appears twice"), "{e}");
        let e = read("[[rigs]]\nid = \"a\"\nport = \"/dev/ttyUSB0\"\n").unwrap_err();
        assert!(e.contains("unknown field `port`"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
        let e = read_rigs_file(&dir.join("none.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("--rigs ") && e.contains("none.toml"), "{e}");
    }

    #[test]
    fn a_recorders_folder_is_kept_outside_the_run_folder() {
        let mut c = serde_json::json!({"dir": "/res/exp-1/recordings/rig0", "topics": []});
        keep_recordings(&mut c, "/res/exp-1", Path::new("/w"));
        map_paths(&mut c, "/res/exp-1", Path::new("/w/adoption-1"));
        assert_eq!(c["dir"], "/w/recordings/exp-1/rig0");
    }

    #[test]
    fn paths_under_the_orchestrators_output_are_mapped_onto_the_run_folder() {
        let mut c = serde_json::json!({
            "fixtures": "/res/exp-1/fixtures",
            "lease": {"checkpoint": "/res/exp-1/checkpoints/r.ckpt"},
            "list": ["/res/exp-1", "/res/exp-10/x", "/elsewhere"],
            "n": 3
        });
        map_paths(&mut c, "/res/exp-1", Path::new("/w/adoption-1"));
        assert_eq!(c["fixtures"], "/w/adoption-1/fixtures");
        assert_eq!(c["lease"]["checkpoint"], "/w/adoption-1/checkpoints/r.ckpt");
        assert_eq!(c["list"][0], "/w/adoption-1");
        // A sibling folder that merely shares the prefix is not the output folder.
        assert_eq!(c["list"][1], "/res/exp-10/x");
        assert_eq!(c["list"][2], "/elsewhere");
        assert_eq!(c["n"], 3);
    }

    #[test]
    fn a_host_reports_its_cpus_memory_and_versions() {
        let opts = AgentOptions {
            connect: vec![],
            name: "A".into(),
            labels: vec!["sim".into()],
            real_rigs: vec![],
            lab: "temper".into(),
            lease: Duration::from_secs(1),
            work_dir: PathBuf::from("/tmp"),
            credentials: None,
            protocol_version: temper_protocol::PROTOCOL_VERSION,
            instance: 9,
            stand_in: None,
        };
        let info = host_info(&opts);
        assert_eq!(info.name, "A");
        assert!(info.cpus >= 1);
        assert!(info.memory_bytes > 0);
        assert_eq!(info.temper_version, env!("CARGO_PKG_VERSION"));
        assert_eq!(info.pid, std::process::id());
    }
}
