//! A bus's configuration: port, baud, protocol, register layout, timeouts, retries and how a
//! motion is judged finished. Typed, validated once, defaults in one place (S1's MX-28 bus).

use std::time::Duration;

use serde::{Deserialize, Serialize};
use temper_protocol::Seconds;

use crate::protocol::Protocol;
use crate::table::Addresses;

/// The host side of one Dynamixel bus.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BusConfig {
    /// The serial device: a USB2Dynamixel's `/dev/ttyUSB0`, or the emulator's pty.
    pub port: String,
    /// Baud rate (science §4.1: S1's MX-28 at 57,600; science §5.1: the Cyton at 1,000,000).
    pub baud: u32,
    /// Protocol version, 1 or 2.
    pub protocol: Protocol,
    /// Control-table addresses (science §4.1: MX-28 Protocol 1.0).
    pub addresses: Addresses,
    /// How long to wait for one status packet, ms.
    pub reply_timeout_ms: u64,
    /// Tries after a lost or garbled reply: 0 or 1, never more (no retry storms).
    pub retries: u8,
    /// When a motion counts as finished.
    pub settle: Settle,
}

/// When a motion is finished: every servo at its goal, or stopped (blocked, or stuck).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settle {
    /// A servo within this many counts of its goal has reached it.
    pub tolerance_counts: u16,
    /// Time between two reads of the present positions, ms.
    pub poll_ms: u64,
    /// Longest a motion may take beyond its planned duration, s.
    pub timeout_s: Seconds,
    /// A servo that stopped short of its goal with a load below this did not move for no
    /// reason: it is stuck. At or above it, something blocks it (a coin, an object).
    pub stall_load: u16,
}

impl Default for Settle {
    fn default() -> Self {
        Self {
            tolerance_counts: 10,
            poll_ms: 10,
            timeout_s: Seconds::lit(5.0),
            stall_load: 20,
        }
    }
}

impl Default for BusConfig {
    fn default() -> Self {
        Self {
            port: "/dev/ttyUSB0".into(),
            baud: 57_600,
            protocol: Protocol::V1,
            addresses: Addresses::MX28_V1,
            reply_timeout_ms: 50,
            retries: 1,
            settle: Settle::default(),
        }
    }
}

/// A bus configuration that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("dynamixel bus `{field}`: {problem}")]
pub struct BusConfigError {
    /// The field.
    pub field: &'static str,
    /// What is wrong with it.
    pub problem: String,
}

fn bad(field: &'static str, problem: impl Into<String>) -> BusConfigError {
    BusConfigError {
        field,
        problem: problem.into(),
    }
}

impl BusConfig {
    /// Checks every field once, at load.
    pub fn validate(&self) -> Result<(), BusConfigError> {
        if self.port.trim().is_empty() {
            return Err(bad("port", "is empty"));
        }
        if self.baud == 0 {
            return Err(bad("baud", "must be positive"));
        }
        // rustypot addresses the first 256 bytes of a table.
        if let Some(p) = self.addresses.problem(256) {
            return Err(bad("addresses", p));
        }
        if self.reply_timeout_ms == 0 || self.reply_timeout_ms > 10_000 {
            return Err(bad(
                "reply_timeout_ms",
                format!("must be 1–10000, is {}", self.reply_timeout_ms),
            ));
        }
        if self.retries > 1 {
            return Err(bad(
                "retries",
                format!("must be 0 or 1 (no retry storms), is {}", self.retries),
            ));
        }
        let s = &self.settle;
        if s.poll_ms == 0 || s.poll_ms > 1000 {
            return Err(bad(
                "settle.poll_ms",
                format!("must be 1–1000, is {}", s.poll_ms),
            ));
        }
        Ok(())
    }

    /// [`BusConfig::reply_timeout_ms`] as a duration.
    pub fn reply_timeout(&self) -> Duration {
        Duration::from_millis(self.reply_timeout_ms)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_s1s_bus_and_bad_values_are_named() {
        let c = BusConfig::default();
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(
            (c.baud, c.protocol, c.addresses.goal_position),
            (57_600, Protocol::V1, 30)
        );
        let c: BusConfig = serde_json::from_str(
            r#"{"port":"/dev/pts/4","baud":1000000,"protocol":2,"addresses":{"goal_position":116,"present_position":132,"position_bytes":4}}"#,
        )
        .unwrap();
        assert_eq!((c.port.as_str(), c.protocol), ("/dev/pts/4", Protocol::V2));
        assert!(serde_json::from_str::<BusConfig>(r#"{"protocol":3}"#).is_err());
        assert!(serde_json::from_str::<BusConfig>(r#"{"prot":1}"#).is_err());
        let mut c = BusConfig {
            retries: 3,
            ..BusConfig::default()
        };
        assert_eq!(
            c.validate().map_err(|e| e.to_string()),
            Err("dynamixel bus `retries`: must be 0 or 1 (no retry storms), is 3".into())
        );
        c = BusConfig::default();
        c.addresses.present_load = 37;
        assert!(c.validate().is_err());
    }

    #[test]
    fn a_settle_timeout_out_of_bounds_is_refused_at_parse_naming_the_bound() {
        assert_eq!(
            temper_protocol::seconds::out_of_bounds_accepted::<BusConfig>(&["settle.timeout_s"]),
            Vec::<String>::new()
        );
        let c: BusConfig = serde_json::from_str(r#"{"settle":{"timeout_s":0.5}}"#).unwrap();
        assert_eq!(c.settle.timeout_s.duration(), Duration::from_millis(500));
    }
}
