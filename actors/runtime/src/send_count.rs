//! A publisher's count of its sends: stamped into every header it sends ([`Header::sent`]),
//! and said once when the publisher closes, so a recording can be checked against what was
//! really sent.
//!
//! [`Header::sent`]: temper_protocol::Header::sent

use std::sync::atomic::{AtomicU64, Ordering};

/// The `tracing` target of the closing count (`RUST_LOG=temper::sent=info` shows it).
pub const TARGET: &str = "temper::sent";

/// Counts one publisher's sends, from 1.
#[derive(Debug, Default)]
pub struct SendCount {
    service: String,
    sent: AtomicU64,
}

impl SendCount {
    /// A count for the publisher on `service`.
    pub fn new(service: &str) -> Self {
        Self {
            service: service.into(),
            sent: AtomicU64::new(0),
        }
    }

    /// The number of the next send (1 for the first).
    pub fn next(&self) -> u64 {
        self.sent.fetch_add(1, Ordering::Relaxed) + 1
    }

    /// Sends so far.
    pub fn get(&self) -> u64 {
        self.sent.load(Ordering::Relaxed)
    }
}

impl Drop for SendCount {
    fn drop(&mut self) {
        tracing::info!(target: TARGET, service = %self.service, sent = self.get(), "publisher closed");
    }
}
