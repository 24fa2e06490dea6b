//! The two Dynamixel protocol versions and the instruction codes both share (science §5.6).

use serde::{Deserialize, Serialize};

/// A Dynamixel protocol version: 1.0 (MX-28 as S1 uses it, science §4.1) or 2.0 (X series).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(try_from = "u8", into = "u8")]
pub enum Protocol {
    /// Protocol 1.0: `FF FF ID LEN INSTR PARAMS… CHK` with an 8-bit checksum.
    #[default]
    V1,
    /// Protocol 2.0: `FF FF FD 00 ID LEN_L LEN_H INSTR PARAMS… CRC_L CRC_H`, byte-stuffed,
    /// with CRC-16.
    V2,
}

impl TryFrom<u8> for Protocol {
    type Error = String;
    fn try_from(v: u8) -> Result<Self, Self::Error> {
        match v {
            1 => Ok(Protocol::V1),
            2 => Ok(Protocol::V2),
            other => Err(format!(
                "Dynamixel protocol {other} does not exist (1 or 2)"
            )),
        }
    }
}

impl From<Protocol> for u8 {
    fn from(p: Protocol) -> u8 {
        match p {
            Protocol::V1 => 1,
            Protocol::V2 => 2,
        }
    }
}

/// The id every servo listens to and none answers for (except a 2.0 ping).
pub const BROADCAST_ID: u8 = 0xFE;

/// science §5.6: PING.
pub const PING: u8 = 0x01;
/// science §5.6: READ.
pub const READ: u8 = 0x02;
/// science §5.6: WRITE.
pub const WRITE: u8 = 0x03;
/// SYNC_READ (2.0; on 1.0 only some models).
pub const SYNC_READ: u8 = 0x82;
/// science §5.6: SYNC_WRITE.
pub const SYNC_WRITE: u8 = 0x83;
/// Protocol 2.0: the instruction byte of every status packet.
pub const STATUS_V2: u8 = 0x55;
