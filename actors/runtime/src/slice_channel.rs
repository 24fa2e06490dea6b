//! Point slices over iceoryx2: a `[f32; 3]` slice service with a user header `H`, on any rig
//! path, written in place into the loaned shared memory and read in place (the generic sibling
//! of [`crate::frame_channel`], for clouds whose size varies from sample to sample).
//!
//! Every sample is a new cloud; a reader that falls behind sees only the newest (a queue of
//! one). The publisher's memory starts at the size the sender asks for and grows in powers of
//! two when a larger cloud comes, so no size limit has to be known up front.

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use temper_protocol::frame::FrameHeader;
use temper_protocol::{Header, Scope};

use crate::channel::{
    Ipc, Role, Wakeable, connect_if_client, full_name, open_listener, open_notifier,
};
use crate::frame_channel::Point;
use crate::send_count::SendCount;
use crate::{Actor, RuntimeError, now_ns};

/// The rig path of perception's edge clouds: per frame, the edge clouds H of the percept's
/// objects, concatenated in the percept's order (`objects[i].edges` points each), in the
/// percept's table frame, with the frame's [`FrameHeader`] as the user header; sent just before
/// the frame's `ScenePercept` (empty when the frame could not be perceived).
pub const EDGES_PATH: &str = "perception/edges";

/// A user header that carries a message [`Header`] (stamped with the send time).
pub trait SliceHeader: core::fmt::Debug + Copy + Default + ZeroCopySend + 'static {
    /// The message header.
    fn header(&self) -> &Header;
    /// The message header, mutable.
    fn header_mut(&mut self) -> &mut Header;
}

impl SliceHeader for FrameHeader {
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
}

pub(crate) type SliceService<H> = PortFactory<Ipc, [Point], H>;

/// A recorder's queue of slices: room for the clouds of a few trial steps, so a recorder
/// that the scheduler keeps off the CPU for a while (every core busy with the rig's control
/// loop) still reads every one. Each publisher's shared memory holds this many slices per
/// reader (and two borrowed ones): at 320×240, 29 MB for a frame service.
pub(crate) const RECORDER_SLICES: usize = 8;

/// One publisher, a few readers, no history, the newest sample wins.
pub(crate) const QOS: temper_protocol::Qos = temper_protocol::Qos {
    buffer: 1,
    history: 0,
    max_publishers: 1,
    max_subscribers: 3,
    safe_overflow: true,
};

pub(crate) type SliceBuilder<H> =
    iceoryx2::service::builder::publish_subscribe::Builder<[Point], H, Ipc>;

/// The slice service `iox` with the settings every opener uses.
pub(crate) fn slice_builder<H: SliceHeader>(actor: &Actor, iox: &ServiceName) -> SliceBuilder<H> {
    actor
        .node()
        .service_builder(iox)
        .publish_subscribe::<[Point]>()
        .user_header::<H>()
        .subscriber_max_buffer_size(RECORDER_SLICES)
        .subscriber_max_borrowed_samples(2)
        .history_size(QOS.history)
        .max_publishers(QOS.max_publishers)
        .max_subscribers(QOS.max_subscribers)
        .max_nodes(QOS.max_publishers + QOS.max_subscribers)
        .enable_safe_overflow(QOS.safe_overflow)
}

pub(crate) fn open_slices<H: SliceHeader>(
    actor: &Actor,
    path: &str,
    role: Role,
) -> Result<(String, SliceService<H>), RuntimeError> {
    let name = full_name(actor, Scope::Rig, path);
    let iox = connect_if_client(actor, &name, role)?;
    let service =
        crate::channel::retry_transient(|| slice_builder::<H>(actor, &iox).open_or_create())
            .map_err(|e| RuntimeError::ipc(format!("opening `{name}`"), e))?;
    Ok((name, service))
}

/// The writing end: loans a slice, lets the caller write every point in place, sends it.
pub struct SliceSender<H: SliceHeader> {
    name: String,
    service: SliceService<H>,
    publisher: Publisher<Ipc, [Point], H>,
    notifier: Notifier<Ipc>,
    count: SendCount,
}

impl<H: SliceHeader> SliceSender<H> {
    /// Opens (creating if needed) the slice service at rig `path`, with room for
    /// `initial_points` points at first; larger clouds grow the memory.
    pub fn open(actor: &Actor, path: &str, initial_points: usize) -> Result<Self, RuntimeError> {
        let (name, service) = open_slices::<H>(actor, path, Role::Serve)?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(initial_points.max(1))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| RuntimeError::ipc(format!("publisher on `{name}`"), e))?;
        let notifier = open_notifier(actor, &name, QOS)?;
        Ok(Self {
            count: SendCount::new(&name),
            name,
            service,
            publisher,
            notifier,
        })
    }

    /// Waits until at least one reader is connected.
    pub fn wait_for_receiver(
        &self,
        actor: &Actor,
        timeout: std::time::Duration,
    ) -> Result<(), RuntimeError> {
        crate::channel::wait_for_subscriber(actor, &self.name, timeout, || {
            use iceoryx2::service::port_factory::PortFactory as _;
            self.service.dynamic_config().number_of_subscribers()
        })
    }

    /// Sends a slice of `n` points (`n` may be 0); `point(i)` computes point `i` straight into
    /// shared memory. Stamps the header's send time; returns the number of readers.
    pub fn send_with(
        &self,
        mut header: H,
        n: usize,
        point: impl FnMut(usize) -> Point,
    ) -> Result<usize, RuntimeError> {
        let h = header.header_mut();
        h.stamp_ns = now_ns();
        h.sent = self.count.next();
        let mut sample = self
            .publisher
            .loan_slice_uninit(n)
            .map_err(|e| RuntimeError::ipc(format!("loan of {n} points on `{}`", self.name), e))?;
        *sample.user_header_mut() = header;
        let delivered = sample
            .write_from_fn(point)
            .send()
            .map_err(|e| RuntimeError::ipc(format!("send on `{}`", self.name), e))?;
        self.notifier
            .notify()
            .map_err(|e| RuntimeError::ipc(format!("notify on `{}`", self.name), e))?;
        Ok(delivered)
    }

    /// The full service name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

/// A received slice, borrowed in place from shared memory until dropped.
pub struct Slice<H: SliceHeader>(pub(crate) Sample<Ipc, [Point], H>);

impl<H: SliceHeader> Slice<H> {
    /// The user header.
    pub fn header(&self) -> &H {
        self.0.user_header()
    }

    /// The points.
    pub fn points(&self) -> &[Point] {
        self.0.payload()
    }
}

/// The reading end of a slice service.
pub struct SliceReceiver<H: SliceHeader> {
    name: String,
    _service: SliceService<H>,
    subscriber: Subscriber<Ipc, [Point], H>,
    listener: Listener<Ipc>,
}

impl<H: SliceHeader> SliceReceiver<H> {
    /// Opens the slice service at rig `path`, waiting for its publisher as `role` says
    /// ([`Role::Serve`] opens or creates it without waiting).
    pub fn open(actor: &Actor, path: &str, role: Role) -> Result<Self, RuntimeError> {
        let (name, service) = open_slices::<H>(actor, path, role)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(QOS.buffer)
            .create()
            .map_err(|e| RuntimeError::ipc(format!("subscriber on `{name}`"), e))?;
        let listener = open_listener(actor, &name, QOS)?;
        Ok(Self {
            name,
            _service: service,
            subscriber,
            listener,
        })
    }

    /// The newest slice, if one is queued.
    pub fn try_recv(&self) -> Result<Option<Slice<H>>, RuntimeError> {
        self.subscriber
            .receive()
            .map(|s| s.map(Slice))
            .map_err(|e| RuntimeError::ipc(format!("receive on `{}`", self.name), e))
    }

    /// The full service name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl<H: SliceHeader> Wakeable for SliceReceiver<H> {
    fn listener(&self) -> &Listener<Ipc> {
        &self.listener
    }

    fn has_pending(&self) -> bool {
        self.subscriber.has_samples().unwrap_or(true)
    }
}
