//! The actor harness: node, shutdown, heartbeat and the serving event loop.

use std::cell::{Cell, OnceCell};
use std::time::{Duration, Instant};

use iceoryx2::config::Config;
use iceoryx2::port::listener::ListenerWaitError;
use iceoryx2::prelude::*;
use serde::de::DeserializeOwned;
use temper_protocol::PROTOCOL_VERSION;
use temper_protocol::control::{ActorKind, Heartbeat, HeartbeatTopic};

use crate::channel::{Role, SpinBudget, Wakeable};
use crate::control_channel::ControlSender;
use crate::shutdown::Shutdown;
use crate::{Domain, RuntimeError, logging};

/// The longest a serving loop waits before it looks at heartbeats and shutdown again.
const TICK: Duration = Duration::from_millis(100);

/// How often an actor says it is alive.
pub const HEARTBEAT_PERIOD: Duration = Duration::from_millis(500);

/// What every actor is started with (`temper actor <kind> --domain … --rig … --config …`).
#[derive(Debug, Clone)]
pub struct ActorArgs {
    /// The iceoryx2 domain prefix of the run.
    pub domain: String,
    /// The rig this actor belongs to (a learner: the rig it drives).
    pub rig: String,
    /// The actor's configuration as JSON; `None` = defaults.
    pub config: Option<String>,
    /// The protocol version to speak: [`PROTOCOL_VERSION`] unless a test pretends to be a
    /// build of another version.
    pub protocol_version: u32,
    /// How long the actor spins on its inputs before it blocks: in its serving loop and on its
    /// peers' replies ([`Actor::spin`]). Zero: block at once, burning no CPU when idle.
    pub spin: Duration,
}

impl ActorArgs {
    /// Arguments for `rig` in `domain` with default configuration.
    pub fn new(domain: &str, rig: &str) -> Self {
        Self {
            domain: domain.into(),
            rig: rig.into(),
            config: None,
            protocol_version: PROTOCOL_VERSION,
            spin: Duration::ZERO,
        }
    }

    /// Parses the configuration (defaults when absent). Unknown fields are an error that names
    /// them, if `C` denies unknown fields.
    pub fn parse_config<C: DeserializeOwned + Default>(&self) -> Result<C, RuntimeError> {
        match &self.config {
            None => Ok(C::default()),
            Some(json) => {
                let de = &mut serde_json::Deserializer::from_str(json);
                serde_path_to_error::deserialize(de).map_err(|e| {
                    let path = e.path().to_string();
                    RuntimeError::ConfigField {
                        field: if path == "." {
                            "(the whole config)".into()
                        } else {
                            path
                        },
                        problem: e.into_inner(),
                    }
                })
            }
        }
    }
}

/// What a serving actor's wake-up handler wants next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Keep serving.
    Continue,
    /// Leave the event loop.
    Stop,
}

/// One actor process's connection to its domain.
pub struct Actor {
    kind: ActorKind,
    rig: String,
    version: u32,
    spin: SpinBudget,
    config: Config,
    shutdown: Shutdown,
    heartbeat: OnceCell<ControlSender<HeartbeatTopic>>,
    heartbeat_seq: Cell<u64>,
    last_heartbeat: Cell<Instant>,
    // Dropped last: every port above belongs to this node.
    node: Node<ipc::Service>,
}

impl Actor {
    /// Starts an actor: tracing, signal handlers, parent-death signal, and an iceoryx2 node in
    /// the domain (creating it removes dead nodes' leftovers first).
    pub fn start(kind: ActorKind, args: &ActorArgs) -> Result<Self, RuntimeError> {
        logging::init();
        let shutdown = Shutdown::install()?;
        Self::with_shutdown(kind, args, shutdown)
    }

    /// As [`Actor::start`] with a given shutdown flag (no signal handlers; for embedding).
    pub fn with_shutdown(
        kind: ActorKind,
        args: &ActorArgs,
        shutdown: Shutdown,
    ) -> Result<Self, RuntimeError> {
        let config = Domain::new(&args.domain)?.config()?;
        let name = format!("{}-{}", kind.name(), args.rig);
        let node = NodeBuilder::new()
            .name(&NodeName::new(&name).map_err(|e| RuntimeError::ipc("node name", e))?)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .config(&config)
            .create::<ipc::Service>()
            .map_err(|e| RuntimeError::ipc(format!("creating node `{name}`"), e))?;
        let actor = Self {
            kind,
            rig: args.rig.clone(),
            version: args.protocol_version,
            spin: SpinBudget(args.spin),
            config,
            shutdown,
            heartbeat: OnceCell::new(),
            heartbeat_seq: Cell::new(0),
            last_heartbeat: Cell::new(Instant::now() - HEARTBEAT_PERIOD),
            node,
        };
        let hb = ControlSender::<HeartbeatTopic>::open(&actor, Role::Serve)?;
        let _ = actor.heartbeat.set(hb);
        actor.heartbeat();
        Ok(actor)
    }

    /// This actor's kind.
    pub fn kind(&self) -> ActorKind {
        self.kind
    }

    /// The rig id (the scope of rig services).
    pub fn rig(&self) -> &str {
        &self.rig
    }

    /// The protocol version this actor speaks.
    pub fn protocol_version(&self) -> u32 {
        self.version
    }

    /// How long this actor spins on an input before it blocks ([`ActorArgs::spin`]).
    pub fn spin(&self) -> SpinBudget {
        self.spin
    }

    /// The iceoryx2 node.
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// The domain's iceoryx2 configuration.
    pub fn iox_config(&self) -> &Config {
        &self.config
    }

    /// True once SIGINT/SIGTERM arrived or the parent died.
    pub fn shutdown_requested(&self) -> bool {
        self.shutdown.requested()
    }

    /// The shutdown flag.
    pub fn shutdown(&self) -> &Shutdown {
        &self.shutdown
    }

    /// Sends a heartbeat if one is due. Cheap when none is due; every wait of the runtime calls it.
    pub fn heartbeat(&self) {
        if self.last_heartbeat.get().elapsed() < HEARTBEAT_PERIOD {
            return;
        }
        self.last_heartbeat.set(Instant::now());
        let Some(sender) = self.heartbeat.get() else {
            return;
        };
        let seq = self.heartbeat_seq.get();
        self.heartbeat_seq.set(seq + 1);
        let hb = Heartbeat {
            kind: self.kind,
            rig: self.rig.clone(),
            pid: std::process::id(),
            seq,
        };
        if let Err(e) = sender.send(&hb) {
            tracing::warn!("heartbeat not sent: {e}");
        }
    }

    /// The event loop of a serving actor: spins on `sources` for the actor's spin budget
    /// ([`Actor::spin`]; none by default), then blocks on their listeners, and calls `on_wake`
    /// after each wake-up, with their events drained. `on_wake` then reads every receiver with
    /// `try_recv`. Returns when `on_wake` says [`Flow::Stop`] or on shutdown.
    pub fn serve<E: From<RuntimeError>>(
        &self,
        sources: &[&dyn Wakeable],
        mut on_wake: impl FnMut() -> Result<Flow, E>,
    ) -> Result<(), E> {
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| RuntimeError::ipc("creating waitset", e))?;
        let mut guards = Vec::with_capacity(sources.len());
        for s in sources {
            guards.push(
                waitset
                    .attach_notification(s.listener())
                    .map_err(|e| RuntimeError::ipc("attaching listener", e))?,
            );
        }
        // The tick bounds every wait, so shutdown and heartbeats are never starved.
        let _tick = waitset
            .attach_interval(TICK)
            .map_err(|e| RuntimeError::ipc("tick", e))?;
        loop {
            if !self.spin_until_pending(sources, TICK) {
                // An interrupted wait (a signal) returns early with Ok; the flag below decides.
                waitset
                    .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, TICK)
                    .map_err(|e| RuntimeError::ipc("waiting", e))?;
            }
            for s in sources {
                match s.listener().try_wait(|_| {}) {
                    Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
                    Err(e) => return Err(RuntimeError::ipc("draining listener", e).into()),
                }
            }
            self.heartbeat();
            if self.shutdown_requested() {
                return Ok(());
            }
            if on_wake()? == Flow::Stop {
                return Ok(());
            }
        }
    }

    /// Spins until one of `sources` has a message queued (true), for the spin budget but at
    /// most `slice`, so heartbeats and shutdown are never starved.
    fn spin_until_pending(&self, sources: &[&dyn Wakeable], slice: Duration) -> bool {
        let budget = self.spin.0.min(slice);
        if budget.is_zero() {
            return false;
        }
        let start = Instant::now();
        loop {
            if sources.iter().any(|s| s.has_pending()) {
                return true;
            }
            let spun = start.elapsed();
            if spun >= budget || self.shutdown_requested() {
                return false;
            }
            SpinBudget::turn(spun);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;
    use temper_protocol::Seconds;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Cfg {
        #[serde(default = "twenty")]
        connect_timeout_s: Seconds,
    }

    impl Default for Cfg {
        fn default() -> Self {
            Cfg {
                connect_timeout_s: twenty(),
            }
        }
    }

    fn twenty() -> Seconds {
        Seconds::lit(20.0)
    }

    fn parse(json: &str) -> Result<Cfg, RuntimeError> {
        let mut args = ActorArgs::new("d_", "r");
        args.config = Some(json.into());
        args.parse_config()
    }

    #[test]
    fn a_bad_seconds_value_is_refused_naming_the_field_and_the_bound() {
        let e = parse(r#"{"connect_timeout_s":1e20}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`connect_timeout_s`"), "{e}");
        assert!(e.contains("beyond the bound of 1000000 s"), "{e}");
        let e = parse(r#"{"connect_timeout_s":0}"#).unwrap_err().to_string();
        assert!(
            e.contains("`connect_timeout_s`") && e.contains("more than 0 s"),
            "{e}"
        );
        let e = parse(r#"{"connect_timeout_sec":1}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `connect_timeout_sec`"), "{e}");
        assert_eq!(
            parse(r#"{"connect_timeout_s":2}"#)
                .unwrap()
                .connect_timeout_s
                .get(),
            2.0
        );
        assert_eq!(
            ActorArgs::new("d_", "r")
                .parse_config::<Cfg>()
                .unwrap()
                .connect_timeout_s
                .get(),
            20.0
        );
    }
}
