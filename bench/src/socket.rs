//! The socket baselines between two processes: a Unix domain stream socket and UDP on
//! loopback, both bincode-framed ([`crate::framing`]), each either blocking in the kernel or
//! busy-polling a non-blocking socket. Buffers are allocated once per path.

use std::io::{ErrorKind, Read, Write};
use std::net::UdpSocket;
use std::os::unix::net::{UnixListener, UnixStream};
use std::time::{Duration, Instant};

use crate::framing::{LEN_PREFIX, WireHeader, body_len, decode_body, encode_frame, frame_buffer};
use crate::measure::{RoundTrip, Summary, measure};
use crate::path::{PathSpec, WaitMode};
use crate::payload::{REPLY_BYTES, checksum, expected_checksum, verify};
use crate::peer::{PeerProcess, PeerRole, announce_ready};
use crate::{BenchError, Context};

/// How long the measuring side waits for one reply.
const REPLY_TIMEOUT: Duration = Duration::from_secs(10);
/// How long a peer waits for the next request.
const IDLE_TIMEOUT: Duration = Duration::from_secs(60);

/// Whether sockets block in the kernel (`Blocking`) or are polled (`BusyPoll`).
fn nonblocking(mode: WaitMode) -> Result<bool, BenchError> {
    match mode {
        WaitMode::Blocking => Ok(false),
        WaitMode::BusyPoll => Ok(true),
        WaitMode::SpinThenBlock(_) => Err(BenchError::Option(
            "the socket baselines block or busy-poll; spin-then-block is iceoryx2's".into(),
        )),
    }
}

/// Keeps calling `op` while it would block, until `deadline`; other errors end it.
fn retry<T>(
    deadline: Instant,
    what: &str,
    mut op: impl FnMut() -> std::io::Result<T>,
) -> Result<T, BenchError> {
    loop {
        match op() {
            Ok(v) => return Ok(v),
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                // A non-blocking poll is a syscall: reading the clock each time costs little.
                // A blocking socket gets here only when its read timeout expired.
                if Instant::now() >= deadline {
                    return Err(BenchError::io(what.to_string())(e));
                }
                std::hint::spin_loop();
            }
            Err(e) => return Err(BenchError::io(what.to_string())(e)),
        }
    }
}

fn read_exact(s: &mut UnixStream, buf: &mut [u8], deadline: Instant) -> Result<(), BenchError> {
    let mut off = 0;
    while off < buf.len() {
        let rest = buf.get_mut(off..).unwrap_or_default();
        match retry(deadline, "reading the unix socket", || s.read(rest))? {
            0 => {
                return Err(BenchError::Peer("the unix socket closed mid-frame".into()));
            }
            n => off += n,
        }
    }
    Ok(())
}

fn write_all(s: &mut UnixStream, buf: &[u8], deadline: Instant) -> Result<(), BenchError> {
    let mut off = 0;
    while off < buf.len() {
        let rest = buf.get(off..).unwrap_or_default();
        off += retry(deadline, "writing the unix socket", || s.write(rest))?;
    }
    Ok(())
}

/// Reads one length-prefixed frame into `buf`; returns its body.
fn read_frame<'b>(
    s: &mut UnixStream,
    buf: &'b mut [u8],
    deadline: Instant,
) -> Result<&'b [u8], BenchError> {
    let mut prefix = [0u8; LEN_PREFIX];
    read_exact(s, &mut prefix, deadline)?;
    let len = body_len(prefix);
    let cap = buf.len();
    let body = buf
        .get_mut(..len)
        .ok_or_else(|| BenchError::Codec(format!("a {len} B frame exceeds the {cap} B buffer")))?;
    read_exact(s, body, deadline)?;
    Ok(body)
}

/// Checks a reply body against request `seq` of `size` bytes and reads its payload.
fn check_reply(name: &str, seq: u64, size: usize, body: &[u8]) -> Result<(), BenchError> {
    let corrupt = |detail| BenchError::Corrupt {
        path: name.to_string(),
        seq,
        detail,
    };
    let (h, payload) = decode_body(body)?;
    verify(seq, size, h.seq, h.checksum).map_err(|m| corrupt(m.to_string()))?;
    let read = checksum(payload);
    if payload.len() != REPLY_BYTES || read != expected_checksum(REPLY_BYTES, seq) {
        return Err(corrupt(format!("reply payload checksum {read}")));
    }
    Ok(())
}

fn request(seq: u64, size: usize, stop: bool) -> WireHeader {
    WireHeader {
        seq,
        checksum: 0,
        stop,
        len: size as u64,
    }
}

fn reply(seq: u64, sum: u64) -> WireHeader {
    WireHeader {
        seq,
        checksum: sum,
        stop: false,
        len: REPLY_BYTES as u64,
    }
}

struct UnixPing {
    stream: UnixStream,
    out: Vec<u8>,
    inn: Vec<u8>,
    size: usize,
    name: String,
}

impl RoundTrip for UnixPing {
    fn round_trip(&mut self, seq: u64) -> Result<(), BenchError> {
        let deadline = Instant::now() + REPLY_TIMEOUT;
        let n = encode_frame(&mut self.out, &request(seq, self.size, false), true)?;
        write_all(
            &mut self.stream,
            self.out.get(..n).unwrap_or_default(),
            deadline,
        )?;
        let body = read_frame(&mut self.stream, &mut self.inn, deadline)?;
        check_reply(&self.name, seq, self.size, body)
    }

    fn finish(&mut self) -> Result<(), BenchError> {
        let n = encode_frame(&mut self.out, &request(0, 0, true), true)?;
        let deadline = Instant::now() + REPLY_TIMEOUT;
        write_all(
            &mut self.stream,
            self.out.get(..n).unwrap_or_default(),
            deadline,
        )
    }
}

/// Measures a Unix-socket path against a peer process.
pub fn measure_unix(spec: &PathSpec, ctx: &Context) -> Result<Summary, BenchError> {
    let nb = nonblocking(spec.mode)?;
    let path = ctx.scratch.join(format!("uds-{}.sock", ctx.index));
    let role = PeerRole {
        transport: spec.transport,
        mode: spec.mode,
        size: spec.size,
        rendezvous: path.display().to_string(),
    };
    let peer = PeerProcess::spawn(&role, ctx.peer_cpu)?;
    let stream = UnixStream::connect(&path)
        .map_err(BenchError::io(format!("connecting to {}", path.display())))?;
    stream
        .set_nonblocking(nb)
        .and_then(|()| stream.set_read_timeout(Some(REPLY_TIMEOUT)))
        .map_err(BenchError::io("configuring the unix socket"))?;
    let mut rt = UnixPing {
        stream,
        out: frame_buffer(spec.size),
        inn: frame_buffer(REPLY_BYTES),
        size: spec.size,
        name: spec.name(),
    };
    let summary = measure(&mut rt, ctx.warmup, spec.samples)?;
    peer.finish()?;
    let _ = std::fs::remove_file(&path);
    Ok(summary)
}

/// The Unix-socket peer: accepts one connection and echoes until the stop frame.
pub fn serve_unix(role: &PeerRole) -> Result<(), BenchError> {
    let nb = nonblocking(role.mode)?;
    let _ = std::fs::remove_file(&role.rendezvous);
    let listener = UnixListener::bind(&role.rendezvous)
        .map_err(BenchError::io(format!("binding {}", role.rendezvous)))?;
    announce_ready("");
    let (mut stream, _) = listener
        .accept()
        .map_err(BenchError::io("accepting the measuring side"))?;
    stream
        .set_nonblocking(nb)
        .and_then(|()| stream.set_read_timeout(Some(IDLE_TIMEOUT)))
        .map_err(BenchError::io("configuring the unix socket"))?;
    let mut inn = frame_buffer(role.size);
    let mut out = frame_buffer(REPLY_BYTES);
    loop {
        let deadline = Instant::now() + IDLE_TIMEOUT;
        let body = read_frame(&mut stream, &mut inn, deadline)?;
        let (h, payload) = decode_body(body)?;
        if h.stop {
            return Ok(());
        }
        let sum = checksum(payload);
        let n = encode_frame(&mut out, &reply(h.seq, sum), true)?;
        write_all(&mut stream, out.get(..n).unwrap_or_default(), deadline)?;
    }
}

struct UdpPing {
    socket: UdpSocket,
    out: Vec<u8>,
    inn: Vec<u8>,
    size: usize,
    name: String,
}

impl RoundTrip for UdpPing {
    fn round_trip(&mut self, seq: u64) -> Result<(), BenchError> {
        let deadline = Instant::now() + REPLY_TIMEOUT;
        let n = encode_frame(&mut self.out, &request(seq, self.size, false), false)?;
        let datagram = self.out.get(..n).unwrap_or_default();
        retry(deadline, "sending the request datagram", || {
            self.socket.send(datagram)
        })?;
        let socket = &self.socket;
        let inn = &mut self.inn;
        let got = retry(deadline, "receiving the reply datagram", || {
            socket.recv(inn)
        })?;
        check_reply(
            &self.name,
            seq,
            self.size,
            self.inn.get(..got).unwrap_or_default(),
        )
    }

    fn finish(&mut self) -> Result<(), BenchError> {
        let n = encode_frame(&mut self.out, &request(0, 0, true), false)?;
        let datagram = self.out.get(..n).unwrap_or_default();
        let deadline = Instant::now() + REPLY_TIMEOUT;
        retry(deadline, "sending the stop datagram", || {
            self.socket.send(datagram)
        })
        .map(|_| ())
    }
}

/// Measures a UDP loopback path against a peer process.
pub fn measure_udp(spec: &PathSpec, ctx: &Context) -> Result<Summary, BenchError> {
    if spec.size > spec.transport.max_payload() {
        return Err(BenchError::Option(format!(
            "UDP carries at most {} B in one datagram, not {}",
            spec.transport.max_payload(),
            spec.size
        )));
    }
    let nb = nonblocking(spec.mode)?;
    let role = PeerRole {
        transport: spec.transport,
        mode: spec.mode,
        size: spec.size,
        rendezvous: "127.0.0.1:0".into(),
    };
    let peer = PeerProcess::spawn(&role, ctx.peer_cpu)?;
    let socket = UdpSocket::bind("127.0.0.1:0").map_err(BenchError::io("binding udp"))?;
    socket
        .connect(peer.info())
        .and_then(|()| socket.set_nonblocking(nb))
        .and_then(|()| socket.set_read_timeout(Some(REPLY_TIMEOUT)))
        .map_err(BenchError::io(format!(
            "connecting udp to `{}`",
            peer.info()
        )))?;
    let mut rt = UdpPing {
        socket,
        out: frame_buffer(spec.size),
        inn: frame_buffer(REPLY_BYTES),
        size: spec.size,
        name: spec.name(),
    };
    let summary = measure(&mut rt, ctx.warmup, spec.samples)?;
    peer.finish()?;
    Ok(summary)
}

/// The UDP peer: binds, announces its address, echoes until the stop datagram.
pub fn serve_udp(role: &PeerRole) -> Result<(), BenchError> {
    let nb = nonblocking(role.mode)?;
    let socket =
        UdpSocket::bind(&role.rendezvous).map_err(BenchError::io("binding the udp peer"))?;
    socket
        .set_nonblocking(nb)
        .and_then(|()| socket.set_read_timeout(Some(IDLE_TIMEOUT)))
        .map_err(BenchError::io("configuring the udp peer"))?;
    let addr = socket
        .local_addr()
        .map_err(BenchError::io("the udp peer's address"))?;
    announce_ready(&addr.to_string());
    let mut inn = frame_buffer(role.size);
    let mut out = frame_buffer(REPLY_BYTES);
    loop {
        let deadline = Instant::now() + IDLE_TIMEOUT;
        let (got, from) = retry(deadline, "receiving a request datagram", || {
            socket.recv_from(&mut inn)
        })?;
        let (h, payload) = decode_body(inn.get(..got).unwrap_or_default())?;
        if h.stop {
            return Ok(());
        }
        let sum = checksum(payload);
        let n = encode_frame(&mut out, &reply(h.seq, sum), false)?;
        let datagram = out.get(..n).unwrap_or_default();
        retry(deadline, "sending a reply datagram", || {
            socket.send_to(datagram, from)
        })?;
    }
}
