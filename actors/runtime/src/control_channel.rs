//! Control-plane channels: serde messages through the one codec, in iceoryx2 byte slices.
//!
//! Not on the hot path: a message is encoded into a scratch vector, then copied into the
//! loaned slice (the topic's `MAX_LEN` bounds it).

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use temper_protocol::{ControlTopic, codec};

use crate::channel::{Ipc, Role, Wakeable, full_name, open_bytes, open_listener, open_notifier};
use crate::{Actor, RuntimeError};

/// The sending end of a control-plane topic (serde messages through the codec).
pub struct ControlSender<T: ControlTopic> {
    name: String,
    publisher: Publisher<Ipc, [u8], ()>,
    notifier: Notifier<Ipc>,
    _topic: core::marker::PhantomData<T>,
}

impl<T: ControlTopic> ControlSender<T> {
    /// Opens the sender of control topic `T`.
    pub fn open(actor: &Actor, role: Role) -> Result<Self, RuntimeError> {
        let name = full_name(actor, T::SCOPE, T::PATH);
        let service = open_bytes(actor, &name, T::QOS, role)?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(T::MAX_LEN)
            .allocation_strategy(AllocationStrategy::Static)
            .create()
            .map_err(|e| RuntimeError::ipc(format!("publisher on `{name}`"), e))?;
        let notifier = open_notifier(actor, &name, T::QOS)?;
        Ok(Self {
            name,
            publisher,
            notifier,
            _topic: core::marker::PhantomData,
        })
    }

    /// Encodes and sends `msg`; returns the number of receivers that got it.
    pub fn send(&self, msg: &T::Message) -> Result<usize, RuntimeError> {
        let bytes = codec::encode(msg)?;
        if bytes.len() > T::MAX_LEN {
            return Err(RuntimeError::TooLarge {
                service: self.name.clone(),
                len: bytes.len(),
                max: T::MAX_LEN,
            });
        }
        let sample = self
            .publisher
            .loan_slice_uninit(bytes.len())
            .map_err(|e| RuntimeError::ipc(format!("loan on `{}`", self.name), e))?;
        let delivered = sample
            .write_from_slice(&bytes)
            .send()
            .map_err(|e| RuntimeError::ipc(format!("send on `{}`", self.name), e))?;
        self.notifier
            .notify()
            .map_err(|e| RuntimeError::ipc(format!("notify on `{}`", self.name), e))?;
        Ok(delivered)
    }
}

/// The receiving end of a control-plane topic.
pub struct ControlReceiver<T: ControlTopic> {
    name: String,
    _service: PortFactory<Ipc, [u8], ()>,
    subscriber: Subscriber<Ipc, [u8], ()>,
    listener: Listener<Ipc>,
    _topic: core::marker::PhantomData<T>,
}

impl<T: ControlTopic> ControlReceiver<T> {
    /// Opens the receiver of control topic `T`.
    pub fn open(actor: &Actor, role: Role) -> Result<Self, RuntimeError> {
        let name = full_name(actor, T::SCOPE, T::PATH);
        let service = open_bytes(actor, &name, T::QOS, role)?;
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
            _topic: core::marker::PhantomData,
        })
    }

    /// The next message, if one is queued. A message that does not decode is returned as an
    /// error (it names the problem) and consumed, so one bad peer cannot wedge the queue.
    pub fn try_recv(&self) -> Result<Option<Result<T::Message, RuntimeError>>, RuntimeError> {
        let sample = self
            .subscriber
            .receive()
            .map_err(|e| RuntimeError::ipc(format!("receive on `{}`", self.name), e))?;
        Ok(sample.map(|s| codec::decode::<T::Message>(s.payload()).map_err(RuntimeError::from)))
    }

    /// The full service name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl<T: ControlTopic> Wakeable for ControlReceiver<T> {
    fn listener(&self) -> &Listener<Ipc> {
        &self.listener
    }

    fn has_pending(&self) -> bool {
        self.subscriber.has_samples().unwrap_or(true)
    }
}
