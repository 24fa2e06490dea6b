//! Instruction packets as a servo reads them: PING, READ, WRITE, SYNC_WRITE and (2.0)
//! SYNC_READ, with 1.0's 8-bit and 2.0's 16-bit address and length fields.

use crate::packet::Frame;
use crate::protocol::{PING, Protocol, READ, SYNC_READ, SYNC_WRITE, WRITE};

/// A decoded instruction.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Instruction {
    /// Are you there?
    Ping,
    /// Read `len` bytes from `addr`.
    Read {
        /// Start address.
        addr: u16,
        /// Byte count.
        len: u16,
    },
    /// Write `data` at `addr`.
    Write {
        /// Start address.
        addr: u16,
        /// The bytes.
        data: Vec<u8>,
    },
    /// Write `len` bytes at `addr` of each listed servo, its own data each (no reply).
    SyncWrite {
        /// Start address.
        addr: u16,
        /// Bytes per servo.
        len: u16,
        /// (id, data) per servo.
        entries: Vec<(u8, Vec<u8>)>,
    },
    /// 2.0: read `len` bytes at `addr` of each listed servo; each answers in turn.
    SyncRead {
        /// Start address.
        addr: u16,
        /// Bytes per servo.
        len: u16,
        /// The servos, in answering order.
        ids: Vec<u8>,
    },
}

/// An instruction packet a servo cannot carry out.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InstructionError {
    /// An instruction this bus does not know.
    #[error("unknown instruction {0:#04x}")]
    Unknown(u8),
    /// The parameters do not fit the instruction.
    #[error("instruction {code:#04x} with {len} parameter bytes is malformed")]
    Malformed {
        /// The instruction.
        code: u8,
        /// Its parameter count.
        len: usize,
    },
}

/// Little-endian 16-bit field at `i`, or the 8-bit one on 1.0.
fn field(p: Protocol, params: &[u8], i: usize) -> Option<u16> {
    match p {
        Protocol::V1 => params.get(i).map(|b| u16::from(*b)),
        Protocol::V2 => Some(u16::from_le_bytes([*params.get(i)?, *params.get(i + 1)?])),
    }
}

impl Instruction {
    /// Decodes a framed instruction packet.
    pub fn parse(frame: &Frame) -> Result<Self, InstructionError> {
        let p = frame.protocol;
        let w = match p {
            Protocol::V1 => 1,
            Protocol::V2 => 2,
        };
        let params = frame.params.as_slice();
        let malformed = InstructionError::Malformed {
            code: frame.code,
            len: params.len(),
        };
        match frame.code {
            PING if params.is_empty() => Ok(Instruction::Ping),
            READ if params.len() == 2 * w => Ok(Instruction::Read {
                addr: field(p, params, 0).ok_or(malformed.clone())?,
                len: field(p, params, w).ok_or(malformed)?,
            }),
            WRITE if params.len() > w => Ok(Instruction::Write {
                addr: field(p, params, 0).ok_or(malformed.clone())?,
                data: params[w..].to_vec(),
            }),
            SYNC_WRITE => {
                let addr = field(p, params, 0).ok_or(malformed.clone())?;
                let len = field(p, params, w).ok_or(malformed.clone())?;
                let body = params.get(2 * w..).ok_or(malformed.clone())?;
                let stride = usize::from(len) + 1;
                if len == 0 || body.is_empty() || body.len() % stride != 0 {
                    return Err(malformed);
                }
                let entries = body
                    .chunks_exact(stride)
                    .filter_map(|c| c.split_first().map(|(id, d)| (*id, d.to_vec())))
                    .collect();
                Ok(Instruction::SyncWrite { addr, len, entries })
            }
            SYNC_READ if p == Protocol::V2 && params.len() > 4 => Ok(Instruction::SyncRead {
                addr: field(p, params, 0).ok_or(malformed.clone())?,
                len: field(p, params, 2).ok_or(malformed)?,
                ids: params[4..].to_vec(),
            }),
            PING | READ | WRITE | SYNC_READ => Err(malformed),
            other => Err(InstructionError::Unknown(other)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(protocol: Protocol, code: u8, params: &[u8]) -> Frame {
        Frame {
            protocol,
            id: 1,
            code,
            params: params.to_vec(),
        }
    }

    #[test]
    fn both_protocols_decode() {
        let v1 = |c, p: &[u8]| Instruction::parse(&frame(Protocol::V1, c, p));
        let v2 = |c, p: &[u8]| Instruction::parse(&frame(Protocol::V2, c, p));
        assert_eq!(v1(PING, &[]), Ok(Instruction::Ping));
        assert_eq!(
            v1(READ, &[36, 6]),
            Ok(Instruction::Read { addr: 36, len: 6 })
        );
        assert_eq!(
            v2(READ, &[132, 0, 4, 0]),
            Ok(Instruction::Read { addr: 132, len: 4 })
        );
        assert_eq!(
            v1(WRITE, &[30, 0x00, 0x02]),
            Ok(Instruction::Write {
                addr: 30,
                data: vec![0, 2]
            })
        );
        assert_eq!(
            v1(SYNC_WRITE, &[30, 2, 1, 0xD0, 0x07, 2, 0x3A, 0x07]),
            Ok(Instruction::SyncWrite {
                addr: 30,
                len: 2,
                entries: vec![(1, vec![0xD0, 0x07]), (2, vec![0x3A, 0x07])]
            })
        );
        assert_eq!(
            v2(SYNC_READ, &[132, 0, 4, 0, 1, 2]),
            Ok(Instruction::SyncRead {
                addr: 132,
                len: 4,
                ids: vec![1, 2]
            })
        );
        assert!(v1(SYNC_WRITE, &[30, 2, 1, 0xD0]).is_err());
        assert!(v1(SYNC_WRITE, &[30, 0]).is_err());
        assert!(v1(READ, &[36]).is_err());
        assert!(v1(SYNC_READ, &[36, 2, 1]).is_err());
        assert_eq!(v1(0x77, &[]), Err(InstructionError::Unknown(0x77)));
    }
}
