//! A recorder's taps: read-only subscriptions to a rig's services that never change how the
//! rig behaves.
//!
//! A tap on the data plane never creates a service. It subscribes once the service exists, and for a request
//! service (one whose sender checks that someone receives) only once the serving actor has
//! subscribed: otherwise a learner's "is the gripper driver there?" would be answered by the
//! recorder. Its queue is [`Qos::RECORDER_BUFFER`] deep (a slice service's: eight), and every
//! sample carries the id of the publisher that sent it, so the recorder can find gaps in each
//! publisher's [`Header::sent`] count.
//!
//! [`Qos::RECORDER_BUFFER`]: temper_protocol::Qos::RECORDER_BUFFER
//! [`Header::sent`]: temper_protocol::Header::sent

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError;
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use temper_protocol::{ControlTopic, Qos, Scope, Topic};

use crate::channel::{Ipc, configure, full_name, iox_name};
use crate::frame_channel::Point;
use crate::slice_channel::{RECORDER_SLICES, Slice, SliceHeader, slice_builder};
use crate::{Actor, RuntimeError};

/// The id of the publisher a tapped sample came from.
pub type PublisherId = u128;

/// A subscription that is attached once its service is ready (see the module docs).
struct Lazy<
    P: core::fmt::Debug + IceoryxSend + ?Sized + 'static,
    H: core::fmt::Debug + ZeroCopySend + 'static,
> {
    name: String,
    iox: ServiceName,
    needs_server: bool,
    service: Option<PortFactory<Ipc, P, H>>,
    subscriber: Option<Subscriber<Ipc, P, H>>,
}

impl<
    P: core::fmt::Debug + IceoryxSend + ?Sized + 'static,
    H: core::fmt::Debug + ZeroCopySend + 'static,
> Lazy<P, H>
{
    fn new(name: String, needs_server: bool) -> Result<Self, RuntimeError> {
        Ok(Self {
            iox: iox_name(&name)?,
            name,
            needs_server,
            service: None,
            subscriber: None,
        })
    }

    /// Subscribes if the service is ready; true once subscribed. `open` opens the service,
    /// `None` while it is not there yet.
    fn attach(
        &mut self,
        buffer: usize,
        open: impl FnOnce(&ServiceName) -> Result<Option<PortFactory<Ipc, P, H>>, RuntimeError>,
    ) -> Result<bool, RuntimeError> {
        if self.subscriber.is_some() {
            return Ok(true);
        }
        if self.service.is_none() {
            self.service = open(&self.iox)?;
        }
        let Some(service) = &self.service else {
            return Ok(false);
        };
        if self.needs_server && service.dynamic_config().number_of_subscribers() == 0 {
            return Ok(false);
        }
        let subscriber = service
            .subscriber_builder()
            .buffer_size(buffer)
            .create()
            .map_err(|e| RuntimeError::ipc(format!("tap on `{}`", self.name), e))?;
        self.subscriber = Some(subscriber);
        Ok(true)
    }

    fn error(&self, e: impl core::fmt::Debug) -> RuntimeError {
        RuntimeError::ipc(format!("receive on `{}`", self.name), e)
    }
}

/// Opens the existing service `iox` with `open`; `None` while it does not exist, or is being
/// created or removed right now.
fn open_existing<
    P: core::fmt::Debug + IceoryxSend + ?Sized + 'static,
    H: core::fmt::Debug + ZeroCopySend + 'static,
>(
    actor: &Actor,
    name: &str,
    iox: &ServiceName,
    open: impl FnOnce() -> Result<PortFactory<Ipc, P, H>, PublishSubscribeOpenError>,
) -> Result<Option<PortFactory<Ipc, P, H>>, RuntimeError> {
    let exists = Ipc::does_exist(iox, actor.iox_config(), MessagingPattern::PublishSubscribe)
        .map_err(|e| RuntimeError::ipc(format!("looking up `{name}`"), e))?;
    if !exists {
        return Ok(None);
    }
    match open() {
        Ok(s) => Ok(Some(s)),
        Err(
            PublishSubscribeOpenError::DoesNotExist
            | PublishSubscribeOpenError::HangsInCreation
            | PublishSubscribeOpenError::IsMarkedForDestruction,
        ) => Ok(None),
        Err(e) => Err(RuntimeError::ipc(format!("tapping `{name}`"), e)),
    }
}

/// A tap on a data-plane topic of the actor's rig.
pub struct TopicTap<T: Topic>(Lazy<T::Payload, ()>);

impl<T: Topic> TopicTap<T> {
    /// A tap on `T`; `request`: its sender needs a receiver, so wait for the server.
    pub fn new(actor: &Actor, request: bool) -> Result<Self, RuntimeError> {
        Ok(Self(Lazy::new(
            full_name(actor, T::SCOPE, T::PATH),
            request,
        )?))
    }

    /// Subscribes if the service is ready; true once subscribed.
    pub fn attach(&mut self, actor: &Actor) -> Result<bool, RuntimeError> {
        let name = self.0.name.clone();
        self.0.attach(Qos::RECORDER_BUFFER, |iox| {
            open_existing(actor, &name, iox, || {
                configure(
                    actor
                        .node()
                        .service_builder(iox)
                        .publish_subscribe::<T::Payload>(),
                    T::QOS,
                )
                .open()
            })
        })
    }

    /// The next message and its publisher, if one is queued.
    pub fn try_recv(&self) -> Result<Option<(PublisherId, T::Payload)>, RuntimeError> {
        let Some(sub) = &self.0.subscriber else {
            return Ok(None);
        };
        let sample = sub.receive().map_err(|e| self.0.error(e))?;
        Ok(sample.map(|s| (s.header().publisher_id().value(), *s)))
    }

    /// The full service name.
    pub fn name(&self) -> &str {
        &self.0.name
    }
}

/// A tap on a slice service of the actor's rig (depth frames, edge clouds).
pub struct SliceTap<H: SliceHeader>(Lazy<[Point], H>);

impl<H: SliceHeader> SliceTap<H> {
    /// A tap on the slices at rig `path`.
    pub fn new(actor: &Actor, path: &str) -> Result<Self, RuntimeError> {
        Ok(Self(Lazy::new(full_name(actor, Scope::Rig, path), false)?))
    }

    /// Subscribes if the service is ready; true once subscribed.
    pub fn attach(&mut self, actor: &Actor) -> Result<bool, RuntimeError> {
        let name = self.0.name.clone();
        self.0.attach(RECORDER_SLICES, |iox| {
            open_existing(actor, &name, iox, || slice_builder::<H>(actor, iox).open())
        })
    }

    /// The next slice (in place) and its publisher, if one is queued.
    pub fn try_recv(&self) -> Result<Option<(PublisherId, Slice<H>)>, RuntimeError> {
        let Some(sub) = &self.0.subscriber else {
            return Ok(None);
        };
        let sample = sub.receive().map_err(|e| self.0.error(e))?;
        Ok(sample.map(|s| (s.header().publisher_id().value(), Slice(s))))
    }

    /// The full service name.
    pub fn name(&self) -> &str {
        &self.0.name
    }
}

/// A tap on a rig-scope control-plane topic: its encoded messages, as sent. Unlike the other
/// taps it creates its service, so it hears a learner's first report.
pub struct ControlTap<T: ControlTopic>(Lazy<[u8], ()>, core::marker::PhantomData<T>);

impl<T: ControlTopic> ControlTap<T> {
    /// A tap on `T` of the actor's rig.
    pub fn new(actor: &Actor) -> Result<Self, RuntimeError> {
        let name = full_name(actor, T::SCOPE, T::PATH);
        Ok(Self(Lazy::new(name, false)?, core::marker::PhantomData))
    }

    /// Subscribes if the service is ready; true once subscribed.
    pub fn attach(&mut self, actor: &Actor) -> Result<bool, RuntimeError> {
        // Created here if need be: a learner opens its side as a server too, and reports
        // sent before the recorder subscribed would never reach it.
        let name = self.0.name.clone();
        self.0.attach(T::QOS.max_buffer(), |iox| {
            crate::channel::retry_transient(|| {
                configure(
                    actor
                        .node()
                        .service_builder(iox)
                        .publish_subscribe::<[u8]>(),
                    T::QOS,
                )
                .open_or_create()
            })
            .map(Some)
            .map_err(|e| RuntimeError::ipc(format!("tapping `{name}`"), e))
        })
    }

    /// The next encoded message and its publisher, if one is queued.
    pub fn try_recv(&self) -> Result<Option<(PublisherId, Vec<u8>)>, RuntimeError> {
        let Some(sub) = &self.0.subscriber else {
            return Ok(None);
        };
        let sample = sub.receive().map_err(|e| self.0.error(e))?;
        Ok(sample.map(|s| (s.header().publisher_id().value(), s.payload().to_vec())))
    }

    /// The full service name.
    pub fn name(&self) -> &str {
        &self.0.name
    }
}
