//! The orchestrator's side of the cluster: it listens, registers agents (refusing another
//! protocol version or a second agent of one name, by name), watches their liveliness, hears
//! their events and carries the supervisor's requests to them.
//!
//! A remote process's exit joins the local exits, and its reports and heartbeats join the
//! local control plane's ([`Inbound`]), in the order zenoh delivered them; hosts joining, lost
//! or refused arrive there too, as [`Inbound::Cluster`]. The supervisor reacts to them as it
//! does to its own processes. Requests go out through [`Requests`], which never blocks the
//! supervisor: a start's answer (the pid, or why it failed) comes back as an event.

use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt;
use std::process::ExitStatus;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use temper_cluster::keys::Keys;
use temper_cluster::session::Role;
use temper_cluster::wire::{self, Answer, HostEvent, HostInfo, Refusal, Registered, Request};
use temper_cluster::{ClusterSettings, Session, zenoh};
use temper_protocol::PROTOCOL_VERSION;
use tokio::sync::mpsc::{UnboundedReceiver, UnboundedSender, unbounded_channel};

use crate::deployment::control_plane::Inbound;

/// Something that happened in the cluster.
#[derive(Debug)]
pub enum ClusterEvent {
    /// A host registered (or registered again after it was lost).
    Joined(HostInfo),
    /// A peer was refused, and why.
    Refused {
        /// Who it said it was.
        peer: String,
        /// Why.
        why: Refusal,
    },
    /// A host's liveliness token is gone: it died, or its link outlived zenoh's lease.
    Lost(String),
    /// A host answered (or did not answer) a start request.
    Answered {
        /// The host.
        host: String,
        /// The orchestrator's process id.
        id: u64,
        /// The answer; a timeout or a lost host is a [`Answer::Failed`].
        answer: Answer,
    },
}

/// Sends requests to hosts without waiting for them.
#[derive(Clone, Debug)]
pub struct Requests {
    tx: UnboundedSender<(String, Request)>,
}

impl Requests {
    /// Sends `request` to `host`; a start's answer arrives as [`ClusterEvent::Answered`].
    pub fn send(&self, host: &str, request: Request) {
        let _ = self.tx.send((host.to_string(), request));
    }
}

/// The hosts the registrar counts as registered and alive, by name, with their instance.
type Alive = Arc<Mutex<BTreeMap<String, u64>>>;

/// Where the cluster's news goes: the supervisor's exits and inbound channels.
#[derive(Clone)]
pub struct Sinks {
    /// Process exits, by process-table id.
    pub exits: UnboundedSender<(usize, ExitStatus)>,
    /// Reports, heartbeats and cluster events.
    pub inbound: UnboundedSender<Inbound>,
}

impl Sinks {
    fn cluster(&self, event: ClusterEvent) -> bool {
        self.inbound.send(Inbound::Cluster(event)).is_ok()
    }
}

/// The orchestrator's cluster: a zenoh session and its tasks, on a runtime of their own (zenoh
/// needs tokio's multi-thread scheduler; the supervisor keeps its single thread, unchanged).
pub struct Cluster {
    rt: Option<tokio::runtime::Runtime>,
    requests: Requests,
    close: Option<tokio::sync::oneshot::Sender<()>>,
    done: Option<tokio::task::JoinHandle<()>>,
}

impl Cluster {
    /// Listens as `settings` say and starts registering agents; what they send goes to `sinks`.
    pub async fn start(settings: &ClusterSettings, sinks: Sinks) -> anyhow::Result<Self> {
        settings.validate()?;
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("cluster")
            .enable_all()
            .build()?;
        let (req_tx, req_rx) = unbounded_channel();
        let (ready_tx, ready_rx) = tokio::sync::oneshot::channel();
        let (close_tx, close_rx) = tokio::sync::oneshot::channel();
        let done = rt.spawn(serve(settings.clone(), sinks, req_rx, ready_tx, close_rx));
        let mut cluster = Self {
            rt: Some(rt),
            requests: Requests { tx: req_tx },
            close: Some(close_tx),
            done: Some(done),
        };
        match ready_rx.await {
            Ok(Ok(())) => Ok(cluster),
            Ok(Err(e)) => {
                cluster.shut().await;
                Err(e)
            }
            Err(_) => {
                cluster.shut().await;
                anyhow::bail!("the cluster's runtime stopped while it started")
            }
        }
    }

    /// The request sender.
    pub fn requests(&self) -> Requests {
        self.requests.clone()
    }

    /// Stops the tasks and closes the session (agents see the orchestrator go at once).
    pub async fn close(mut self) {
        self.shut().await;
    }

    async fn shut(&mut self) {
        if let Some(c) = self.close.take() {
            let _ = c.send(());
        }
        if let Some(d) = self.done.take() {
            let _ = d.await;
        }
        if let Some(rt) = self.rt.take() {
            rt.shutdown_background();
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if let Some(rt) = self.rt.take() {
            rt.shutdown_background();
        }
    }
}

/// The cluster's life on its runtime: open, declare, say it is ready, serve until told to
/// close, close.
async fn serve(
    settings: ClusterSettings,
    sinks: Sinks,
    requests: UnboundedReceiver<(String, Request)>,
    ready: tokio::sync::oneshot::Sender<anyhow::Result<()>>,
    close: tokio::sync::oneshot::Receiver<()>,
) {
    let (session, token, tasks) = match open(&settings, sinks, requests).await {
        Ok(v) => {
            let _ = ready.send(Ok(()));
            v
        }
        Err(e) => {
            let _ = ready.send(Err(e));
            return;
        }
    };
    let _ = close.await;
    for t in &tasks {
        t.abort();
    }
    drop(token);
    session.close().await;
}

type Opened = (
    Session,
    zenoh::liveliness::LivelinessToken,
    Vec<tokio::task::JoinHandle<()>>,
);

async fn open(
    settings: &ClusterSettings,
    sinks: Sinks,
    requests: UnboundedReceiver<(String, Request)>,
) -> anyhow::Result<Opened> {
    let credentials = settings.credentials()?;
    // zenoh refuses a peer without the lab's credentials in its handshake and says so only in
    // its log: the tap hands each refusal on, to be journaled.
    let refusals = temper_cluster::refusals::subscribe();
    let session = Session::open(
        Role::Orchestrator {
            listen: &settings.listen,
            credentials: credentials.as_ref(),
        },
        &settings.lab,
        settings.lease_s.duration(),
    )
    .await?;
    let z = session.z().clone();
    let keys = session.keys().clone();
    let alive: Alive = Arc::default();
    let zerr = |what: &str| {
        let what = what.to_string();
        move |e: zenoh::Error| anyhow::anyhow!("cannot {what}: {e}")
    };
    let register = z
        .declare_queryable(Keys::any_register())
        .await
        .map_err(zerr("serve registrations"))?;
    let presence = z
        .liveliness()
        .declare_subscriber(keys.hosts_alive())
        .history(true)
        .await
        .map_err(zerr("watch the hosts"))?;
    let host_events = z
        .declare_subscriber(keys.all_events())
        .await
        .map_err(zerr("hear the hosts"))?;
    let token = z
        .liveliness()
        .declare_token(keys.orchestrator_alive())
        .await
        .map_err(zerr("declare the orchestrator alive"))?;
    let timeout = settings.lease_s.duration().max(Duration::from_secs(5));
    let tasks = vec![
        tokio::spawn(registrar(
            register,
            settings.lab.clone(),
            alive.clone(),
            sinks.clone(),
        )),
        tokio::spawn(watch_presence(presence, keys.clone(), alive, sinks.clone())),
        tokio::spawn(hear_hosts(host_events, keys.clone(), sinks.clone())),
        tokio::spawn(journal_refusals(refusals, sinks.clone())),
        tokio::spawn(carry_requests(z, keys, requests, sinks, timeout)),
    ];
    Ok((session, token, tasks))
}

/// What the orchestrator answers a registration, and the event it makes.
fn registration(bytes: &[u8], alive: &Alive) -> (Registered, ClusterEvent) {
    let refused = |peer: String, why: Refusal| {
        (
            Registered::Refused(why.clone()),
            ClusterEvent::Refused { peer, why },
        )
    };
    let info = match wire::version_of(bytes) {
        Ok(v) if v != PROTOCOL_VERSION => {
            return refused(
                "an agent".into(),
                Refusal::ProtocolVersion {
                    agent: v,
                    orchestrator: PROTOCOL_VERSION,
                },
            );
        }
        _ => match wire::decode::<HostInfo>(bytes) {
            Ok(info) => info,
            Err(e) => return refused("a peer".into(), Refusal::Malformed(e.to_string())),
        },
    };
    if let Err(why) = temper_cluster::settings::check_name(&info.name) {
        return refused(info.name.clone(), Refusal::BadName(why));
    }
    let mut alive = alive.lock().expect("the registrar's lock");
    match alive.get(&info.name) {
        Some(&instance) if instance != info.instance => {
            refused(info.name.clone(), Refusal::NameTaken(info.name.clone()))
        }
        _ => {
            alive.insert(info.name.clone(), info.instance);
            (
                Registered::Accepted {
                    orchestrator: orchestrator_instance(),
                },
                ClusterEvent::Joined(info),
            )
        }
    }
}

/// The refusal of an agent that asked for lab `theirs` of an orchestrator of lab `ours`.
fn wrong_lab(theirs: &str, ours: &str, bytes: &[u8]) -> (Registered, ClusterEvent) {
    let why = Refusal::WrongLab {
        agent: theirs.to_string(),
        orchestrator: ours.to_string(),
    };
    let peer = wire::decode::<HostInfo>(bytes).map_or_else(|_| "an agent".into(), |i| i.name);
    (
        Registered::Refused(why.clone()),
        ClusterEvent::Refused { peer, why },
    )
}

/// "pc-1 (pid 123)": this orchestrator, as agents print it.
fn orchestrator_instance() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    format!(
        "the orchestrator on {} (pid {})",
        host.trim(),
        std::process::id()
    )
}

async fn registrar(
    queryable: zenoh::query::Queryable<zenoh::handlers::FifoChannelHandler<zenoh::query::Query>>,
    lab: String,
    alive: Alive,
    sinks: Sinks,
) {
    while let Ok(query) = queryable.recv_async().await {
        let bytes = query
            .payload()
            .map(|p| p.to_bytes().into_owned())
            .unwrap_or_default();
        let (answer, event) = match Keys::lab_of_register(query.key_expr().as_str()) {
            Some(theirs) if theirs != lab => wrong_lab(theirs, &lab, &bytes),
            _ => registration(&bytes, &alive),
        };
        match wire::encode(&answer) {
            Ok(reply) => {
                if let Err(e) = query.reply(query.key_expr().clone(), reply).await {
                    tracing::warn!("cannot answer a registration: {e}");
                }
            }
            Err(e) => tracing::warn!("cannot encode a registration's answer: {e}"),
        }
        if !sinks.cluster(event) {
            return;
        }
    }
}

async fn watch_presence(
    subscriber: zenoh::pubsub::Subscriber<
        zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>,
    >,
    keys: Keys,
    alive: Alive,
    sinks: Sinks,
) {
    while let Ok(sample) = subscriber.recv_async().await {
        if sample.kind() != zenoh::sample::SampleKind::Delete {
            continue;
        }
        let Some(host) = keys.host_of_alive(sample.key_expr().as_str()) else {
            continue;
        };
        alive.lock().expect("the registrar's lock").remove(host);
        if !sinks.cluster(ClusterEvent::Lost(host.to_string())) {
            return;
        }
    }
}

/// Passes each peer zenoh refused for its credentials on as a refusal, each reason once (a
/// refused agent dials again every second).
async fn journal_refusals(mut refusals: UnboundedReceiver<String>, sinks: Sinks) {
    let mut told = std::collections::BTreeSet::new();
    while let Some(line) = refusals.recv().await {
        if !line.starts_with("UsrPwd") || !told.insert(line.clone()) {
            continue;
        }
        let event = ClusterEvent::Refused {
            peer: "a peer".into(),
            why: Refusal::Credentials(line),
        };
        if !sinks.cluster(event) {
            return;
        }
    }
}

/// Hears every host's events and passes each on where a local one would go.
async fn hear_hosts(
    subscriber: zenoh::pubsub::Subscriber<
        zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>,
    >,
    keys: Keys,
    sinks: Sinks,
) {
    while let Ok(sample) = subscriber.recv_async().await {
        let Some(host) = keys.host_of_events(sample.key_expr().as_str()) else {
            continue;
        };
        let host = host.to_string();
        let sent = match wire::decode::<HostEvent>(&sample.payload().to_bytes()) {
            Ok(HostEvent::Exit { id, status }) => sinks
                .exits
                .send((id as usize, ExitStatus::from_raw(status)))
                .is_ok(),
            Ok(HostEvent::Report {
                from,
                report,
                checkpoint,
            }) => sinks
                .inbound
                .send(Inbound::Remote {
                    host,
                    from: from.map(|id| id as usize),
                    report,
                    checkpoint,
                })
                .is_ok(),
            Ok(HostEvent::Heartbeats { ids }) => ids
                .into_iter()
                .all(|id| sinks.inbound.send(Inbound::Beat(id as usize)).is_ok()),
            Ok(HostEvent::Malformed(why)) => sinks
                .inbound
                .send(Inbound::Malformed(format!("on host {host}: {why}")))
                .is_ok(),
            Err(e) => sinks
                .inbound
                .send(Inbound::Malformed(format!("an event of host {host}: {e}")))
                .is_ok(),
        };
        if !sent {
            return;
        }
    }
}

/// Carries each request to its host: in order for one host, and a host that does not answer
/// holds up only its own requests.
async fn carry_requests(
    z: zenoh::Session,
    keys: Keys,
    mut rx: UnboundedReceiver<(String, Request)>,
    sinks: Sinks,
    timeout: Duration,
) {
    let mut per_host: BTreeMap<String, UnboundedSender<Request>> = BTreeMap::new();
    while let Some((host, request)) = rx.recv().await {
        let queue = per_host.entry(host.clone()).or_insert_with(|| {
            let (tx, mut rx) = unbounded_channel::<Request>();
            let (z, keys, sinks) = (z.clone(), keys.clone(), sinks.clone());
            tokio::spawn(async move {
                while let Some(request) = rx.recv().await {
                    let id = match &request {
                        Request::Start(s) => Some(s.id),
                        Request::Signal { .. } => None,
                    };
                    let answer = ask(&z, &keys, &host, &request, timeout).await;
                    if let Answer::Failed(why) = &answer {
                        tracing::warn!("host {host}: {why}");
                    }
                    if let Some(id) = id {
                        let host = host.clone();
                        if !sinks.cluster(ClusterEvent::Answered { host, id, answer }) {
                            return;
                        }
                    }
                }
            });
            tx
        });
        let _ = queue.send(request);
    }
}

async fn ask(
    z: &zenoh::Session,
    keys: &Keys,
    host: &str,
    request: &Request,
    timeout: Duration,
) -> Answer {
    let bytes = match wire::encode(request) {
        Ok(b) => b,
        Err(e) => return Answer::Failed(format!("cannot encode the request: {e}")),
    };
    let replies = match z
        .get(keys.host_ctl(host))
        .payload(bytes)
        .timeout(timeout)
        .await
    {
        Ok(r) => r,
        Err(e) => return Answer::Failed(format!("cannot ask: {e}")),
    };
    match replies.recv_async().await {
        Ok(reply) => match reply.result() {
            Ok(sample) => wire::decode::<Answer>(&sample.payload().to_bytes())
                .unwrap_or_else(|e| Answer::Failed(format!("its answer: {e}"))),
            Err(e) => Answer::Failed(format!(
                "it answered with an error: {}",
                String::from_utf8_lossy(&e.payload().to_bytes())
            )),
        },
        Err(_) => Answer::Failed(format!("no answer within {timeout:?}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(name: &str, instance: u64) -> HostInfo {
        HostInfo {
            name: name.into(),
            instance,
            labels: vec!["sim".into()],
            cpus: 2,
            memory_bytes: 1 << 30,
            temper_version: "0.1.0".into(),
            real_rigs: vec![],
            pid: 1,
        }
    }

    #[test]
    fn an_agent_of_another_protocol_version_is_refused_naming_both() {
        let alive = Alive::default();
        let bytes = wire::encode_as(PROTOCOL_VERSION + 7, &info("A", 1)).unwrap();
        let (answer, event) = registration(&bytes, &alive);
        let why = Refusal::ProtocolVersion {
            agent: PROTOCOL_VERSION + 7,
            orchestrator: PROTOCOL_VERSION,
        };
        assert_eq!(answer, Registered::Refused(why.clone()));
        assert!(matches!(event, ClusterEvent::Refused { why: w, .. } if w == why));
        assert!(alive.lock().unwrap().is_empty());
    }

    #[test]
    fn a_second_live_agent_of_one_name_is_refused_and_the_same_one_rejoins() {
        let alive = Alive::default();
        let first = wire::encode(&info("A", 1)).unwrap();
        assert!(matches!(
            registration(&first, &alive).0,
            Registered::Accepted { .. }
        ));
        // The same agent registering again (after a partition healed) is let in.
        assert!(matches!(
            registration(&first, &alive).0,
            Registered::Accepted { .. }
        ));
        let other = wire::encode(&info("A", 2)).unwrap();
        assert_eq!(
            registration(&other, &alive).0,
            Registered::Refused(Refusal::NameTaken("A".into()))
        );
        // Once A's token is gone, a new agent of that name is welcome.
        alive.lock().unwrap().remove("A");
        assert!(matches!(
            registration(&other, &alive).0,
            Registered::Accepted { .. }
        ));
    }

    #[test]
    fn an_agent_of_another_lab_is_refused_naming_both_labs() {
        let bytes = wire::encode(&info("A", 1)).unwrap();
        let (answer, event) = wrong_lab("lab-2", "grasp-lab", &bytes);
        let why = Refusal::WrongLab {
            agent: "lab-2".into(),
            orchestrator: "grasp-lab".into(),
        };
        assert_eq!(answer, Registered::Refused(why.clone()));
        assert!(matches!(event, ClusterEvent::Refused { peer, why: w } if peer == "A" && w == why));
        assert_eq!(
            why.to_string(),
            "the agent asked for lab `lab-2`; this orchestrator serves lab `grasp-lab`"
        );
    }

    #[test]
    fn garbage_and_bad_names_are_refused_by_name() {
        let alive = Alive::default();
        let (answer, _) = registration(b"hello", &alive);
        assert!(matches!(answer, Registered::Refused(Refusal::Malformed(_))));
        let bytes = wire::encode(&info("a/b", 1)).unwrap();
        assert!(matches!(
            registration(&bytes, &alive).0,
            Registered::Refused(Refusal::BadName(_))
        ));
    }
}
