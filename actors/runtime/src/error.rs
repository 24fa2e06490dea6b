//! The runtime's error type.

use std::time::Duration;

use temper_protocol::codec::CodecError;

/// What can go wrong in the actor harness.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    /// An iceoryx2 call failed.
    #[error("iceoryx2: {what}: {detail}")]
    Ipc {
        /// What we were doing.
        what: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// The peer serving this service was built from another protocol version.
    #[error(
        "protocol version mismatch on `{service}`: the peer speaks temper protocol {theirs}, this build speaks protocol {ours}; rebuild both from the same sources"
    )]
    ProtocolMismatch {
        /// The service path (without the version).
        service: String,
        /// Our version.
        ours: u32,
        /// The peer's version.
        theirs: u32,
    },
    /// Nobody serves a service we need.
    #[error(
        "no peer serves `{service}` after waiting {waited:?}: is its actor running in this domain?"
    )]
    PeerMissing {
        /// The service name.
        service: String,
        /// How long we waited.
        waited: Duration,
    },
    /// A peer did not answer in time.
    #[error("no reply on `{service}` to request {seq} within {waited:?}")]
    NoReply {
        /// The service name.
        service: String,
        /// The request's sequence number.
        seq: u64,
        /// How long we waited.
        waited: Duration,
    },
    /// SIGINT or SIGTERM arrived (or the parent died) while waiting.
    #[error("shutdown requested")]
    Shutdown,
    /// A control message could not be encoded or decoded.
    #[error(transparent)]
    Codec(#[from] CodecError),
    /// A control message is larger than its topic allows.
    #[error("control message of {len} bytes exceeds the {max}-byte limit of `{service}`")]
    TooLarge {
        /// The service name.
        service: String,
        /// Encoded length.
        len: usize,
        /// The topic's limit.
        max: usize,
    },
    /// The actor's configuration is invalid.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// A field of the actor's `--config` JSON is wrong (out of its bounds, of another type,
    /// unknown).
    #[error("invalid configuration: `{field}`: {problem}")]
    ConfigField {
        /// The field's path in the JSON (`a.b[2].c`).
        field: String,
        /// What is wrong with it (told in this error's message, so it is no `source` too).
        problem: serde_json::Error,
    },
}

impl RuntimeError {
    /// Wraps an iceoryx2 error with what we were doing.
    pub fn ipc(what: impl Into<String>, detail: impl core::fmt::Debug) -> Self {
        Self::Ipc {
            what: what.into(),
            detail: format!("{detail:?}"),
        }
    }
}
