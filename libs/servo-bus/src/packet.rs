//! Packets on the wire: encoding instruction and status packets of both protocols, and the
//! Protocol 2.0 byte stuffing. Decoding a byte stream is [`crate::Decoder`]'s.

use crate::checksum::{checksum_v1, crc16};
use crate::protocol::{Protocol, STATUS_V2};

/// Protocol 2.0's header, which byte stuffing keeps out of every payload.
pub const HEADER_V2: [u8; 4] = [0xFF, 0xFF, 0xFD, 0x00];
/// Protocol 1.0's header.
pub const HEADER_V1: [u8; 2] = [0xFF, 0xFF];
/// The longest Protocol 2.0 packet length field we accept (instruction, stuffed params and
/// CRC): longer is line noise, not a servo (a control table is a few hundred bytes).
pub const MAX_LEN_V2: usize = 1024;

/// One packet as framed on the wire, either direction: for an instruction packet `code` is
/// the instruction; for a status packet it is the error byte (1.0) or 0x55 (2.0, whose error
/// byte is then `params[0]`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// The protocol it was framed in.
    pub protocol: Protocol,
    /// The servo id (or the broadcast id).
    pub id: u8,
    /// Instruction, or the status packet's error byte (1.0) / 0x55 (2.0).
    pub code: u8,
    /// Parameters, unstuffed.
    pub params: Vec<u8>,
}

/// A status packet: a servo's answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Status {
    /// The servo that answered.
    pub id: u8,
    /// Its error byte: a bit field on 1.0, alert bit + error number on 2.0.
    pub error: u8,
    /// The data it returned (a READ's bytes; empty otherwise).
    pub params: Vec<u8>,
}

/// A packet that cannot be encoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PacketError {
    /// More parameters than the length field can carry.
    #[error("{params} parameter bytes do not fit one {protocol:?} packet")]
    TooLong {
        /// The protocol.
        protocol: Protocol,
        /// How many parameter bytes were given.
        params: usize,
    },
}

/// A frame that is no status packet.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NotAStatus {
    /// A 2.0 frame with an instruction where the status instruction (0x55) belongs.
    #[error("instruction {0:#04x} where a status packet (0x55) was expected")]
    Instruction(u8),
    /// A 2.0 status frame with no parameter, so no error byte.
    #[error("a 2.0 status packet without its error byte")]
    NoErrorByte,
}

/// Encodes an instruction packet (`code` = instruction) or, on 1.0, a status packet
/// (`code` = error byte).
pub fn encode(protocol: Protocol, id: u8, code: u8, params: &[u8]) -> Result<Vec<u8>, PacketError> {
    let too_long = PacketError::TooLong {
        protocol,
        params: params.len(),
    };
    match protocol {
        Protocol::V1 => {
            let len = u8::try_from(params.len() + 2).map_err(|_| too_long)?;
            let mut out = Vec::with_capacity(params.len() + 6);
            out.extend_from_slice(&HEADER_V1);
            out.extend_from_slice(&[id, len, code]);
            out.extend_from_slice(params);
            let chk = checksum_v1(&out[2..]);
            out.push(chk);
            Ok(out)
        }
        Protocol::V2 => {
            let mut payload = Vec::with_capacity(params.len() + 1);
            payload.push(code);
            payload.extend_from_slice(params);
            let stuffed = stuff(&payload);
            let len = stuffed.len() + 2;
            if len > MAX_LEN_V2 {
                return Err(too_long);
            }
            let len = u16::try_from(len).map_err(|_| too_long)?;
            let mut out = Vec::with_capacity(len as usize + 7);
            out.extend_from_slice(&HEADER_V2);
            out.push(id);
            out.extend_from_slice(&len.to_le_bytes());
            out.extend_from_slice(&stuffed);
            let crc = crc16(&out);
            out.extend_from_slice(&crc.to_le_bytes());
            Ok(out)
        }
    }
}

/// Encodes a status packet: the servo `id` answers with `error` and `params`.
pub fn encode_status(
    protocol: Protocol,
    id: u8,
    error: u8,
    params: &[u8],
) -> Result<Vec<u8>, PacketError> {
    match protocol {
        Protocol::V1 => encode(protocol, id, error, params),
        Protocol::V2 => {
            let mut p = Vec::with_capacity(params.len() + 1);
            p.push(error);
            p.extend_from_slice(params);
            encode(protocol, id, STATUS_V2, &p)
        }
    }
}

impl Frame {
    /// Reads this frame as a status packet, or says why it is none.
    pub fn status(&self) -> Result<Status, NotAStatus> {
        match self.protocol {
            Protocol::V1 => Ok(Status {
                id: self.id,
                error: self.code,
                params: self.params.clone(),
            }),
            Protocol::V2 if self.code != STATUS_V2 => Err(NotAStatus::Instruction(self.code)),
            Protocol::V2 => match self.params.split_first() {
                Some((error, params)) => Ok(Status {
                    id: self.id,
                    error: *error,
                    params: params.to_vec(),
                }),
                None => Err(NotAStatus::NoErrorByte),
            },
        }
    }
}

/// Protocol 2.0 byte stuffing: an `FD` after every `FF FF FD` of the payload, so the
/// header `FF FF FD 00` never appears inside a packet.
pub fn stuff(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(payload.len() + payload.len() / 3);
    for &b in payload {
        out.push(b);
        if out.ends_with(&[0xFF, 0xFF, 0xFD]) {
            out.push(0xFD);
        }
    }
    out
}

/// Undoes [`stuff`]; `None` when an `FF FF FD` is not followed by its stuffed `FD`.
pub fn unstuff(stuffed: &[u8]) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(stuffed.len());
    let mut armed = false;
    for &b in stuffed {
        if armed {
            armed = false;
            if b == 0xFD {
                continue;
            }
            return None;
        }
        out.push(b);
        armed = out.ends_with(&[0xFF, 0xFF, 0xFD]);
    }
    (!armed).then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_packets() {
        // science §5.6 / Robotis: 1.0 ping of id 1, and the 2.0 ping of id 1.
        assert_eq!(
            encode(Protocol::V1, 1, 0x01, &[]).ok(),
            Some(vec![0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB])
        );
        assert_eq!(
            encode(Protocol::V2, 1, 0x01, &[]).ok(),
            Some(vec![
                0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E
            ])
        );
        // 1.0 write of goal 512 (0x200) to address 30 of id 1.
        assert_eq!(
            encode(Protocol::V1, 1, 0x03, &[30, 0x00, 0x02]).ok(),
            Some(vec![0xFF, 0xFF, 0x01, 0x05, 0x03, 0x1E, 0x00, 0x02, 0xD6])
        );
        assert!(encode(Protocol::V1, 1, 0x03, &[0; 254]).is_err());
        assert!(encode(Protocol::V2, 1, 0x03, &[0; 2000]).is_err());
    }

    #[test]
    fn stuffing_round_trips_and_hides_the_header() {
        let cases: [&[u8]; 5] = [
            &[0xFF, 0xFF, 0xFD],
            &[0xFF, 0xFF, 0xFD, 0xFD],
            &[0xFF, 0xFF, 0xFF, 0xFD, 0x00],
            &[0xFF, 0xFF, 0xFD, 0xFF, 0xFF, 0xFD, 0x00],
            &[1, 2, 3],
        ];
        for c in cases {
            let s = stuff(c);
            assert!(!s.windows(4).any(|w| w == HEADER_V2), "{s:02x?}");
            assert_eq!(unstuff(&s).as_deref(), Some(c));
        }
        assert_eq!(stuff(&[0xFF, 0xFF, 0xFD]), vec![0xFF, 0xFF, 0xFD, 0xFD]);
        assert_eq!(unstuff(&[0xFF, 0xFF, 0xFD, 0x00]), None);
        assert_eq!(unstuff(&[0xFF, 0xFF, 0xFD]), None);
    }

    #[test]
    fn status_frames() {
        let f = Frame {
            protocol: Protocol::V2,
            id: 3,
            code: STATUS_V2,
            params: vec![0x80, 9],
        };
        assert_eq!(
            f.status(),
            Ok(Status {
                id: 3,
                error: 0x80,
                params: vec![9]
            })
        );
        let f = Frame { code: 0x02, ..f };
        assert_eq!(f.status(), Err(NotAStatus::Instruction(0x02)));
        let f = Frame {
            code: STATUS_V2,
            params: vec![],
            ..f
        };
        assert_eq!(f.status(), Err(NotAStatus::NoErrorByte));
    }
}
