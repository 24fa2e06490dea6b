//! Typed channels over iceoryx2: a pub-sub service plus an event service of the same name.
//!
//! A [`Sender`] loans a sample, writes the payload in place, sends it and notifies; a
//! [`Receiver`] attaches its listener to a WaitSet (or blocks on it) and copies the small POD
//! payload out. No allocation and no serialization happen on this path. Services are opened
//! once, when the actor starts or a learner takes its rig, never per message.

use std::time::{Duration, Instant};

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::{EventOpenError, EventOpenOrCreateError};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeCreateError, PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use temper_protocol::header::Message;
use temper_protocol::topic::{DEPLOYMENT_SCOPE, parse_service_name, service_name};
use temper_protocol::{Qos, Scope, Topic};

use crate::send_count::SendCount;
use crate::{Actor, RuntimeError, now_ns};

/// How long a receive may spin before it blocks on the listener.
///
/// Zero (the default) blocks at once and burns no CPU while waiting; a few tens of µs get a
/// control loop near the busy-poll floor without occupying a core when idle.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SpinBudget(pub Duration);

impl SpinBudget {
    /// How long a spin only pauses the core: a peer running on another core answers well
    /// within it (the busy-poll floor is about 1 µs).
    const PURE: Duration = Duration::from_micros(10);

    /// One turn of a spin that began `spun` ago: a pause for the core, and past [`Self::PURE`]
    /// a yield too, so a peer waiting for this core (the simulator sharing the driver's) runs
    /// at once instead of at the next scheduler tick.
    pub fn turn(spun: Duration) {
        std::hint::spin_loop();
        if spun >= Self::PURE {
            std::thread::yield_now();
        }
    }
}

/// Whether an endpoint creates its service or waits for a peer to have created it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The serving actor: create the service if needed (identical QoS code everywhere).
    Serve,
    /// A client: wait up to the given time until a peer serves it, checking its version.
    Connect(Duration),
}

pub(crate) type Ipc = ipc::Service;

pub(crate) fn full_name(actor: &Actor, scope: Scope, path: &str) -> String {
    let scope_id = match scope {
        Scope::Rig => actor.rig(),
        Scope::Deployment => DEPLOYMENT_SCOPE,
    };
    service_name(actor.protocol_version(), scope_id, path)
}

pub(crate) fn iox_name(name: &str) -> Result<ServiceName, RuntimeError> {
    ServiceName::new(name).map_err(|e| RuntimeError::ipc(format!("service name `{name}`"), e))
}

/// Waits until `name` exists as a pub-sub service, failing fast when a peer of another protocol
/// version serves the same path.
fn wait_for_service(actor: &Actor, name: &str, timeout: Duration) -> Result<(), RuntimeError> {
    let iox = iox_name(name)?;
    let (ours, rest) = parse_service_name(name).unwrap_or((actor.protocol_version(), name));
    wait_until(actor, name, timeout, Duration::from_millis(10), || {
        let exists = Ipc::does_exist(&iox, actor.iox_config(), MessagingPattern::PublishSubscribe)
            .map_err(|e| RuntimeError::ipc(format!("looking up `{name}`"), e))?;
        if exists {
            return Ok(true);
        }
        match other_version_serving(actor, rest, ours)? {
            Some(theirs) => Err(RuntimeError::ProtocolMismatch {
                service: rest.to_string(),
                ours,
                theirs,
            }),
            None => Ok(false),
        }
    })
}

/// Polls `done` every `step` until it says true, heartbeating; fails with [`RuntimeError::Shutdown`]
/// on shutdown and [`RuntimeError::PeerMissing`] naming `name` after `timeout`.
fn wait_until(
    actor: &Actor,
    name: &str,
    timeout: Duration,
    step: Duration,
    mut done: impl FnMut() -> Result<bool, RuntimeError>,
) -> Result<(), RuntimeError> {
    let start = Instant::now();
    while !done()? {
        if actor.shutdown_requested() {
            return Err(RuntimeError::Shutdown);
        }
        if start.elapsed() >= timeout {
            return Err(RuntimeError::PeerMissing {
                service: name.to_string(),
                waited: timeout,
            });
        }
        actor.heartbeat();
        std::thread::sleep(step);
    }
    Ok(())
}

fn other_version_serving(
    actor: &Actor,
    rest: &str,
    ours: u32,
) -> Result<Option<u32>, RuntimeError> {
    let mut found = None;
    Ipc::list(actor.iox_config(), |details| {
        if let Some((v, r)) = parse_service_name(details.static_details.name().as_str())
            && r == rest
            && v != ours
        {
            found = Some(v);
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    })
    .map_err(|e| RuntimeError::ipc("listing services", e))?;
    Ok(found)
}

pub(crate) type PubSubBuilder<P> =
    iceoryx2::service::builder::publish_subscribe::Builder<P, (), Ipc>;

pub(crate) fn configure<P: core::fmt::Debug + IceoryxSend + ?Sized>(
    b: PubSubBuilder<P>,
    qos: Qos,
) -> PubSubBuilder<P> {
    b.subscriber_max_buffer_size(qos.max_buffer())
        .history_size(qos.history)
        .max_publishers(qos.max_publishers)
        .max_subscribers(qos.max_subscribers)
        .max_nodes(qos.max_publishers + qos.max_subscribers)
        .enable_safe_overflow(qos.safe_overflow)
}

/// Calls `open` until it stops failing with a transient iceoryx2 state: a service a crashed
/// peer's cleanup is removing, or another process is creating, right now (`HangsInCreation`,
/// `IsMarkedForDestruction`). Seen when a rig's actors restart together after a crash.
pub(crate) fn retry_transient<T, E: Transient>(
    mut open: impl FnMut() -> Result<T, E>,
) -> Result<T, E> {
    const ATTEMPTS: u32 = 300;
    let mut attempt = 0;
    loop {
        match open() {
            Err(e) if attempt < ATTEMPTS && e.is_transient() => {
                attempt += 1;
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
            r => return r,
        }
    }
}

/// An iceoryx2 open-or-create error that may clear by itself if the call is repeated shortly.
pub(crate) trait Transient {
    /// The service is being created or removed by another process right now.
    fn is_transient(&self) -> bool;
}

impl Transient for PublishSubscribeOpenOrCreateError {
    fn is_transient(&self) -> bool {
        use PublishSubscribeCreateError as C;
        use PublishSubscribeOpenError as O;
        matches!(
            self,
            Self::PublishSubscribeOpenError(O::HangsInCreation | O::IsMarkedForDestruction)
                | Self::PublishSubscribeCreateError(C::HangsInCreation)
        )
    }
}

impl Transient for EventOpenOrCreateError {
    fn is_transient(&self) -> bool {
        matches!(
            self,
            Self::EventOpenError(
                EventOpenError::HangsInCreation | EventOpenError::IsMarkedForDestruction
            )
        )
    }
}

pub(crate) fn connect_if_client(
    actor: &Actor,
    name: &str,
    role: Role,
) -> Result<ServiceName, RuntimeError> {
    if let Role::Connect(timeout) = role {
        wait_for_service(actor, name, timeout)?;
    }
    iox_name(name)
}

fn open_pubsub<P: core::fmt::Debug + ZeroCopySend>(
    actor: &Actor,
    name: &str,
    qos: Qos,
    role: Role,
) -> Result<PortFactory<Ipc, P, ()>, RuntimeError> {
    let iox = connect_if_client(actor, name, role)?;
    retry_transient(|| {
        configure(
            actor.node().service_builder(&iox).publish_subscribe::<P>(),
            qos,
        )
        .open_or_create()
    })
    .map_err(|e| RuntimeError::ipc(format!("opening `{name}`"), e))
}

pub(crate) fn open_bytes(
    actor: &Actor,
    name: &str,
    qos: Qos,
    role: Role,
) -> Result<PortFactory<Ipc, [u8], ()>, RuntimeError> {
    let iox = connect_if_client(actor, name, role)?;
    retry_transient(|| {
        configure(
            actor
                .node()
                .service_builder(&iox)
                .publish_subscribe::<[u8]>(),
            qos,
        )
        .open_or_create()
    })
    .map_err(|e| RuntimeError::ipc(format!("opening `{name}`"), e))
}

pub(crate) fn open_event(
    actor: &Actor,
    name: &str,
    qos: Qos,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<Ipc>, RuntimeError> {
    let iox = iox_name(name)?;
    retry_transient(|| {
        actor
            .node()
            .service_builder(&iox)
            .event()
            .max_notifiers(qos.max_publishers)
            .max_listeners(qos.max_subscribers)
            .max_nodes(qos.max_publishers + qos.max_subscribers)
            .open_or_create()
    })
    .map_err(|e| RuntimeError::ipc(format!("opening event `{name}`"), e))
}

/// The notifier of the event service next to `name`.
pub(crate) fn open_notifier(
    actor: &Actor,
    name: &str,
    qos: Qos,
) -> Result<Notifier<Ipc>, RuntimeError> {
    open_event(actor, name, qos)?
        .notifier_builder()
        .create()
        .map_err(|e| RuntimeError::ipc(format!("notifier on `{name}`"), e))
}

/// The listener of the event service next to `name`.
pub(crate) fn open_listener(
    actor: &Actor,
    name: &str,
    qos: Qos,
) -> Result<Listener<Ipc>, RuntimeError> {
    open_event(actor, name, qos)?
        .listener_builder()
        .create()
        .map_err(|e| RuntimeError::ipc(format!("listener on `{name}`"), e))
}

/// Blocks on `listener` for at most `slice` (100 ms at most, so shutdown and heartbeats are
/// never starved); a signal that interrupts the wait is a wake-up like any other.
pub(crate) fn block_on(
    listener: &Listener<Ipc>,
    name: &str,
    slice: Duration,
) -> Result<(), RuntimeError> {
    match listener.timed_wait(|_| {}, slice.min(Duration::from_millis(100))) {
        Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
        Err(e) => Err(RuntimeError::ipc(format!("wait on `{name}`"), e)),
    }
}

/// Waits until `subscribers()` is at least one: what a sender of a request checks before the
/// first one.
pub(crate) fn wait_for_subscriber(
    actor: &Actor,
    name: &str,
    timeout: Duration,
    subscribers: impl Fn() -> usize,
) -> Result<(), RuntimeError> {
    wait_until(actor, name, timeout, Duration::from_millis(5), || {
        Ok(subscribers() > 0)
    })
}

/// The sending end of a data-plane topic.
pub struct Sender<T: Topic> {
    name: String,
    service: PortFactory<Ipc, T::Payload, ()>,
    publisher: Publisher<Ipc, T::Payload, ()>,
    notifier: Notifier<Ipc>,
    count: SendCount,
}

impl<T: Topic> Sender<T> {
    /// Opens the sender of topic `T` on the actor's rig (or deployment).
    pub fn open(actor: &Actor, role: Role) -> Result<Self, RuntimeError> {
        let name = full_name(actor, T::SCOPE, T::PATH);
        let service = open_pubsub::<T::Payload>(actor, &name, T::QOS, role)?;
        let publisher = service
            .publisher_builder()
            .create()
            .map_err(|e| RuntimeError::ipc(format!("publisher on `{name}`"), e))?;
        let notifier = open_notifier(actor, &name, T::QOS)?;
        Ok(Self {
            count: SendCount::new(&name),
            name,
            service,
            publisher,
            notifier,
        })
    }

    /// Stamps the header's send time and count, writes `msg` into a loaned sample, sends and
    /// notifies. Returns the number of receivers that got it.
    pub fn send(&self, mut msg: T::Payload) -> Result<usize, RuntimeError> {
        let h = msg.header_mut();
        h.stamp_ns = now_ns();
        h.sent = self.count.next();
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| RuntimeError::ipc(format!("loan on `{}`", self.name), e))?;
        let delivered = sample
            .write_payload(msg)
            .send()
            .map_err(|e| RuntimeError::ipc(format!("send on `{}`", self.name), e))?;
        self.notifier
            .notify()
            .map_err(|e| RuntimeError::ipc(format!("notify on `{}`", self.name), e))?;
        Ok(delivered)
    }

    /// Sends a request that must reach at least one receiver; "nobody listening" is an error,
    /// never a silent drop.
    pub fn request(&self, msg: T::Payload) -> Result<(), RuntimeError> {
        match self.send(msg)? {
            0 => Err(RuntimeError::PeerMissing {
                service: self.name.clone(),
                waited: Duration::ZERO,
            }),
            _ => Ok(()),
        }
    }

    /// Waits until at least one receiver is connected.
    pub fn wait_for_receiver(&self, actor: &Actor, timeout: Duration) -> Result<(), RuntimeError> {
        wait_for_subscriber(actor, &self.name, timeout, || {
            self.service.dynamic_config().number_of_subscribers()
        })
    }

    /// The full service name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

/// Anything a serving actor's WaitSet can wake on.
pub trait Wakeable {
    /// The listener to attach.
    fn listener(&self) -> &Listener<Ipc>;

    /// Whether a message is queued (what a spinning loop polls, in shared memory, with no
    /// system call). An error reads as true, so the next receive reports it.
    fn has_pending(&self) -> bool;
}

/// The receiving end of a data-plane topic.
pub struct Receiver<T: Topic> {
    name: String,
    _service: PortFactory<Ipc, T::Payload, ()>,
    subscriber: Subscriber<Ipc, T::Payload, ()>,
    listener: Listener<Ipc>,
}

impl<T: Topic> Receiver<T> {
    /// Opens the receiver of topic `T` on the actor's rig (or deployment).
    pub fn open(actor: &Actor, role: Role) -> Result<Self, RuntimeError> {
        let name = full_name(actor, T::SCOPE, T::PATH);
        let service = open_pubsub::<T::Payload>(actor, &name, T::QOS, role)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(T::QOS.buffer)
            .create()
            .map_err(|e| RuntimeError::ipc(format!("subscriber on `{name}`"), e))?;
        let listener = open_listener(actor, &name, T::QOS)?;
        Ok(Self {
            name,
            _service: service,
            subscriber,
            listener,
        })
    }

    /// The next message, if one is queued (copied out of shared memory).
    pub fn try_recv(&self) -> Result<Option<T::Payload>, RuntimeError> {
        self.subscriber
            .receive()
            .map(|s| s.map(|sample| *sample))
            .map_err(|e| RuntimeError::ipc(format!("receive on `{}`", self.name), e))
    }

    /// Waits for the reply to request `seq` (replies echo it), spinning for `spin` and then
    /// blocking on the listener. Stale replies to earlier requests are skipped.
    pub fn recv_reply(
        &self,
        actor: &Actor,
        seq: u64,
        timeout: Duration,
        spin: SpinBudget,
    ) -> Result<T::Payload, RuntimeError> {
        let start = Instant::now();
        loop {
            while let Some(msg) = self.try_recv()? {
                if msg.header().seq == seq {
                    return Ok(msg);
                }
                tracing::debug!(
                    "`{}`: skipped stale reply {} (waiting for {seq})",
                    self.name,
                    msg.header().seq
                );
            }
            let elapsed = start.elapsed();
            if elapsed >= timeout {
                return Err(RuntimeError::NoReply {
                    service: self.name.clone(),
                    seq,
                    waited: timeout,
                });
            }
            if actor.shutdown_requested() {
                return Err(RuntimeError::Shutdown);
            }
            if elapsed < spin.0 {
                SpinBudget::turn(elapsed);
                continue;
            }
            block_on(&self.listener, &self.name, timeout - elapsed)?;
            actor.heartbeat();
        }
    }

    /// The full service name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl<T: Topic> Wakeable for Receiver<T> {
    fn listener(&self) -> &Listener<Ipc> {
        &self.listener
    }

    fn has_pending(&self) -> bool {
        self.subscriber.has_samples().unwrap_or(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_service_in_creation_or_removal_is_retried() {
        use PublishSubscribeOpenOrCreateError as P;
        assert!(
            P::PublishSubscribeOpenError(PublishSubscribeOpenError::HangsInCreation).is_transient()
        );
        assert!(
            P::PublishSubscribeOpenError(PublishSubscribeOpenError::IsMarkedForDestruction)
                .is_transient()
        );
        assert!(
            P::PublishSubscribeCreateError(PublishSubscribeCreateError::HangsInCreation)
                .is_transient()
        );
        assert!(
            !P::PublishSubscribeOpenError(PublishSubscribeOpenError::IncompatibleTypes)
                .is_transient()
        );
        assert!(
            !P::PublishSubscribeCreateError(PublishSubscribeCreateError::AlreadyExists)
                .is_transient()
        );
        assert!(!P::SystemInFlux.is_transient());
        assert!(
            EventOpenOrCreateError::EventOpenError(EventOpenError::IsMarkedForDestruction)
                .is_transient()
        );
        assert!(!EventOpenOrCreateError::SystemInFlux.is_transient());
    }

    #[test]
    fn a_transient_error_is_retried_until_it_clears_and_a_lasting_one_is_returned_at_once() {
        let mut calls = 0;
        let r: Result<u32, _> = retry_transient(|| {
            calls += 1;
            if calls < 3 {
                Err(EventOpenOrCreateError::EventOpenError(
                    EventOpenError::HangsInCreation,
                ))
            } else {
                Ok(7)
            }
        });
        assert_eq!((r.ok(), calls), (Some(7), 3));
        let mut calls = 0;
        let r: Result<u32, _> = retry_transient(|| {
            calls += 1;
            Err(EventOpenOrCreateError::SystemInFlux)
        });
        assert!(r.is_err());
        assert_eq!(calls, 1);
    }
}
