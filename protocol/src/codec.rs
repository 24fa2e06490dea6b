//! The one encode/decode pair of the control plane.
//!
//! bincode 2.0.1 (pinned: 3.0.0 on crates.io is an empty tombstone, and RUSTSEC-2025-0141 marks
//! the crate unmaintained) with its standard configuration. Everything goes through these two
//! functions, so swapping the format (postcard is already in the graph through iceoryx2) is a
//! one-file change. `decode` rejects trailing bytes: a message that does not end where its type
//! ends is corrupt or from another build, never silently accepted.

use serde::{Serialize, de::DeserializeOwned};

/// A control-plane message that could not be encoded or decoded.
#[derive(Debug, thiserror::Error)]
pub enum CodecError {
    /// The encoder failed (a type serde cannot express in bincode).
    #[error("cannot encode message: {0}")]
    Encode(String),
    /// The bytes are not a valid message of the expected type.
    #[error("cannot decode message: {0}")]
    Decode(String),
    /// The message decoded but bytes were left over.
    #[error("message has {trailing} trailing bytes after a valid {len}-byte message")]
    TrailingBytes {
        /// Bytes consumed by the message.
        len: usize,
        /// Bytes left over.
        trailing: usize,
    },
}

fn config() -> bincode::config::Configuration {
    bincode::config::standard()
}

/// Encodes `message` into a new byte vector.
pub fn encode<T: Serialize>(message: &T) -> Result<Vec<u8>, CodecError> {
    bincode::serde::encode_to_vec(message, config()).map_err(|e| CodecError::Encode(e.to_string()))
}

/// Decodes exactly one `T` from `bytes`, rejecting trailing bytes.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, CodecError> {
    let (value, len) = bincode::serde::decode_from_slice(bytes, config())
        .map_err(|e| CodecError::Decode(e.to_string()))?;
    if len != bytes.len() {
        return Err(CodecError::TrailingBytes {
            len,
            trailing: bytes.len() - len,
        });
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{ActorKind, Heartbeat};

    #[test]
    fn round_trips_and_rejects_trailing_and_truncated_bytes() {
        let hb = Heartbeat {
            kind: ActorKind::Camera,
            rig: "rig0".into(),
            pid: 42,
            seq: 3,
        };
        let mut bytes = encode(&hb).unwrap();
        assert_eq!(decode::<Heartbeat>(&bytes).unwrap(), hb);
        bytes.push(0);
        assert!(matches!(
            decode::<Heartbeat>(&bytes),
            Err(CodecError::TrailingBytes { trailing: 1, .. })
        ));
        bytes.truncate(bytes.len() - 3);
        assert!(matches!(
            decode::<Heartbeat>(&bytes),
            Err(CodecError::Decode(_))
        ));
    }
}
