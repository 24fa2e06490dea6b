//! The iceoryx2 floor: publish-subscribe ping-pong between two processes. Requests are `[u8]`
//! slices loaned from shared memory and written in place; replies likewise; each side reads
//! the whole payload where it lies. The hand-off variant ([`Transport::Iceoryx2Handoff`])
//! writes the header and the first byte of each page, and the receiver reads the header and
//! those bytes: the cost of handing a loaned buffer over, without the payload work. In the
//! blocking modes each send is followed by a notify
//! on an event service of the same name, as temper's channels do.

use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections as _;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::event::PortFactory as EventService;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use temper_runtime::Domain;

use crate::measure::{RoundTrip, Summary, measure};
use crate::path::{PathSpec, Transport, WaitMode};
use crate::payload::{
    REPLY_BYTES, checksum, expected_checksum, expected_touched_checksum, fill_byte, touched,
    touched_checksum, verify,
};
use crate::peer::{PeerProcess, PeerRole, announce_ready};
use crate::{BenchError, Context};

type Ipc = ipc::Service;

/// The user header of every request and reply.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("temper_bench::Stamp")]
#[repr(C)]
pub struct Stamp {
    /// The request's sequence number (a reply echoes it).
    pub seq: u64,
    /// In a reply: the checksum of the request's payload as the peer read it.
    pub checksum: u64,
    /// Non-zero: the last message, the peer stops.
    pub stop: u64,
}

/// How long the measuring side waits for one reply before it gives up on the peer.
const REPLY_TIMEOUT: Duration = Duration::from_secs(10);
/// How long the peer waits for the next request before it decides the parent is gone.
const IDLE_TIMEOUT: Duration = Duration::from_secs(60);

/// One direction: a pub-sub slice service and the event service beside it.
struct Channel {
    service: PortFactory<Ipc, [u8], Stamp>,
    event: EventService<Ipc>,
}

fn open_channel(node: &Node<Ipc>, name: &str) -> Result<Channel, BenchError> {
    let iox = ServiceName::new(name).map_err(|e| BenchError::ipc(format!("name `{name}`"), e))?;
    // One request in flight: the smallest queues keep the publisher's segment at 3 samples.
    let service = node
        .service_builder(&iox)
        .publish_subscribe::<[u8]>()
        .user_header::<Stamp>()
        .subscriber_max_buffer_size(1)
        .subscriber_max_borrowed_samples(1)
        .history_size(0)
        .max_publishers(1)
        .max_subscribers(1)
        .max_nodes(2)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| BenchError::ipc(format!("opening `{name}`"), e))?;
    let event = node
        .service_builder(&iox)
        .event()
        .max_notifiers(1)
        .max_listeners(1)
        .max_nodes(2)
        .open_or_create()
        .map_err(|e| BenchError::ipc(format!("opening event `{name}`"), e))?;
    Ok(Channel { service, event })
}

/// One process's end: it sends on `out` and receives on `inn`. Fields drop in order, ports
/// before services before the node.
struct End {
    publisher: Publisher<Ipc, [u8], Stamp>,
    notifier: Notifier<Ipc>,
    subscriber: Subscriber<Ipc, [u8], Stamp>,
    listener: Listener<Ipc>,
    _out: Channel,
    _inn: Channel,
    _node: Node<Ipc>,
}

fn open_end(domain: &Domain, out: &str, inn: &str, max_len: usize) -> Result<End, BenchError> {
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .config(&domain.config()?)
        .create::<Ipc>()
        .map_err(|e| BenchError::ipc("creating node", e))?;
    let out_ch = open_channel(&node, out)?;
    let inn_ch = open_channel(&node, inn)?;
    let publisher = out_ch
        .service
        .publisher_builder()
        .initial_max_slice_len(max_len.max(1))
        .max_loaned_samples(1)
        .create()
        .map_err(|e| BenchError::ipc(format!("publisher on `{out}`"), e))?;
    let notifier = out_ch
        .event
        .notifier_builder()
        .create()
        .map_err(|e| BenchError::ipc(format!("notifier on `{out}`"), e))?;
    let subscriber = inn_ch
        .service
        .subscriber_builder()
        .buffer_size(1)
        .create()
        .map_err(|e| BenchError::ipc(format!("subscriber on `{inn}`"), e))?;
    let listener = inn_ch
        .event
        .listener_builder()
        .create()
        .map_err(|e| BenchError::ipc(format!("listener on `{inn}`"), e))?;
    Ok(End {
        publisher,
        notifier,
        subscriber,
        listener,
        _out: out_ch,
        _inn: inn_ch,
        _node: node,
    })
}

impl End {
    /// Loans `len` bytes, writes the pattern of `stamp.seq` in place (every byte, or with
    /// `handoff` the first byte of each page only: [`touched`]), sends, and notifies unless
    /// the peer busy-polls.
    fn send(
        &self,
        stamp: Stamp,
        len: usize,
        mode: WaitMode,
        handoff: bool,
    ) -> Result<(), BenchError> {
        let mut sample = self
            .publisher
            .loan_slice_uninit(len)
            .map_err(|e| BenchError::ipc(format!("loan of {len} B"), e))?;
        *sample.user_header_mut() = stamp;
        let byte = fill_byte(stamp.seq);
        let sample = if handoff {
            let payload = sample.payload_mut();
            for i in touched(len) {
                if let Some(b) = payload.get_mut(i) {
                    b.write(byte);
                }
            }
            // SAFETY: the slice lies in the publisher's mmap'd shared-memory segment, whose
            // bytes are all initialised (zero-filled by the kernel or left by an earlier
            // sample); any u8 value is valid, and the receiver reads only the bytes written
            // above (`touched_checksum`).
            unsafe { sample.assume_init() }
        } else {
            sample.write_from_fn(|_| byte)
        };
        let delivered = sample.send().map_err(|e| BenchError::ipc("send", e))?;
        if delivered == 0 {
            return Err(BenchError::Peer("no subscriber received the sample".into()));
        }
        if mode != WaitMode::BusyPoll {
            self.notifier
                .notify()
                .map_err(|e| BenchError::ipc("notify", e))?;
        }
        Ok(())
    }

    fn try_receive(&self) -> Result<Option<Sample<Ipc, [u8], Stamp>>, BenchError> {
        self.subscriber
            .receive()
            .map_err(|e| BenchError::ipc("receive", e))
    }

    /// The next sample, waiting as `mode` says, until `deadline`.
    fn next(
        &self,
        mode: WaitMode,
        waitset: &WaitSet<Ipc>,
        deadline: Instant,
    ) -> Result<Option<Sample<Ipc, [u8], Stamp>>, BenchError> {
        let start = Instant::now();
        let mut polls = 0u32;
        loop {
            if let Some(s) = self.try_receive()? {
                return Ok(Some(s));
            }
            match mode {
                WaitMode::BusyPoll => {
                    polls = polls.wrapping_add(1);
                    // Reading the clock every poll would cost more than the poll itself.
                    if polls.is_multiple_of(1024) && Instant::now() >= deadline {
                        return Ok(None);
                    }
                    std::hint::spin_loop();
                }
                WaitMode::SpinThenBlock(budget) => {
                    let now = Instant::now();
                    if now >= deadline {
                        return Ok(None);
                    }
                    if now - start < budget {
                        std::hint::spin_loop();
                        continue;
                    }
                    // Like the runtime's `recv_reply`: block on the listener itself.
                    self.listener
                        .timed_wait(|_| {}, deadline - now)
                        .map_err(|e| BenchError::ipc("listener wait", e))?;
                }
                WaitMode::Blocking => {
                    let now = Instant::now();
                    if now >= deadline {
                        return Ok(None);
                    }
                    waitset
                        .wait_and_process_once_with_timeout(
                            |_| CallbackProgression::Stop,
                            deadline - now,
                        )
                        .map_err(|e| BenchError::ipc("waitset wait", e))?;
                    // Drain, or the WaitSet wakes again at once for the same event.
                    self.listener
                        .try_wait(|_| {})
                        .map_err(|e| BenchError::ipc("draining listener", e))?;
                }
            }
        }
    }
}

fn waitset() -> Result<WaitSet<Ipc>, BenchError> {
    WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(|e| BenchError::ipc("creating waitset", e))
}

fn names(base: &str) -> (String, String) {
    (format!("{base}/ping"), format!("{base}/pong"))
}

struct Ping<'a> {
    end: &'a End,
    waitset: &'a WaitSet<Ipc>,
    spec: &'a PathSpec,
    name: String,
}

impl RoundTrip for Ping<'_> {
    fn round_trip(&mut self, seq: u64) -> Result<(), BenchError> {
        let stamp = Stamp {
            seq,
            checksum: 0,
            stop: 0,
        };
        let handoff = self.spec.transport == Transport::Iceoryx2Handoff;
        self.end
            .send(stamp, self.spec.size, self.spec.mode, handoff)?;
        let deadline = Instant::now() + REPLY_TIMEOUT;
        let reply = self
            .end
            .next(self.spec.mode, self.waitset, deadline)?
            .ok_or_else(|| BenchError::Timeout {
                path: self.name.clone(),
                seq,
                waited: REPLY_TIMEOUT,
            })?;
        let s = *reply.user_header();
        let corrupt = |detail| BenchError::Corrupt {
            path: self.name.clone(),
            seq,
            detail,
        };
        if handoff {
            let want = expected_touched_checksum(self.spec.size, seq);
            if s.seq != seq || s.checksum != want {
                return Err(corrupt(format!(
                    "hand-off echo: request {}, touched checksum {} (expected {want})",
                    s.seq, s.checksum
                )));
            }
        } else {
            verify(seq, self.spec.size, s.seq, s.checksum).map_err(|m| corrupt(m.to_string()))?;
        }
        let read = checksum(reply.payload());
        if read != expected_checksum(REPLY_BYTES, seq) || reply.payload().len() != REPLY_BYTES {
            return Err(corrupt(format!("reply payload checksum {read}")));
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), BenchError> {
        let stop = Stamp {
            seq: 0,
            checksum: 0,
            stop: 1,
        };
        self.end.send(stop, 1, self.spec.mode, false)
    }
}

/// Measures `spec` against a peer process in the context's domain.
pub fn measure_path(spec: &PathSpec, ctx: &Context) -> Result<Summary, BenchError> {
    let base = format!("bench/{}", ctx.index);
    let (ping, pong) = names(&base);
    let end = open_end(ctx.domain, &ping, &pong, spec.size)?;
    let ws = waitset()?;
    let _guard = ws
        .attach_notification(&end.listener)
        .map_err(|e| BenchError::ipc("attaching listener", e))?;
    let role = PeerRole {
        transport: spec.transport,
        mode: spec.mode,
        size: spec.size,
        rendezvous: format!("{}/{base}", ctx.domain.prefix()),
    };
    let peer = PeerProcess::spawn(&role, ctx.peer_cpu)?;
    end.publisher
        .update_connections()
        .map_err(|e| BenchError::ipc("connecting publisher", e))?;
    let mut rt = Ping {
        end: &end,
        waitset: &ws,
        spec,
        name: spec.name(),
    };
    let summary = measure(&mut rt, ctx.warmup, spec.samples)?;
    peer.finish()?;
    Ok(summary)
}

/// The peer's side: echoes every request with a 64 B reply until told to stop.
pub fn serve(role: &PeerRole) -> Result<(), BenchError> {
    let (prefix, base) = role
        .rendezvous
        .split_once('/')
        .ok_or_else(|| BenchError::Option(format!("rendezvous `{}`", role.rendezvous)))?;
    let domain = Domain::new(prefix)?;
    let (ping, pong) = names(base);
    let end = open_end(&domain, &pong, &ping, REPLY_BYTES)?;
    let ws = waitset()?;
    let _guard = ws
        .attach_notification(&end.listener)
        .map_err(|e| BenchError::ipc("attaching listener", e))?;
    announce_ready("");
    loop {
        let Some(request) = end.next(role.mode, &ws, Instant::now() + IDLE_TIMEOUT)? else {
            return Err(BenchError::Timeout {
                path: "peer".into(),
                seq: 0,
                waited: IDLE_TIMEOUT,
            });
        };
        let s = *request.user_header();
        if s.stop != 0 {
            return Ok(());
        }
        let sum = match role.transport {
            // The hand-off receiver reads the header and the touched bytes only.
            Transport::Iceoryx2Handoff => touched_checksum(request.payload()),
            _ => checksum(request.payload()),
        };
        drop(request);
        let reply = Stamp {
            seq: s.seq,
            checksum: sum,
            stop: 0,
        };
        end.send(reply, REPLY_BYTES, role.mode, false)?;
    }
}
