//! Why a bus exchange failed, one variant per cause, each with a reason an operator can act on.

use std::time::Duration;

use crate::faults::{
    ALERT_V2, ERR_ANGLE_LIMIT, ERR_CHECKSUM, ERR_INPUT_VOLTAGE, ERR_INSTRUCTION, ERR_OVERHEATING,
    ERR_OVERLOAD, ERR_RANGE,
};

/// The exchange a fault happened in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    /// PING.
    Ping,
    /// READ.
    Read,
    /// WRITE.
    Write,
    /// SYNC_WRITE (no reply).
    SyncWrite,
}

impl std::fmt::Display for Op {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Op::Ping => "ping",
            Op::Read => "read",
            Op::Write => "write",
            Op::SyncWrite => "sync-write",
        })
    }
}

/// A failed bus exchange.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BusFault {
    /// No (complete) status packet came back in time: a dropped reply, a missing servo, a
    /// loose cable.
    #[error("servo {id} did not answer the {op} within {waited:?}")]
    Timeout {
        /// The servo.
        id: u8,
        /// The exchange.
        op: Op,
        /// How long we waited (each try).
        waited: Duration,
    },
    /// The status packet failed its checksum (1.0) or CRC (2.0): noise on the line.
    #[error("servo {id}'s reply to the {op} failed its checksum")]
    Checksum {
        /// The servo.
        id: u8,
        /// The exchange.
        op: Op,
    },
    /// The reply could not be read as this servo's status packet.
    #[error("servo {id}'s reply to the {op} is unreadable: {detail}")]
    Garbled {
        /// The servo.
        id: u8,
        /// The exchange.
        op: Op,
        /// What was wrong with it.
        detail: String,
    },
    /// The servo reports error bits (1.0 layout; on 2.0 read from its hardware error status).
    #[error("servo {id} reports {} (error bits {bits:#04x})", describe(*.bits))]
    ServoError {
        /// The servo.
        id: u8,
        /// Its error bits.
        bits: u8,
    },
    /// A 2.0 servo refused the instruction with an error number.
    #[error("servo {id} refused the {op}: protocol 2.0 error {code} ({})", name_v2(*.code))]
    Refused {
        /// The servo.
        id: u8,
        /// The exchange.
        op: Op,
        /// The 2.0 error number.
        code: u8,
    },
    /// The servo took its goal and did not move: it is not loaded, so nothing blocks it.
    #[error(
        "servo {id} is stuck: it stayed at {position} counts (load {load}) with its goal at {goal}"
    )]
    Stuck {
        /// The servo.
        id: u8,
        /// The goal written.
        goal: u16,
        /// Where it stayed.
        position: u16,
        /// Its load.
        load: u16,
    },
    /// The servo was still moving when the motion's time was up.
    #[error("servo {id} was still moving after {waited:?}: at {position} counts, goal {goal}")]
    Unsettled {
        /// The servo.
        id: u8,
        /// The goal written.
        goal: u16,
        /// Where it was.
        position: u16,
        /// How long we waited.
        waited: Duration,
    },
    /// A goal outside the configured hard limits; nothing was sent.
    #[error("goal {goal} for servo {id} is outside its limits [{min}, {max}]: nothing was sent")]
    OutsideLimits {
        /// The servo.
        id: u8,
        /// The goal asked for.
        goal: u16,
        /// The lowest allowed goal.
        min: u16,
        /// The highest allowed goal.
        max: u16,
    },
    /// The serial port failed (cannot open, I/O error).
    #[error("serial port {port}: {detail}")]
    Port {
        /// The port's path.
        port: String,
        /// What failed.
        detail: String,
    },
    /// The request itself is unusable (no ids, a count mismatch, a value too wide).
    #[error("bad bus request: {0}")]
    Request(String),
}

impl BusFault {
    /// Whether one more try may help: noise and lost replies, not what a servo reports.
    pub fn is_transient(&self) -> bool {
        matches!(
            self,
            BusFault::Timeout { .. } | BusFault::Checksum { .. } | BusFault::Garbled { .. }
        )
    }
}

/// The names of the 1.0 error bits set in `bits`, comma-separated.
pub fn describe(bits: u8) -> String {
    const NAMES: [(u8, &str); 8] = [
        (ERR_OVERLOAD, "overload"),
        (ERR_OVERHEATING, "overheating"),
        (ERR_ANGLE_LIMIT, "angle limit"),
        (ERR_INPUT_VOLTAGE, "input voltage"),
        (ERR_RANGE, "value out of range"),
        (ERR_CHECKSUM, "a bad instruction checksum"),
        (ERR_INSTRUCTION, "an undefined instruction"),
        (ALERT_V2, "a hardware alert"),
    ];
    let names: Vec<&str> = NAMES
        .iter()
        .filter(|(b, _)| bits & b != 0)
        .map(|(_, n)| *n)
        .collect();
    if names.is_empty() {
        "no error".into()
    } else {
        names.join(", ")
    }
}

/// The name of a Protocol 2.0 instruction error number.
fn name_v2(code: u8) -> &'static str {
    match code {
        1 => "result fail",
        2 => "instruction error",
        3 => "CRC error",
        4 => "data range error",
        5 => "data length error",
        6 => "data limit error",
        7 => "access error",
        _ => "unknown",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reasons_name_the_condition() {
        let f = BusFault::ServoError {
            id: 2,
            bits: ERR_OVERLOAD | ERR_OVERHEATING,
        };
        assert_eq!(
            f.to_string(),
            "servo 2 reports overload, overheating (error bits 0x24)"
        );
        assert_eq!(
            BusFault::ServoError {
                id: 1,
                bits: ERR_ANGLE_LIMIT
            }
            .to_string(),
            "servo 1 reports angle limit (error bits 0x02)"
        );
        let t = BusFault::Timeout {
            id: 7,
            op: Op::Read,
            waited: Duration::from_millis(20),
        };
        assert_eq!(t.to_string(), "servo 7 did not answer the read within 20ms");
        assert!(t.is_transient());
        assert!(!f.is_transient());
        assert_eq!(
            BusFault::Refused {
                id: 1,
                op: Op::Write,
                code: 4
            }
            .to_string(),
            "servo 1 refused the write: protocol 2.0 error 4 (data range error)"
        );
    }
}
