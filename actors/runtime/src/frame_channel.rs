//! Depth frames over iceoryx2: a `[f32; 3]` slice service with a [`FrameHeader`], written in
//! place into the loaned shared memory (no copy, no serialization) and read in place.

use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use temper_protocol::frame::{FRAME_PATH, FrameHeader};

use crate::channel::{Ipc, Role, Wakeable, block_on, open_listener, open_notifier};
use crate::send_count::SendCount;
use crate::{Actor, RuntimeError, now_ns};

/// One point of an organized cloud.
pub type Point = [f32; 3];

type FrameService = crate::slice_channel::SliceService<FrameHeader>;

/// Frame QoS: the slice channel's (one publisher, a few readers such as perception and a
/// capture tool, no history, a queue of one: a stale frame is never worth reading).
const QOS: temper_protocol::Qos = crate::slice_channel::QOS;

fn open_frames(actor: &Actor, role: Role) -> Result<(String, FrameService), RuntimeError> {
    crate::slice_channel::open_slices::<FrameHeader>(actor, FRAME_PATH, role)
}

/// The camera's end: loans a frame, lets the caller write every point in place, sends it.
pub struct FrameSender {
    name: String,
    service: FrameService,
    publisher: Publisher<Ipc, [Point], FrameHeader>,
    notifier: Notifier<Ipc>,
    count: SendCount,
}

impl FrameSender {
    /// Opens the frame service of the actor's rig for frames of up to `max_points` points.
    pub fn open(actor: &Actor, max_points: usize) -> Result<Self, RuntimeError> {
        let (name, service) = open_frames(actor, Role::Serve)?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(max_points)
            .allocation_strategy(AllocationStrategy::Static)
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

    /// Sends a frame of `header.width × header.height` points; `point(i)` computes point `i`
    /// (row-major) straight into shared memory. Returns the number of readers.
    pub fn send_with(
        &self,
        mut header: FrameHeader,
        point: impl FnMut(usize) -> Point,
    ) -> Result<usize, RuntimeError> {
        let n = header.width as usize * header.height as usize;
        header.header.stamp_ns = now_ns();
        header.header.sent = self.count.next();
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
}

/// A received frame, borrowed in place from shared memory until dropped.
pub struct Frame(Sample<Ipc, [Point], FrameHeader>);

impl Frame {
    /// The header.
    pub fn header(&self) -> &FrameHeader {
        self.0.user_header()
    }

    /// The points, row-major.
    pub fn points(&self) -> &[Point] {
        self.0.payload()
    }
}

/// A reader's end of the frame service.
pub struct FrameReceiver {
    name: String,
    _service: FrameService,
    subscriber: Subscriber<Ipc, [Point], FrameHeader>,
    listener: Listener<Ipc>,
}

impl FrameReceiver {
    /// Opens the frame service of the actor's rig, waiting for the camera as `role` says.
    pub fn open(actor: &Actor, role: Role) -> Result<Self, RuntimeError> {
        let (name, service) = open_frames(actor, role)?;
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

    /// The newest frame, if one is queued.
    pub fn try_recv(&self) -> Result<Option<Frame>, RuntimeError> {
        self.subscriber
            .receive()
            .map(|s| s.map(Frame))
            .map_err(|e| RuntimeError::ipc(format!("receive on `{}`", self.name), e))
    }
}

impl FrameReceiver {
    /// Waits up to `timeout` for the frame answering request `seq` (frames echo it); older
    /// frames are dropped on the way.
    pub fn recv_frame(
        &self,
        actor: &Actor,
        seq: u64,
        timeout: Duration,
    ) -> Result<Frame, RuntimeError> {
        let start = Instant::now();
        loop {
            while let Some(frame) = self.try_recv()? {
                if frame.header().header.seq == seq {
                    return Ok(frame);
                }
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
            block_on(&self.listener, &self.name, timeout - elapsed)?;
            actor.heartbeat();
        }
    }
}

impl Wakeable for FrameReceiver {
    fn listener(&self) -> &Listener<Ipc> {
        &self.listener
    }

    fn has_pending(&self) -> bool {
        self.subscriber.has_samples().unwrap_or(true)
    }
}
