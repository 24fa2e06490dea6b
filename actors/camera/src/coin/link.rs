//! The UDP link to one smart camera: the bound socket, its receiver thread, and one read.

use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use temper_protocol::smart_camera::{Reading, TRIGGER};

use super::config::{Mode, UdpSettings};
use super::receiver::{Shared, receive_loop};

/// Longest a read blocks at a time before it calls its keep-alive (heartbeat, shutdown check).
const WAIT_SLICE: Duration = Duration::from_millis(100);

/// The UDP link could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The socket would not bind.
    #[error("cannot bind the smart-camera socket to {addr}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// The OS error.
        source: std::io::Error,
    },
    /// Socket setup after binding failed.
    #[error("smart-camera socket setup failed: {0}")]
    Setup(#[from] std::io::Error),
}

/// Why a read got no reading.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NoAnswer {
    /// Nothing valid arrived in time after the trigger (on-request mode).
    #[error("no valid smart-camera datagram within {waited:?} of the trigger to {trigger}")]
    TriggerTimeout {
        /// The answer timeout.
        waited: Duration,
        /// Where the trigger went.
        trigger: SocketAddr,
    },
    /// Nothing valid arrived in time after the request (passive mode).
    #[error("no valid smart-camera datagram within {waited:?} of the request (passive mode)")]
    CycleTimeout {
        /// The answer timeout.
        waited: Duration,
    },
    /// The trigger could not be sent.
    #[error("cannot send the trigger to {trigger}: {detail}")]
    TriggerFailed {
        /// Where it should have gone.
        trigger: SocketAddr,
        /// The OS error.
        detail: String,
    },
    /// The actor is shutting down.
    #[error("the camera is shutting down")]
    Shutdown,
}

/// A bound smart-camera socket with its receiver thread; dropping it stops the thread.
#[derive(Debug)]
pub struct SmartCameraLink {
    socket: Arc<UdpSocket>,
    local: SocketAddr,
    mode: Mode,
    answer_timeout: Duration,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

impl SmartCameraLink {
    /// Binds the socket and starts the receiver thread.
    pub fn open(settings: &UdpSettings) -> Result<Self, LinkError> {
        let socket = UdpSocket::bind(settings.bind).map_err(|source| LinkError::Bind {
            addr: settings.bind,
            source,
        })?;
        // The receiver thread wakes this often to notice the stop flag.
        socket.set_read_timeout(Some(WAIT_SLICE))?;
        let local = socket.local_addr()?;
        let socket = Arc::new(socket);
        let shared = Arc::new(Shared::default());
        let thread = {
            let (socket, shared, allow) = (
                Arc::clone(&socket),
                Arc::clone(&shared),
                settings.allow.clone(),
            );
            std::thread::Builder::new()
                .name("smart-camera-rx".into())
                .spawn(move || receive_loop(&socket, &allow, &shared))?
        };
        Ok(Self {
            socket,
            local,
            mode: settings.mode,
            answer_timeout: settings.answer_timeout,
            shared,
            thread: Some(thread),
        })
    }

    /// The address the socket is bound to (the actual port when 0 was asked for).
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// Passive or on request.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Rejected datagrams (malformed or from a foreign source) since the link opened.
    pub fn malformed(&self) -> u64 {
        self.shared.malformed.load(Ordering::Relaxed)
    }

    /// One reading: on request, sends the trigger and waits for a valid reading that arrived
    /// after it; passive, waits for the second valid reading (a fresh one). Waits at most the answer timeout,
    /// in slices; `keep_alive` runs between slices and returns `false` to give up (shutdown).
    pub fn read(&self, mut keep_alive: impl FnMut() -> bool) -> Result<Reading, NoAnswer> {
        // Taken before the trigger goes out, so even an instant answer counts. A pushing
        // camera's first datagram after the request may show the scene from just before it
        // (taken, then in flight): the second one was surely taken after the request.
        let after = self.shared.board.seq() + u64::from(self.mode == Mode::Passive);
        let timeout = self.answer_timeout;
        self.send_trigger()?;
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(match self.mode {
                    Mode::OnRequest { trigger } => NoAnswer::TriggerTimeout {
                        waited: timeout,
                        trigger,
                    },
                    Mode::Passive => NoAnswer::CycleTimeout { waited: timeout },
                });
            }
            if let Some(a) = self.shared.board.wait_newer(after, left.min(WAIT_SLICE)) {
                return Ok(a.reading);
            }
            if !keep_alive() {
                return Err(NoAnswer::Shutdown);
            }
            // UDP may lose the trigger or the answer (a flood that fills the socket buffer
            // does): ask again every slice until the deadline.
            self.send_trigger()?;
        }
    }

    /// Sends the trigger in on-request mode; nothing in passive mode.
    fn send_trigger(&self) -> Result<(), NoAnswer> {
        if let Mode::OnRequest { trigger } = self.mode {
            self.socket
                .send_to(TRIGGER, trigger)
                .map_err(|e| NoAnswer::TriggerFailed {
                    trigger,
                    detail: e.to_string(),
                })?;
        }
        Ok(())
    }
}

impl Drop for SmartCameraLink {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            // The thread sees the flag within one read timeout; a panic there is already logged.
            let _ = t.join();
        }
    }
}
