//! The socket baselines' wire format, as a lab would write it: a bincode header (serde API,
//! the workspace's bincode 2) followed by the raw payload bytes, written straight into the
//! send buffer; on a stream, a little-endian `u32` length prefix before each frame.

use serde::{Deserialize, Serialize};

use crate::BenchError;
use crate::payload::fill;

/// The header of every frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct WireHeader {
    /// The request's sequence number (a reply echoes it).
    pub seq: u64,
    /// In a reply: the checksum of the request's payload as the peer read it.
    pub checksum: u64,
    /// The last frame: the peer stops.
    pub stop: bool,
    /// Payload bytes after the header.
    pub len: u64,
}

/// Bytes of the stream length prefix.
pub const LEN_PREFIX: usize = 4;
/// Room for an encoded header (three varint `u64`s of at most 9 bytes, and a bool).
pub const MAX_HEADER: usize = 32;

fn config() -> bincode::config::Configuration {
    bincode::config::standard()
}

/// A send or receive buffer large enough for a frame of `payload` bytes.
pub fn frame_buffer(payload: usize) -> Vec<u8> {
    vec![0; LEN_PREFIX + MAX_HEADER + payload]
}

/// Encodes `header` and `header.len` payload bytes filled with the pattern of `header.seq`
/// into `buf` (after a length prefix when `prefixed`). Returns the bytes to send.
pub fn encode_frame(
    buf: &mut [u8],
    header: &WireHeader,
    prefixed: bool,
) -> Result<usize, BenchError> {
    let start = if prefixed { LEN_PREFIX } else { 0 };
    let len = usize::try_from(header.len)
        .map_err(|_| BenchError::Codec(format!("payload of {} B", header.len)))?;
    let room = buf.len();
    let body = buf
        .get_mut(start..)
        .ok_or_else(|| BenchError::Codec(format!("buffer of {room} B")))?;
    let h = bincode::serde::encode_into_slice(header, body, config())
        .map_err(|e| BenchError::Codec(e.to_string()))?;
    let payload = body.get_mut(h..h + len).ok_or_else(|| {
        BenchError::Codec(format!("a {len} B payload does not fit a {room} B buffer"))
    })?;
    fill(payload, header.seq);
    let end = start + h + len;
    if prefixed {
        let body_len = u32::try_from(end - LEN_PREFIX)
            .map_err(|_| BenchError::Codec(format!("frame of {} B", end - LEN_PREFIX)))?;
        buf[..LEN_PREFIX].copy_from_slice(&body_len.to_le_bytes());
    }
    Ok(end)
}

/// The body length a stream prefix announces.
pub fn body_len(prefix: [u8; LEN_PREFIX]) -> usize {
    u32::from_le_bytes(prefix) as usize
}

/// Decodes a frame body into its header and payload; a payload of another length than the
/// header says is an error.
pub fn decode_body(body: &[u8]) -> Result<(WireHeader, &[u8]), BenchError> {
    let (header, used): (WireHeader, usize) = bincode::serde::decode_from_slice(body, config())
        .map_err(|e| BenchError::Codec(e.to_string()))?;
    let payload = body.get(used..).unwrap_or_default();
    if payload.len() as u64 != header.len {
        return Err(BenchError::Codec(format!(
            "header says {} payload bytes, the frame has {}",
            header.len,
            payload.len()
        )));
    }
    Ok((header, payload))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::payload::{checksum, expected_checksum};

    fn header(len: u64) -> WireHeader {
        WireHeader {
            seq: 77,
            checksum: 12345,
            stop: false,
            len,
        }
    }

    #[test]
    fn a_prefixed_frame_decodes_to_its_header_and_payload() {
        let mut buf = frame_buffer(1000);
        let n = encode_frame(&mut buf, &header(1000), true).unwrap();
        let prefix = [buf[0], buf[1], buf[2], buf[3]];
        assert_eq!(body_len(prefix), n - LEN_PREFIX);
        let (h, payload) = decode_body(&buf[LEN_PREFIX..n]).unwrap();
        assert_eq!(h, header(1000));
        assert_eq!(checksum(payload), expected_checksum(1000, 77));
    }

    #[test]
    fn a_datagram_frame_has_no_prefix() {
        let mut buf = frame_buffer(64);
        let n = encode_frame(&mut buf, &header(64), false).unwrap();
        assert_eq!(decode_body(&buf[..n]).unwrap().0, header(64));
    }

    #[test]
    fn a_truncated_frame_or_a_small_buffer_is_an_error() {
        let mut buf = frame_buffer(100);
        let n = encode_frame(&mut buf, &header(100), false).unwrap();
        let e = decode_body(&buf[..n - 1]).unwrap_err().to_string();
        assert!(e.contains("payload bytes"), "{e}");
        assert!(decode_body(&[0xff]).is_err());
        let mut small = frame_buffer(10);
        assert!(encode_frame(&mut small, &header(100), true).is_err());
    }
}
