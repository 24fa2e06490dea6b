//! The simulated smart camera: a real UDP socket answering like S1's camera (science §4.4).

use std::io;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use temper_protocol::Seconds;
use temper_protocol::smart_camera::{MAX_DATAGRAM, Reading, TRIGGER, format};
use temper_sim_world::coin::World;

/// When the smart camera sends a reading.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SmartCameraMode {
    /// One reading in reply to each trigger datagram.
    #[default]
    OnRequest,
    /// A reading every `cycle_s` to `send_to` (the paper's 2 s state machine).
    Cycle,
}

/// The simulated UDP smart camera (science §4.4).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SmartCameraConfig {
    /// The address to bind, e.g. `127.0.0.1:0` (port 0: any free port).
    pub bind: String,
    /// On request or cyclic.
    pub mode: SmartCameraMode,
    /// Period of the cyclic mode.
    pub cycle_s: Seconds,
    /// Destination of the cyclic mode.
    pub send_to: Option<String>,
}

impl Default for SmartCameraConfig {
    fn default() -> Self {
        Self {
            bind: "127.0.0.1:0".into(),
            mode: SmartCameraMode::OnRequest,
            cycle_s: Seconds::lit(2.0),
            send_to: None,
        }
    }
}

/// How long one receive waits, so the thread notices a stop request promptly.
const POLL: Duration = Duration::from_millis(50);

/// Why the smart camera could not start.
#[derive(Debug, thiserror::Error)]
pub enum SmartCameraError {
    /// The bind address was refused.
    #[error("smart camera cannot bind `{addr}`: {source}")]
    Bind {
        /// The configured address.
        addr: String,
        /// The OS error.
        source: io::Error,
    },
    /// The cyclic destination does not resolve.
    #[error("smart camera destination `{0}` is not an address")]
    Destination(String),
    /// The socket or thread could not be set up.
    #[error("smart camera setup: {0}")]
    Setup(#[from] io::Error),
}

/// A running smart camera thread; stopped and joined on [`SmartCamera::stop`] or drop.
pub struct SmartCamera {
    addr: SocketAddr,
    ignored: Arc<AtomicU64>,
    sent: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// The trigger, tolerant of a missing newline or a CRLF ending.
fn is_trigger(datagram: &[u8]) -> bool {
    fn line(d: &[u8]) -> &[u8] {
        let d = d.strip_suffix(b"\n").unwrap_or(d);
        d.strip_suffix(b"\r").unwrap_or(d)
    }
    line(datagram) == line(TRIGGER)
}

fn read(world: &Mutex<World>) -> Reading {
    // A panic elsewhere cannot leave the world half-updated (its methods do not panic), so a
    // poisoned lock still holds a consistent world.
    match world.lock() {
        Ok(w) => w.camera_reading(),
        Err(poisoned) => poisoned.into_inner().camera_reading(),
    }
}

impl SmartCamera {
    /// Binds `cfg.bind` and starts the camera thread over `world`.
    pub fn spawn(
        cfg: &SmartCameraConfig,
        world: Arc<Mutex<World>>,
    ) -> Result<Self, SmartCameraError> {
        let socket =
            UdpSocket::bind(cfg.bind.as_str()).map_err(|source| SmartCameraError::Bind {
                addr: cfg.bind.clone(),
                source,
            })?;
        socket.set_read_timeout(Some(POLL))?;
        let addr = socket.local_addr()?;
        let cycle = match cfg.mode {
            SmartCameraMode::OnRequest => None,
            SmartCameraMode::Cycle => {
                let to = cfg.send_to.as_deref().unwrap_or_default();
                let dest = to
                    .to_socket_addrs()
                    .ok()
                    .and_then(|mut a| a.next())
                    .ok_or_else(|| SmartCameraError::Destination(to.to_string()))?;
                Some((dest, cfg.cycle_s.duration()))
            }
        };
        let ignored = Arc::new(AtomicU64::new(0));
        let sent = Arc::new(AtomicU64::new(0));
        let stop = Arc::new(AtomicBool::new(false));
        let worker = Worker {
            socket,
            world,
            cycle,
            ignored: Arc::clone(&ignored),
            sent: Arc::clone(&sent),
            stop: Arc::clone(&stop),
        };
        let thread = std::thread::Builder::new()
            .name("smart-camera".into())
            .spawn(move || worker.run())?;
        Ok(Self {
            addr,
            ignored,
            sent,
            stop,
            thread: Some(thread),
        })
    }

    /// The bound address (the port is the OS's choice when the configured port was 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Datagrams received that were not a trigger (or any, in cycle mode).
    pub fn ignored_datagrams(&self) -> u64 {
        self.ignored.load(Ordering::Relaxed)
    }

    /// Readings sent so far.
    pub fn readings_sent(&self) -> u64 {
        self.sent.load(Ordering::Relaxed)
    }

    /// Stops the thread and waits for it.
    pub fn stop(mut self) {
        self.halt();
    }

    fn halt(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take()
            && t.join().is_err()
        {
            tracing::error!("smart camera thread panicked");
        }
    }
}

impl Drop for SmartCamera {
    fn drop(&mut self) {
        self.halt();
    }
}

struct Worker {
    socket: UdpSocket,
    world: Arc<Mutex<World>>,
    cycle: Option<(SocketAddr, Duration)>,
    ignored: Arc<AtomicU64>,
    sent: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
}

impl Worker {
    fn run(self) {
        let mut buf = [0u8; MAX_DATAGRAM + 1];
        // Absolute deadlines keep the cycle's phase (STYLE: copper-rs LoopRateLimiter).
        let mut next = Instant::now();
        while !self.stop.load(Ordering::Relaxed) {
            if let Some((dest, period)) = self.cycle {
                let now = Instant::now();
                if now >= next {
                    self.send(dest);
                    next += period;
                    if next <= now {
                        next = now + period; // fell behind by a whole cycle: skip, don't burst
                    }
                }
                let wait = next
                    .saturating_duration_since(Instant::now())
                    .clamp(Duration::from_millis(1), POLL);
                if let Err(e) = self.socket.set_read_timeout(Some(wait)) {
                    tracing::warn!("smart camera: cannot set the receive timeout: {e}");
                }
            }
            match self.socket.recv_from(&mut buf) {
                Ok((n, from)) => self.on_datagram(&buf[..n], from),
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) => {}
                Err(e) => {
                    tracing::warn!("smart camera: receive failed: {e}");
                    std::thread::sleep(POLL);
                }
            }
        }
    }

    fn on_datagram(&self, datagram: &[u8], from: SocketAddr) {
        if self.cycle.is_none() && is_trigger(datagram) {
            self.send(from);
            return;
        }
        let n = self.ignored.fetch_add(1, Ordering::Relaxed) + 1;
        tracing::debug!(%from, len = datagram.len(), ignored = n, "smart camera ignored a datagram");
    }

    fn send(&self, to: SocketAddr) {
        let reading = read(&self.world);
        match self.socket.send_to(format(&reading).as_bytes(), to) {
            Ok(_) => {
                self.sent.fetch_add(1, Ordering::Relaxed);
                tracing::debug!(%to, ?reading, "smart camera reading sent");
            }
            Err(e) => tracing::warn!("smart camera: sending to {to} failed: {e}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Config;

    fn ask(client: &UdpSocket, cam: SocketAddr) -> Reading {
        client.send_to(TRIGGER, cam).expect("send trigger");
        let mut buf = [0u8; 256];
        let (n, _) = client.recv_from(&mut buf).expect("a reply");
        temper_protocol::smart_camera::parse(&buf[..n]).expect("a valid datagram")
    }

    #[test]
    fn answers_triggers_over_loopback_and_ignores_other_datagrams() {
        let cfg = Config::default();
        let world = Arc::new(Mutex::new(World::new(&cfg.world())));
        let cam = SmartCamera::spawn(&cfg.smart_camera, Arc::clone(&world)).expect("spawn");
        let client = UdpSocket::bind("127.0.0.1:0").expect("client socket");
        client
            .set_read_timeout(Some(Duration::from_secs(5)))
            .expect("timeout");

        let coin = *world.lock().expect("lock").coin();
        match ask(&client, cam.local_addr()) {
            Reading::Coin {
                x_mm, diameter_mm, ..
            } => {
                assert!((f64::from(x_mm) - coin.x_mm).abs() < 0.06);
                assert!((f64::from(diameter_mm) - coin.diameter_mm).abs() < 0.06);
            }
            Reading::NoCoin => panic!("the coin is on the table"),
        }
        client
            .send_to(b"hello", cam.local_addr())
            .expect("send junk");
        // Hide the coin under the tool: the camera sees nothing.
        {
            let mut w = world.lock().expect("lock");
            let o = cfg.arm.camera_origin_m;
            let over = [o[0] + coin.x_mm / 1000.0, o[1] + coin.y_mm / 1000.0, 0.1];
            w.move_tool(over).expect("finite target");
        }
        assert_eq!(ask(&client, cam.local_addr()), Reading::NoCoin);
        assert_eq!(cam.ignored_datagrams(), 1);
        // The camera thread counts a reading after sending it: the reply can arrive first.
        let deadline = std::time::Instant::now() + Duration::from_secs(5);
        while cam.readings_sent() < 2 && std::time::Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(1));
        }
        assert_eq!(cam.readings_sent(), 2);
        cam.stop();
    }

    #[test]
    fn cycle_mode_sends_to_its_destination() {
        let sink = UdpSocket::bind("127.0.0.1:0").expect("sink");
        sink.set_read_timeout(Some(Duration::from_secs(5)))
            .expect("timeout");
        let mut cfg = Config::default();
        cfg.smart_camera.mode = SmartCameraMode::Cycle;
        cfg.smart_camera.cycle_s = Seconds::lit(0.05);
        cfg.smart_camera.send_to = Some(sink.local_addr().expect("addr").to_string());
        let world = Arc::new(Mutex::new(World::new(&cfg.world())));
        let cam = SmartCamera::spawn(&cfg.smart_camera, world).expect("spawn");
        let mut buf = [0u8; 256];
        for _ in 0..2 {
            let (n, from) = sink.recv_from(&mut buf).expect("a cyclic reading");
            assert_eq!(from, cam.local_addr());
            assert!(temper_protocol::smart_camera::parse(&buf[..n]).is_ok());
        }
        assert!(is_trigger(b"READ\r\n") && is_trigger(TRIGGER) && !is_trigger(b"READY"));
    }

    #[test]
    fn binding_a_taken_port_is_an_error_naming_the_address() {
        let taken = UdpSocket::bind("127.0.0.1:0").expect("socket");
        let mut cfg = Config::default();
        cfg.smart_camera.bind = taken.local_addr().expect("addr").to_string();
        let world = Arc::new(Mutex::new(World::new(&cfg.world())));
        let err = SmartCamera::spawn(&cfg.smart_camera, world)
            .err()
            .expect("bind fails");
        assert!(err.to_string().contains(&cfg.smart_camera.bind));
    }
}
