//! The harness's error type.

use std::time::Duration;

/// What can go wrong while measuring a path.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// An iceoryx2 call failed.
    #[error("iceoryx2: {what}: {detail}")]
    Ipc {
        /// What we were doing.
        what: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// A socket, pipe or file operation failed.
    #[error("{what}: {source}")]
    Io {
        /// What we were doing.
        what: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The peer process could not be started, did not get ready, or died.
    #[error("peer process: {0}")]
    Peer(String),
    /// A reply does not match its request: the payload was not carried or not read intact.
    #[error("{path}: reply to request {seq}: {detail}")]
    Corrupt {
        /// The path's name.
        path: String,
        /// The request's sequence number.
        seq: u64,
        /// What did not match.
        detail: String,
    },
    /// No reply (or no request, on the peer side) came in time.
    #[error("{path}: nothing received for request {seq} within {waited:?}")]
    Timeout {
        /// The path's name.
        path: String,
        /// The request's sequence number (0 on the peer side).
        seq: u64,
        /// How long we waited.
        waited: Duration,
    },
    /// An option, environment variable or peer role could not be parsed.
    #[error("bad option: {0}")]
    Option(String),
    /// A wire frame could not be encoded or decoded.
    #[error("codec: {0}")]
    Codec(String),
    /// The histogram refused its bounds.
    #[error("histogram: {0}")]
    Histogram(String),
    /// The plot could not be drawn.
    #[error("plot: {0}")]
    Plot(String),
    /// The runtime (domains and their cleanup) failed.
    #[error(transparent)]
    Runtime(#[from] temper_runtime::RuntimeError),
}

impl BenchError {
    /// An iceoryx2 error with what we were doing.
    pub fn ipc(what: impl Into<String>, e: impl core::fmt::Debug) -> Self {
        Self::Ipc {
            what: what.into(),
            detail: format!("{e:?}"),
        }
    }

    /// An I/O error with what we were doing.
    pub fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> Self {
        let what = what.into();
        move |source| Self::Io { what, source }
    }
}
