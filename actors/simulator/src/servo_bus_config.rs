//! The emulator mode's configuration (`"servo_bus"`): the protocol and control-table layout the
//! emulated servos speak, where the simulator writes the pseudo-terminal paths, and the faults
//! it injects from the start.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use temper_protocol::cyton;
use temper_servo_bus::{Addresses, FaultKind, Injection, Protocol};

/// The simulator as a wire-level Dynamixel bus: S1's finger servos on one pseudo-terminal,
/// and (with `cyton_gripper`) the S0 Cyton gripper's servo 7 on a second one.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ServoBusConfig {
    /// Protocol version, 1 (S1's MX-28, SPEC §4) or 2.
    pub protocol: Protocol,
    /// The rate the host sets (SPEC §4: 57,600). A pseudo-terminal carries bytes at any rate,
    /// so it is only logged, for comparison with the driver's.
    pub baud: u32,
    /// Control-table layout. Default: MX-28 on Protocol 1.0, X series on 2.0, each with the
    /// emulator's clock register (address 248, 8 bytes of simulated ns). Fields left out of a
    /// given layout take the MX-28 values and no clock: write `"clock": 248` to keep it.
    pub addresses: Option<Addresses>,
    /// A file the simulator writes the fingers' `/dev/pts/N` path into (one line) once the
    /// bus serves, and removes at exit.
    pub pty_link: Option<PathBuf>,
    /// Also present the Cyton gripper's servo (`cyton::GRIPPER_SERVO_ID`) on its own
    /// pseudo-terminal (a host port has one opener, and the arm's joints are not emulated).
    pub cyton_gripper: bool,
    /// As `pty_link`, for the Cyton gripper's bus.
    pub cyton_pty_link: Option<PathBuf>,
    /// Faults in force from the start.
    pub faults: Vec<FaultConfig>,
}

impl Default for ServoBusConfig {
    fn default() -> Self {
        Self {
            protocol: Protocol::V1,
            baud: 57_600,
            addresses: None,
            pty_link: None,
            cyton_gripper: false,
            cyton_pty_link: None,
            faults: Vec::new(),
        }
    }
}

/// What an injected fault does (see `temper_servo_bus::FaultKind`).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FaultName {
    /// The status packet's checksum (or CRC) is wrong.
    CorruptChecksum,
    /// The servo does not answer.
    DropReply,
    /// The status carries the error bits `bits`.
    ErrorBits,
    /// The servo takes its goals but does not move.
    Stuck,
}

/// One fault to inject.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct FaultConfig {
    /// The servo; absent: every emulated servo.
    #[serde(default)]
    pub id: Option<u8>,
    /// What goes wrong.
    pub kind: FaultName,
    /// `error_bits` only: Protocol 1.0 error bits (0x02 angle limit, 0x04 overheating,
    /// 0x20 overload).
    #[serde(default)]
    pub bits: Option<u8>,
    /// How many times it takes effect (replies for checksum, drop and error bits; goal
    /// writes for stuck), counted per bus for a fault on every servo; absent: until the
    /// simulator stops.
    #[serde(default)]
    pub times: Option<u32>,
}

impl FaultConfig {
    /// The injection this describes, or why it is not one.
    pub fn injection(&self) -> Result<Injection, String> {
        let kind = match (self.kind, self.bits) {
            (FaultName::ErrorBits, Some(b)) if b != 0 && b & 0x80 == 0 => FaultKind::ErrorBits(b),
            (FaultName::ErrorBits, b) => {
                return Err(format!(
                    "an `error_bits` fault needs `bits` of 1.0 error bits (1–127), has {b:?}"
                ));
            }
            (k, Some(_)) => return Err(format!("`bits` is only for `error_bits`, not {k:?}")),
            (FaultName::CorruptChecksum, None) => FaultKind::CorruptChecksum,
            (FaultName::DropReply, None) => FaultKind::DropReply,
            (FaultName::Stuck, None) => FaultKind::Stuck,
        };
        if self.times == Some(0) {
            return Err("`times` must be at least 1 (absent: until the simulator stops)".into());
        }
        Ok(Injection {
            id: self.id,
            kind,
            times: self.times,
        })
    }
}

impl ServoBusConfig {
    /// The control-table layout in use.
    pub fn addresses(&self) -> Addresses {
        self.addresses.unwrap_or(match self.protocol {
            Protocol::V1 => Addresses::MX28_V1.with_clock(),
            Protocol::V2 => Addresses::X_SERIES_V2.with_clock(),
        })
    }

    /// The ids on each bus: the fingers', and the Cyton gripper's when presented.
    pub fn buses(&self, finger_ids: [u8; 2]) -> (Vec<u8>, Option<Vec<u8>>) {
        let cyton = self.cyton_gripper.then(|| vec![cyton::GRIPPER_SERVO_ID]);
        (finger_ids.to_vec(), cyton)
    }

    /// Why this section cannot run with fingers `finger_ids`, if it cannot.
    pub fn problem(&self, finger_ids: [u8; 2]) -> Option<String> {
        if self.baud == 0 {
            return Some("`servo_bus.baud` must be positive".into());
        }
        // The host client (rustypot) addresses the first 256 bytes.
        if let Some(p) = self.addresses().problem(256) {
            return Some(format!("`servo_bus.addresses`: {p}"));
        }
        if self.cyton_pty_link.is_some() && !self.cyton_gripper {
            return Some("`servo_bus.cyton_pty_link` is set but `cyton_gripper` is false".into());
        }
        let (fingers, cyton) = self.buses(finger_ids);
        let known: Vec<u8> = fingers
            .into_iter()
            .chain(cyton.unwrap_or_default())
            .collect();
        for (i, f) in self.faults.iter().enumerate() {
            if let Err(e) = f.injection() {
                return Some(format!("`servo_bus.faults[{i}]`: {e}"));
            }
            if let Some(id) = f.id.filter(|id| !known.contains(id)) {
                return Some(format!(
                    "`servo_bus.faults[{i}]`: no emulated servo has id {id} (the bus has {known:?})"
                ));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(json: &str) -> Result<ServoBusConfig, String> {
        serde_json::from_str(json).map_err(|e| e.to_string())
    }

    #[test]
    fn defaults_are_s1s_bus_with_the_clock() {
        let c = parse(r#"{"pty_link":"/tmp/x/fingers.pty"}"#).unwrap_or_default();
        assert_eq!(c.pty_link, Some(PathBuf::from("/tmp/x/fingers.pty")));
        assert_eq!((c.protocol, c.baud), (Protocol::V1, 57_600));
        assert_eq!(c.addresses(), Addresses::MX28_V1.with_clock());
        assert_eq!(c.addresses().clock, Some(248));
        assert_eq!(c.problem([1, 2]), None);
        assert_eq!(c.buses([1, 2]), (vec![1, 2], None));
        let v2 = parse(r#"{"protocol":2,"cyton_gripper":true}"#).unwrap_or_default();
        assert_eq!(v2.addresses().goal_position, 116);
        assert_eq!(v2.buses([1, 2]).1, Some(vec![7]));
    }

    #[test]
    fn faults_parse_and_bad_ones_are_named() {
        let c = parse(
            r#"{"faults":[{"id":2,"kind":"stuck"},{"kind":"error_bits","bits":32,"times":1},
                {"id":1,"kind":"corrupt_checksum","times":2},{"id":1,"kind":"drop_reply"}]}"#,
        )
        .unwrap_or_default();
        let inj: Vec<_> = c.faults.iter().map(|f| f.injection()).collect();
        assert_eq!(inj[0], Ok(Injection::on(2, FaultKind::Stuck)));
        assert_eq!(
            inj[1].clone().map(|i| (i.id, i.kind, i.times)),
            Ok((None, FaultKind::ErrorBits(0x20), Some(1)))
        );
        assert_eq!(
            inj[2],
            Ok(Injection::times(1, FaultKind::CorruptChecksum, 2))
        );
        assert_eq!(inj[3], Ok(Injection::on(1, FaultKind::DropReply)));
        assert_eq!(c.problem([1, 2]), None);
        assert!(parse(r#"{"faults":[{"kind":"melt"}]}"#).is_err());
        assert!(parse(r#"{"faults":[{"kind":"stuck","servo":1}]}"#).is_err());
        assert!(parse(r#"{"bauds":1}"#).is_err());
        let bad = |json: &str| parse(json).ok().and_then(|c| c.problem([1, 2]));
        let p = bad(r#"{"faults":[{"kind":"error_bits"}]}"#).unwrap_or_default();
        assert!(p.contains("faults[0]") && p.contains("needs `bits`"), "{p}");
        let p = bad(r#"{"faults":[{"kind":"stuck","bits":4}]}"#).unwrap_or_default();
        assert!(p.contains("only for `error_bits`"), "{p}");
        let p = bad(r#"{"faults":[{"id":7,"kind":"stuck"}]}"#).unwrap_or_default();
        assert!(p.contains("no emulated servo has id 7"), "{p}");
        assert_eq!(
            bad(r#"{"cyton_gripper":true,"faults":[{"id":7,"kind":"stuck"}]}"#),
            None
        );
        let p = bad(r#"{"faults":[{"kind":"drop_reply","times":0}]}"#).unwrap_or_default();
        assert!(p.contains("at least 1"), "{p}");
        let p = bad(r#"{"cyton_pty_link":"/tmp/c"}"#).unwrap_or_default();
        assert!(p.contains("cyton_gripper"), "{p}");
        let p = bad(r#"{"addresses":{"present_load":37}}"#).unwrap_or_default();
        assert!(p.contains("overlap"), "{p}");
        assert!(bad(r#"{"baud":0}"#).is_some_and(|p| p.contains("baud")));
    }
}
