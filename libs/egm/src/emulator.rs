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
}

/// A running emulated controller; stopped (its thread joined) on drop.
pub struct EmulatedController {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    counts: Arc<Mutex<Counts>>,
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
        let thread = std::thread::Builder::new()
            .name("egm-controller".into())
            .spawn({
                let (stop, counts) = (Arc::clone(&stop), Arc::clone(&counts));
                let period = Duration::from_secs_f64(cfg.cycle_s.get());
                move || {
                    serve(
                        socket,
                        Controller::new(cfg),
                        period,
                        link,
                        &stop,
                        &counts,
                        on_arrival,
                    )
                }
            })?;
        Ok(Self {
            addr,
            stop,
            counts,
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

fn serve(
    socket: UdpSocket,
    mut ctl: Controller,
    period: Duration,
    link: EmulatorLink,
    stop: &AtomicBool,
    counts: &Mutex<Counts>,
    mut on_arrival: impl FnMut(&JointsDeg),
) -> io::Result<()> {
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut start = Instant::now();
    let mut refusals_logged = 0;
    while !stop.load(Ordering::Relaxed) {
        let sent = ctl.feedback();
        let awaited = sent.last().map(|f| f.time_ms);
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
            socket.set_read_timeout(Some(left))?;
            match socket.recv_from(&mut buf) {
                Ok((n, from)) => match decode_setpoint(&buf[..n]) {
                    Ok(s) if from == link.sensor => {
                        ctl.receive(&s);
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
        *counts.lock().unwrap_or_else(|p| p.into_inner()) = ctl.counts();
    }
    Ok(())
}
