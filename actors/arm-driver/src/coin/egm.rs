//! S1's ABB IRB 140 over Externally Guided Motion (`docs/egm.md`): a thread answers every
//! feedback the controller sends (250 Hz) with a joint setpoint — the hold position at rest,
//! the trajectory's next point during a motion — and [`EgmArm::move_to`] waits for the motion
//! to be done (the feedback within tolerance of the goal) or to fault.
//!
//! Safety: a goal has passed the envelope and the joint ranges before it gets here; a fault
//! (every controller state but "following", or no feedback for `no_feedback_cycles`) ends the
//! motion with its name and no further setpoint is sent until the next motion; on shutdown
//! mid-motion, one setpoint holding the axes where they are goes out and the stream stops, so
//! the controller's EGM times out holding. The driver's last setpoint is never a motion.

use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use temper_egm::fault::ControllerFault;
use temper_egm::tool::tool_position;
use temper_egm::wire::MAX_DATAGRAM;
use temper_egm::{
    Feedback, Follower, JointsDeg, MotionFault, Next, Setpoint, SetpointEncoder, StreamConfig,
    decode_feedback,
};

use crate::backend::BackendFault;
use crate::coin::backend::{ArmBackend, ToolGoal};

/// The EGM link of an IRB 140 (the arm driver's `egm` section).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct EgmArmConfig {
    /// Where temper listens: the address and port the controller's UDPUC device sends to.
    pub bind: String,
    /// The controller: an IP (any port) or IP:port. Only its datagrams are read; setpoints go
    /// back to where its feedback comes from.
    pub controller: String,
    /// How motions are streamed.
    pub stream: StreamConfig,
}

impl Default for EgmArmConfig {
    fn default() -> Self {
        Self {
            bind: "0.0.0.0:6510".into(),
            controller: "192.168.125.1".into(),
            stream: StreamConfig::default(),
        }
    }
}

/// Whose datagrams the link reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Peer {
    Ip(IpAddr),
    Addr(SocketAddr),
}

impl Peer {
    fn accepts(self, from: SocketAddr) -> bool {
        match self {
            Peer::Ip(ip) => from.ip() == ip,
            Peer::Addr(a) => from == a,
        }
    }
}

impl EgmArmConfig {
    fn addresses(&self) -> Result<(SocketAddr, Peer), String> {
        let bind = self.bind.parse::<SocketAddr>().map_err(|_| {
            format!(
                "`egm.bind` = {:?} is not an address and port (e.g. \"0.0.0.0:6510\")",
                self.bind
            )
        })?;
        let peer = match (
            self.controller.parse::<IpAddr>(),
            self.controller.parse::<SocketAddr>(),
        ) {
            (Ok(ip), _) => Peer::Ip(ip),
            (_, Ok(a)) => Peer::Addr(a),
            _ => {
                return Err(format!(
                    "`egm.controller` = {:?} is not an IP address or address:port",
                    self.controller
                ));
            }
        };
        Ok((bind, peer))
    }

    /// Why this link cannot be used, naming the field, if so.
    pub fn problem(&self) -> Option<String> {
        if let Err(e) = self.addresses() {
            return Some(e);
        }
        self.stream.problem().map(|p| format!("`egm.stream`: {p}"))
    }
}

enum Mode {
    /// At rest: each feedback is answered with the hold position (the first feedback's own
    /// position until a motion has ended).
    Idle(Option<JointsDeg>),
    /// A motion, and when it was asked for.
    Moving(Box<Follower>, Instant),
    /// After a fault: nothing is sent until the next motion.
    Paused,
}

struct Link {
    mode: Mode,
    outcome: Option<Result<JointsDeg, BackendFault>>,
    last: Option<Feedback>,
    sent: u64,
    malformed: u64,
    motions: u64,
}

struct Shared {
    link: Mutex<Link>,
    changed: Condvar,
    stop: AtomicBool,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, Link> {
        self.link.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// The IRB 140 over EGM.
pub struct EgmArm<'a> {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    cfg: StreamConfig,
    tcp_m: [f64; 3],
    reply_timeout: Duration,
    watch: Box<dyn Fn() -> bool + 'a>,
}

impl<'a> EgmArm<'a> {
    /// Binds the link and starts answering the controller. `tcp_m` is the tool point on the
    /// flange; a motion longer than `reply_timeout` is a fault; `watch` is called while a
    /// motion runs (a heartbeat) and says whether to shut down.
    pub fn open(
        cfg: &EgmArmConfig,
        tcp_m: [f64; 3],
        reply_timeout: Duration,
        watch: Box<dyn Fn() -> bool + 'a>,
    ) -> Result<Self, BackendFault> {
        let (bind, peer) = cfg.addresses().map_err(BackendFault::Link)?;
        if let Some(p) = cfg.stream.problem() {
            return Err(BackendFault::Link(p));
        }
        let socket = UdpSocket::bind(bind)
            .map_err(|e| BackendFault::Link(format!("binding the EGM port {bind}: {e}")))?;
        let shared = Arc::new(Shared {
            link: Mutex::new(Link {
                mode: Mode::Idle(None),
                outcome: None,
                last: None,
                sent: 0,
                malformed: 0,
                motions: 0,
            }),
            changed: Condvar::new(),
            stop: AtomicBool::new(false),
        });
        let thread = std::thread::Builder::new()
            .name("egm-stream".into())
            .spawn({
                let shared = Arc::clone(&shared);
                let stream = cfg.stream.clone();
                move || serve(socket, peer, &stream, &shared)
            })
            .map_err(|e| BackendFault::Link(format!("starting the EGM stream: {e}")))?;
        Ok(Self {
            shared,
            thread: Some(thread),
            cfg: cfg.stream.clone(),
            tcp_m,
            reply_timeout,
            watch,
        })
    }

    /// Waits up to `limit` for the controller's feedback; returns it.
    pub fn wait_for_feedback(&self, limit: Duration) -> Option<Feedback> {
        let start = Instant::now();
        let mut l = self.shared.lock();
        loop {
            if let Some(f) = l.last {
                return Some(f);
            }
            let left = limit.saturating_sub(start.elapsed());
            if left.is_zero() || (self.watch)() {
                return None;
            }
            l = self
                .shared
                .changed
                .wait_timeout(l, left.min(Duration::from_millis(20)))
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
    }

    /// Setpoints sent so far.
    pub fn sent(&self) -> u64 {
        self.shared.lock().sent
    }

    /// Datagrams refused so far (not a feedback, or not from the controller).
    pub fn malformed(&self) -> u64 {
        self.shared.lock().malformed
    }

    /// Motions streamed so far.
    pub fn motions(&self) -> u64 {
        self.shared.lock().motions
    }

    /// Moves the axes to `goal_deg`; returns where they are when done. A goal outside the
    /// joint ranges is refused before any setpoint of it leaves.
    pub fn move_joints(&mut self, goal_deg: JointsDeg) -> Result<JointsDeg, BackendFault> {
        temper_kinematics::irb140::check_limits(&goal_deg.map(f64::to_radians))
            .map_err(BackendFault::JointRange)?;
        let start = Instant::now();
        let mut l = self.shared.lock();
        l.motions += 1;
        l.outcome = None;
        l.mode = Mode::Moving(Box::new(Follower::new(goal_deg, &self.cfg)), start);
        loop {
            if let Some(o) = l.outcome.take() {
                return o;
            }
            if (self.watch)() {
                hold_where_they_are(&mut l);
                return Err(BackendFault::Shutdown);
            }
            if start.elapsed() > self.reply_timeout {
                hold_where_they_are(&mut l);
                return Err(BackendFault::NoReply {
                    waited: self.reply_timeout,
                });
            }
            l = self
                .shared
                .changed
                .wait_timeout(l, Duration::from_millis(20))
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
    }
}

/// Ends a motion: the next feedback is answered with the axes' own position.
fn hold_where_they_are(l: &mut Link) {
    if matches!(l.mode, Mode::Moving(..)) {
        l.mode = Mode::Idle(l.last.map(|f| f.joints_deg));
    }
}

impl ArmBackend for EgmArm<'_> {
    fn move_to(&mut self, goal: &ToolGoal) -> Result<[f32; 3], BackendFault> {
        let q = self.move_joints(goal.joints_deg)?;
        Ok(tool_position(&q, self.tcp_m))
    }
}

impl Drop for EgmArm<'_> {
    fn drop(&mut self) {
        // A motion under way: one setpoint holding the axes goes out before the stream stops.
        let moving = {
            let mut l = self.shared.lock();
            let moving = matches!(l.mode, Mode::Moving(..));
            hold_where_they_are(&mut l);
            moving.then_some(l.sent)
        };
        if let Some(sent) = moving {
            let start = Instant::now();
            let limit = Duration::from_secs_f64(self.cfg.cycle_s.get() * 3.0);
            while self.shared.lock().sent == sent && start.elapsed() < limit {
                std::thread::sleep(Duration::from_millis(1));
            }
        }
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The stream's thread: reads the controller's datagrams and answers each feedback.
fn serve(socket: UdpSocket, peer: Peer, cfg: &StreamConfig, shared: &Shared) {
    let cycle = Duration::from_secs_f64(cfg.cycle_s.get());
    let silence = cycle * cfg.no_feedback_cycles;
    if let Err(e) = socket.set_read_timeout(Some(cycle)) {
        tracing::error!("EGM socket: {e}");
        return;
    }
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut last_valid = Instant::now();
    let mut seq = 0u32;
    let mut encoder = SetpointEncoder::default();
    let mut warned = 0;
    while !shared.stop.load(Ordering::Relaxed) {
        match socket.recv_from(&mut buf) {
            Ok((n, from)) => {
                let fb = if peer.accepts(from) {
                    decode_feedback(&buf[..n]).map_err(|e| e.to_string())
                } else {
                    Err(format!("not from the controller ({from})"))
                };
                match fb {
                    Ok(fb) => {
                        last_valid = Instant::now();
                        if let Some(q) = answer(shared, &fb) {
                            seq = seq.wrapping_add(1);
                            let sp = Setpoint {
                                seq,
                                time_ms: fb.time_ms,
                                joints_deg: q,
                            };
                            match socket.send_to(encoder.encode(&sp), from) {
                                Ok(_) => shared.lock().sent += 1,
                                Err(e) => tracing::warn!("EGM setpoint to {from}: {e}"),
                            }
                        }
                    }
                    Err(e) => {
                        shared.lock().malformed += 1;
                        if warned < 10 {
                            warned += 1;
                            tracing::warn!("EGM datagram from {from} refused: {e}");
                        }
                    }
                }
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::Interrupted
                        | std::io::ErrorKind::ConnectionRefused
                ) => {}
            Err(e) => {
                tracing::error!("EGM socket: {e}");
                end_motion(
                    shared,
                    Err(BackendFault::Link(format!("the EGM socket: {e}"))),
                );
                std::thread::sleep(cycle);
            }
        }
        let l = shared.lock();
        if let Mode::Moving(_, asked) = &l.mode {
            let quiet = last_valid.max(*asked).elapsed();
            if quiet >= silence {
                let fault = ControllerFault::NoFeedback {
                    cycles: cfg.no_feedback_cycles,
                    waited_ms: quiet.as_millis() as u64,
                };
                drop(l);
                end_motion(shared, Err(MotionFault::from(fault).into()));
            }
        } else {
            drop(l);
        }
    }
}

/// Ends the motion under way with `outcome`: at rest at its goal, or paused after a fault.
fn end_motion(shared: &Shared, outcome: Result<JointsDeg, BackendFault>) {
    let mut l = shared.lock();
    if let Mode::Moving(f, _) = &l.mode {
        l.mode = match outcome {
            Ok(_) => Mode::Idle(Some(f.goal())),
            Err(_) => Mode::Paused,
        };
        l.outcome = Some(outcome);
        shared.changed.notify_all();
    }
}

/// The setpoint answering `fb`, if any.
fn answer(shared: &Shared, fb: &Feedback) -> Option<JointsDeg> {
    let mut l = shared.lock();
    let first = l.last.is_none();
    l.last = Some(*fb);
    if first {
        shared.changed.notify_all();
    }
    let next = match &mut l.mode {
        Mode::Idle(hold) => return Some(*hold.get_or_insert(fb.joints_deg)),
        Mode::Paused => return None,
        Mode::Moving(f, _) => f.on_feedback(fb),
    };
    drop(l);
    match next {
        Ok(Next::Send(q)) => Some(q),
        Ok(Next::Stale | Next::Wait) => None,
        Ok(Next::Done(q)) => {
            end_motion(shared, Ok(q));
            // The goal, held.
            match shared.lock().mode {
                Mode::Idle(hold) => hold,
                _ => None,
            }
        }
        Err(e) => {
            end_motion(shared, Err(e.into()));
            None
        }
    }
}

#[cfg(test)]
mod tests;
