//! The emulated controller on a UDP socket, in a thread of its own: each cycle it sends its
//! feedback to the sensor's address, takes the setpoints that come back, and runs the cycle.
//!
//! In `lockstep` (a simulator that does not pace in wall time), a cycle in which the sensor
//! has answered while a motion is under way ends at the answer, so a motion takes the round
//! trips it needs and not its controller time; at rest, and when no answer comes, a cycle
//! lasts its full period. Either way every cycle advances the controller's clock by one
//! period, so the motion, in controller time, is the same.

use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::controller::{Controller, ControllerConfig, Counts};
use crate::wire::{JointsDeg, MAX_DATAGRAM, decode_setpoint, encode_feedback};

/// Where the emulated controller listens and whom it streams to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EmulatorLink {
    /// Its own address (port 0: any free one).
    pub bind: SocketAddr,
    /// The sensor's (the arm driver's) address: the only one whose setpoints it takes.
    pub sensor: SocketAddr,
    /// End a cycle at the sensor's answer while a motion is under way.
    pub lockstep: bool,
    /// Keep the timing of each setpoint received ([`EmulatedController::take_timings`]).
    pub timing: bool,
}

/// When one setpoint arrived, ns since the controller started, and how long after the
/// feedback it answers (the controller's round trip), if it answers the cycle's feedback.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SetpointTiming {
    /// Arrival, ns since the start.
    pub at_ns: u64,
    /// Feedback sent to this setpoint received, ns.
    pub answer_ns: Option<u64>,
}

/// The most timings kept (about 13 minutes at 250 Hz).
const MAX_TIMINGS: usize = 200_000;

/// A running emulated controller; stopped (its thread joined) on drop.
pub struct EmulatedController {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    counts: Arc<Mutex<Counts>>,
    timings: Arc<Mutex<Vec<SetpointTiming>>>,
    thread: Option<JoinHandle<io::Result<()>>>,
}

impl EmulatedController {
    /// Binds `link.bind` and starts streaming. `on_arrival` runs in the controller's thread
    /// each time the axes come into position at a new setpoint, before the feedback that
    /// shows it is sent.
    pub fn spawn(
        cfg: ControllerConfig,
        link: EmulatorLink,
        on_arrival: impl FnMut(&JointsDeg) + Send + 'static,
    ) -> io::Result<Self> {
        if let Some(p) = cfg.problem() {
            return Err(io::Error::new(io::ErrorKind::InvalidInput, p));
        }
        let socket = UdpSocket::bind(link.bind)?;
        let addr = socket.local_addr()?;
        let stop = Arc::new(AtomicBool::new(false));
        let counts = Arc::new(Mutex::new(Counts::default()));
        let timings = Arc::new(Mutex::new(Vec::new()));
        let shared = Shared {
            stop: Arc::clone(&stop),
            counts: Arc::clone(&counts),
            timings: Arc::clone(&timings),
        };
        let period = Duration::from_secs_f64(cfg.cycle_s.get());
        let thread = std::thread::Builder::new()
            .name("egm-controller".into())
            .spawn(move || {
                serve(
                    socket,
                    Controller::new(cfg),
                    period,
                    link,
                    &shared,
                    on_arrival,
                )
            })?;
        Ok(Self {
            addr,
            stop,
            counts,
            timings,
            thread: Some(thread),
        })
    }

    /// The address it listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// What it has counted so far.
    pub fn counts(&self) -> Counts {
        *self.counts.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The timings kept so far (with `timing`), taken out.
    pub fn take_timings(&self) -> Vec<SetpointTiming> {
        std::mem::take(&mut *self.timings.lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// False once its thread has ended (a socket error).
    pub fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }
}

impl Drop for EmulatedController {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            match t.join() {
                Ok(Err(e)) => tracing::warn!("the emulated EGM controller stopped: {e}"),
                Err(_) => tracing::warn!("the emulated EGM controller's thread panicked"),
                Ok(Ok(())) => {}
            }
        }
    }
}

/// Waits up to `limit` for `socket` to have a datagram. `ppoll(2)` times out on a
/// high-resolution timer; a socket's own read timeout counts in scheduler ticks (10 ms on many
/// kernels), which would stretch the controller's 4 ms cycle.
fn readable_within(socket: &UdpSocket, limit: Duration) -> io::Result<bool> {
    use std::os::fd::AsRawFd;
    let mut fd = libc::pollfd {
        fd: socket.as_raw_fd(),
        events: libc::POLLIN,
        revents: 0,
    };
    let ts = libc::timespec {
        tv_sec: limit.as_secs() as libc::time_t,
        tv_nsec: libc::c_long::from(limit.subsec_nanos() as i32),
    };
    // SAFETY: one valid pollfd, a valid timespec, no signal mask.
    let n = unsafe { libc::ppoll(&mut fd, 1, &ts, std::ptr::null()) };
    match n {
        -1 => {
            let e = io::Error::last_os_error();
            if e.kind() == io::ErrorKind::Interrupted {
                Ok(false)
            } else {
                Err(e)
            }
        }
        0 => Ok(false),
        _ => Ok(true),
    }
}

/// What the controller's thread shares with its handle.
struct Shared {
    stop: Arc<AtomicBool>,
    counts: Arc<Mutex<Counts>>,
    timings: Arc<Mutex<Vec<SetpointTiming>>>,
}

fn serve(
    socket: UdpSocket,
    mut ctl: Controller,
    period: Duration,
    link: EmulatorLink,
    shared: &Shared,
    mut on_arrival: impl FnMut(&JointsDeg),
) -> io::Result<()> {
    // Waits are `readable_within`'s; a read never blocks.
    socket.set_nonblocking(true)?;
    let mut buf = [0u8; MAX_DATAGRAM];
    let began = Instant::now();
    let mut start = began;
    let mut refusals_logged = 0;
    while !shared.stop.load(Ordering::Relaxed) {
        let sent = ctl.feedback();
        let awaited = sent.last().map(|f| f.time_ms);
        let sent_at = Instant::now();
        for f in &sent {
            // Nobody listening yet (the driver not started, or restarting): the controller
            // streams on regardless, as a real one does.
            let _ = socket.send_to(&encode_feedback(f), link.sensor);
        }
        let deadline = start + period;
        let mut answered = false;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            if !readable_within(&socket, left)? {
                continue;
            }
            match socket.recv_from(&mut buf) {
                Ok((n, from)) => match decode_setpoint(&buf[..n]) {
                    Ok(s) if from == link.sensor => {
                        ctl.receive(&s);
                        if link.timing {
                            let now = Instant::now();
                            let mut t = shared.timings.lock().unwrap_or_else(|p| p.into_inner());
                            if t.len() < MAX_TIMINGS {
                                t.push(SetpointTiming {
                                    at_ns: (now - began).as_nanos() as u64,
                                    answer_ns: (awaited == Some(s.time_ms))
                                        .then(|| (now - sent_at).as_nanos() as u64),
                                });
                            }
                        }
                        if link.lockstep && awaited == Some(s.time_ms) && ctl.moving() {
                            answered = true;
                            break;
                        }
                    }
                    other => {
                        ctl.refuse();
                        if refusals_logged < 10 {
                            refusals_logged += 1;
                            match other {
                                Err(e) => tracing::warn!("EGM datagram from {from} refused: {e}"),
                                Ok(_) => tracing::warn!(
                                    "EGM setpoint from {from} refused: the sensor is {}",
                                    link.sensor
                                ),
                            }
                        }
                    }
                },
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock
                            | io::ErrorKind::TimedOut
                            | io::ErrorKind::ConnectionRefused
                            | io::ErrorKind::Interrupted
                    ) => {}
                Err(e) => return Err(e),
            }
        }
        if let Some(q) = ctl.step() {
            on_arrival(&q);
        }
        start = if answered { Instant::now() } else { deadline };
        *shared.counts.lock().unwrap_or_else(|p| p.into_inner()) = ctl.counts();
    }
    Ok(())
}
