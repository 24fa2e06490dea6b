//! A streaming packet framer for either direction: bytes in, [`Frame`]s out. It never panics
//! on what it is fed, skips line noise, and resynchronises on the next header after a bad
//! packet, the way a servo's firmware does.

use crate::checksum::{checksum_v1, crc16};
use crate::packet::{Frame, HEADER_V1, HEADER_V2, MAX_LEN_V2, unstuff};
use crate::protocol::Protocol;

/// A framed packet that failed its integrity checks; the decoder has skipped its header.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// The checksum (1.0) or CRC (2.0) does not match the bytes.
    #[error("packet for id {id} fails its checksum")]
    Checksum {
        /// The id the packet claims.
        id: u8,
    },
    /// The length field is too small for a packet, or too large to be one.
    #[error("packet for id {id} has an impossible length field {len}")]
    Length {
        /// The id the packet claims.
        id: u8,
        /// The length field.
        len: usize,
    },
    /// A 2.0 payload with an `FF FF FD` that is not followed by its stuffed `FD`.
    #[error("packet for id {id} is not byte-stuffed")]
    Stuffing {
        /// The id the packet claims.
        id: u8,
    },
}

/// Frames packets of one protocol out of a byte stream.
#[derive(Debug, Clone)]
pub struct Decoder {
    protocol: Protocol,
    buf: Vec<u8>,
    noise: u64,
}

impl Decoder {
    /// A decoder for `protocol` with nothing buffered.
    pub fn new(protocol: Protocol) -> Self {
        Self {
            protocol,
            buf: Vec::with_capacity(64),
            noise: 0,
        }
    }

    /// Appends received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// Bytes held: a partial packet (or header) waiting for the rest.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    /// Bytes skipped so far because no header started there.
    pub fn noise_bytes(&self) -> u64 {
        self.noise
    }

    /// Gives up on the pending partial packet's header (after the line went quiet: its
    /// length field may have been noise), so the next call rescans the bytes after it.
    pub fn resync(&mut self) {
        if !self.buf.is_empty() {
            self.buf.remove(0);
            self.noise += 1;
        }
    }

    /// The next complete packet, an integrity error for a bad one, or `None` when more bytes
    /// are needed.
    pub fn next_frame(&mut self) -> Option<Result<Frame, FrameError>> {
        self.skip_to_header();
        let r = match self.protocol {
            Protocol::V1 => self.frame_v1(),
            Protocol::V2 => self.frame_v2(),
        };
        match r {
            Step::NeedMore => None,
            Step::Done(r) => Some(r),
        }
    }

    /// Drops everything before the first (possibly partial) header.
    fn skip_to_header(&mut self) {
        let header: &[u8] = match self.protocol {
            Protocol::V1 => &HEADER_V1,
            Protocol::V2 => &HEADER_V2,
        };
        let mut start = self.buf.len();
        for i in 0..self.buf.len() {
            let rest = &self.buf[i..];
            let n = rest.len().min(header.len());
            if rest[..n] != header[..n] {
                continue;
            }
            // 1.0: an id is never 0xFF, so `FF FF FF` starts its header one byte later.
            if self.protocol == Protocol::V1 && rest.get(2) == Some(&0xFF) {
                continue;
            }
            start = i;
            break;
        }
        if start > 0 {
            self.noise += start as u64;
            self.buf.drain(..start);
        }
    }

    fn reject(&mut self, header_len: usize, e: FrameError) -> Step {
        self.buf.drain(..header_len.min(self.buf.len()));
        Step::Done(Err(e))
    }

    fn frame_v1(&mut self) -> Step {
        let (Some(&id), Some(&len)) = (self.buf.get(2), self.buf.get(3)) else {
            return Step::NeedMore;
        };
        let len = usize::from(len);
        if len < 2 {
            return self.reject(2, FrameError::Length { id, len });
        }
        let total = 4 + len;
        let Some(packet) = self.buf.get(..total) else {
            return Step::NeedMore;
        };
        let (body, chk) = packet.split_at(total - 1);
        if chk.first() != Some(&checksum_v1(&body[2..])) {
            return self.reject(2, FrameError::Checksum { id });
        }
        let frame = Frame {
            protocol: Protocol::V1,
            id,
            code: body[4],
            params: body[5..].to_vec(),
        };
        self.buf.drain(..total);
        Step::Done(Ok(frame))
    }

    fn frame_v2(&mut self) -> Step {
        let Some(head) = self.buf.get(..7) else {
            return Step::NeedMore;
        };
        let id = head[4];
        let len = usize::from(u16::from_le_bytes([head[5], head[6]]));
        if !(3..=MAX_LEN_V2).contains(&len) {
            return self.reject(4, FrameError::Length { id, len });
        }
        let total = 7 + len;
        let Some(packet) = self.buf.get(..total) else {
            return Step::NeedMore;
        };
        let (body, crc) = packet.split_at(total - 2);
        if u16::from_le_bytes([crc[0], crc[1]]) != crc16(body) {
            return self.reject(4, FrameError::Checksum { id });
        }
        let Some(payload) = unstuff(&body[7..]) else {
            return self.reject(4, FrameError::Stuffing { id });
        };
        let Some((&code, params)) = payload.split_first() else {
            return self.reject(4, FrameError::Length { id, len });
        };
        let frame = Frame {
            protocol: Protocol::V2,
            id,
            code,
            params: params.to_vec(),
        };
        self.buf.drain(..total);
        Step::Done(Ok(frame))
    }
}

enum Step {
    NeedMore,
    Done(Result<Frame, FrameError>),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::packet::encode;

    fn all(d: &mut Decoder) -> Vec<Result<Frame, FrameError>> {
        std::iter::from_fn(|| d.next_frame()).collect()
    }

    #[test]
    fn frames_split_anywhere_and_noise_is_skipped() {
        for p in [Protocol::V1, Protocol::V2] {
            let a = encode(p, 1, 0x03, &[30, 0xFF, 0xFF, 0xFD, 0x07]).unwrap_or_default();
            let b = encode(p, 2, 0x01, &[]).unwrap_or_default();
            let mut stream = vec![0x00, 0xFF, 0x13];
            stream.extend(&a);
            stream.extend([0xFF, 0xFF, 0xFF]);
            stream.extend(&b);
            for split in 0..stream.len() {
                let mut d = Decoder::new(p);
                d.push(&stream[..split]);
                let mut got = all(&mut d);
                d.push(&stream[split..]);
                got.extend(all(&mut d));
                let ids: Vec<u8> = got.iter().flatten().map(|f| f.id).collect();
                assert_eq!(ids, vec![1, 2], "{p:?} split at {split}: {got:?}");
                assert_eq!(got.len(), 2, "{p:?}: {got:?}");
                let first = got[0].as_ref().map(|f| f.params.clone());
                assert_eq!(first, Ok(vec![30, 0xFF, 0xFF, 0xFD, 0x07]));
            }
        }
    }

    #[test]
    fn a_bad_checksum_is_reported_and_the_next_packet_still_read() {
        for p in [Protocol::V1, Protocol::V2] {
            let mut bad = encode(p, 4, 0x02, &[36, 2]).unwrap_or_default();
            if let Some(last) = bad.last_mut() {
                *last ^= 0x5A;
            }
            let good = encode(p, 5, 0x01, &[]).unwrap_or_default();
            let mut d = Decoder::new(p);
            d.push(&bad);
            d.push(&good);
            let got = all(&mut d);
            assert_eq!(got.first(), Some(&Err(FrameError::Checksum { id: 4 })));
            assert_eq!(
                got.last().and_then(|r| r.as_ref().ok()).map(|f| f.id),
                Some(5)
            );
        }
    }

    #[test]
    fn a_stale_partial_header_gives_way_to_resync() {
        // A noise header claiming 200 bytes swallows the real packet until the line goes quiet.
        let mut d = Decoder::new(Protocol::V1);
        d.push(&[0xFF, 0xFF, 0x09, 200]);
        d.push(&encode(Protocol::V1, 3, 0x01, &[]).unwrap_or_default());
        assert!(d.next_frame().is_none());
        let mut got = None;
        while d.pending() > 0 && got.is_none() {
            d.resync();
            got = d.next_frame();
        }
        assert_eq!(got.and_then(Result::ok).map(|f| f.id), Some(3));
    }
}
