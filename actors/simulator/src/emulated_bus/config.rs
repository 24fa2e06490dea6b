//! The emulator mode's configuration (`"servo_bus"`): the protocol and control-table layout the
//! emulated servos speak, where the simulator writes the pseudo-terminal paths, and the faults
//! it injects from the start.
//!
//! The S0 Cyton has one bus (science §5.1: ids 0–7): its joints 0–6 with `cyton_arm`, its gripper
//! 7 with `cyton_gripper`. Two drivers drive it and a pseudo-terminal has one opener, so the
//! bus has one port per driver, as a lab would wire two USB2Dynamixel adapters onto the one
//! chain: the gripper driver's (`cyton_pty_link`) and the arm driver's (`cyton_arm.pty_link`).
//! Every port reaches every servo of the bus.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use temper_kinematics::cyton;
use temper_servo_bus::{Addresses, FaultKind, Injection, Protocol};

use crate::graspability::{CytonArmBus, CytonArmError, joint_ids};

/// The simulator as a wire-level Dynamixel bus: S1's finger servos on one pseudo-terminal,
/// and the S0 Cyton's bus (with `cyton_gripper`, `cyton_arm` or both) on its own.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ServoBusConfig {
    /// Protocol version, 1 (S1's MX-28, science §4.1) or 2.
    pub protocol: Protocol,
    /// The rate the host sets (science §4.1: 57,600). A pseudo-terminal carries bytes at any rate,
    /// so it is only logged, for comparison with the driver's.
    pub baud: u32,
    /// Control-table layout. Default: MX-28 on Protocol 1.0, X series on 2.0, each with the
    /// emulator's clock register (address 248, 8 bytes of simulated ns). Fields left out of a
    /// given layout take the MX-28 values and no clock: write `"clock": 248` to keep it.
    pub addresses: Option<Addresses>,
    /// A file the simulator writes the fingers' `/dev/pts/N` path into (one line) once the
    /// bus serves, and removes at exit.
    pub pty_link: Option<PathBuf>,
    /// Also present the Cyton gripper's servo (`cyton::GRIPPER_SERVO_ID`) on the Cyton bus,
    /// its own pseudo-terminal apart from the fingers' (a host port has one opener).
    pub cyton_gripper: bool,
    /// As `pty_link`, for the gripper driver's port onto the Cyton bus.
    pub cyton_pty_link: Option<PathBuf>,
    /// Also present the Cyton's joint servos 0–6 on the Cyton bus, with a port of their own
    /// for the arm driver.
    pub cyton_arm: Option<CytonArmBus>,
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
            cyton_arm: None,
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
    /// The servo, on every bus that has it (ids 1 and 2 are S1's fingers and the Cyton's
    /// shoulder_pitch and elbow_roll); absent: every emulated servo.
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

/// A fault of the configuration that is not one.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FaultError {
    /// `error_bits` without usable bits.
    #[error("an `error_bits` fault needs `bits` of 1.0 error bits (1–127), has {0:?}")]
    Bits(Option<u8>),
    /// `bits` on another kind of fault.
    #[error("`bits` is only for `error_bits`, not {0:?}")]
    BitsNotAllowed(FaultName),
    /// A fault that never takes effect.
    #[error("`times` must be at least 1 (absent: until the simulator stops)")]
    NeverTimes,
}

/// A `servo_bus` section the simulator cannot run with, naming the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServoBusError {
    /// A zero baud rate.
    #[error("`servo_bus.baud` must be positive")]
    Baud,
    /// A control-table layout the host client cannot address (servo-bus's reason).
    #[error("`servo_bus.addresses`: {0}")]
    Addresses(String),
    /// A link file for a port that is not presented.
    #[error("`servo_bus.cyton_pty_link` is set but `cyton_gripper` is false")]
    CytonLinkWithoutGripper,
    /// The Cyton's joint servos.
    #[error("`servo_bus.cyton_arm`: {0}")]
    CytonArm(#[from] CytonArmError),
    /// A fault that is not one.
    #[error("`servo_bus.faults[{index}]`: {fault}")]
    Fault {
        /// Its index in `faults`.
        index: usize,
        /// What is wrong.
        fault: FaultError,
    },
    /// A fault on a servo no bus has.
    #[error("`servo_bus.faults[{index}]`: no emulated servo has id {id} (the bus has {known:?})")]
    UnknownServo {
        /// Its index in `faults`.
        index: usize,
        /// The servo it names.
        id: u8,
        /// The servos the buses have.
        known: Vec<u8>,
    },
}

impl FaultConfig {
    /// The injection this describes, or why it is not one.
    pub fn injection(&self) -> Result<Injection, FaultError> {
        let kind = match (self.kind, self.bits) {
            (FaultName::ErrorBits, Some(b)) if b != 0 && b & 0x80 == 0 => FaultKind::ErrorBits(b),
            (FaultName::ErrorBits, b) => return Err(FaultError::Bits(b)),
            (k, Some(_)) => return Err(FaultError::BitsNotAllowed(k)),
            (FaultName::CorruptChecksum, None) => FaultKind::CorruptChecksum,
            (FaultName::DropReply, None) => FaultKind::DropReply,
            (FaultName::Stuck, None) => FaultKind::Stuck,
        };
        if self.times == Some(0) {
            return Err(FaultError::NeverTimes);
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

    /// The ids on each bus: the fingers', and the Cyton's (its joints, then its gripper) when
    /// either is presented.
    pub fn buses(&self, finger_ids: [u8; 2]) -> (Vec<u8>, Option<Vec<u8>>) {
        let mut cyton: Vec<u8> = match self.cyton_arm {
            Some(_) => joint_ids().collect(),
            None => Vec::new(),
        };
        if self.cyton_gripper {
            cyton.push(cyton::GRIPPER_SERVO_ID);
        }
        (finger_ids.to_vec(), (!cyton.is_empty()).then_some(cyton))
    }

    /// Checks this section for fingers `finger_ids` once, at load.
    pub fn validate(&self, finger_ids: [u8; 2]) -> Result<(), ServoBusError> {
        if self.baud == 0 {
            return Err(ServoBusError::Baud);
        }
        // The host client (rustypot) addresses the first 256 bytes.
        if let Some(p) = self.addresses().problem(256) {
            return Err(ServoBusError::Addresses(p));
        }
        if self.cyton_pty_link.is_some() && !self.cyton_gripper {
            return Err(ServoBusError::CytonLinkWithoutGripper);
        }
        if let Some(arm) = &self.cyton_arm {
            arm.validate()?;
        }
        let (fingers, cyton) = self.buses(finger_ids);
        let known: Vec<u8> = fingers
            .into_iter()
            .chain(cyton.unwrap_or_default())
            .collect();
        for (index, f) in self.faults.iter().enumerate() {
            if let Err(fault) = f.injection() {
                return Err(ServoBusError::Fault { index, fault });
            }
            if let Some(id) = f.id.filter(|id| !known.contains(id)) {
                return Err(ServoBusError::UnknownServo { index, id, known });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(json: &str) -> Result<ServoBusConfig, serde_json::Error> {
        serde_json::from_str(json)
    }

    /// The validation error of a section that parses, as text; `None` when it is valid.
    fn bad(json: &str) -> Option<String> {
        let c = parse(json).unwrap_or_else(|e| panic!("{json}: {e}"));
        c.validate([1, 2]).err().map(|e| e.to_string())
    }

    #[test]
    fn defaults_are_s1s_bus_with_the_clock() {
        let c = parse(r#"{"pty_link":"/tmp/x/fingers.pty"}"#).expect("valid servo_bus");
        assert_eq!(c.pty_link, Some(PathBuf::from("/tmp/x/fingers.pty")));
        assert_eq!((c.protocol, c.baud), (Protocol::V1, 57_600));
        assert_eq!(c.addresses(), Addresses::MX28_V1.with_clock());
        assert_eq!(c.addresses().clock, Some(248));
        assert_eq!(c.validate([1, 2]), Ok(()));
        assert_eq!(c.buses([1, 2]), (vec![1, 2], None));
        let v2 = parse(r#"{"protocol":2,"cyton_gripper":true}"#).expect("valid servo_bus");
        assert_eq!(v2.addresses().goal_position, 116);
        assert_eq!(v2.buses([1, 2]).1, Some(vec![7]));
    }

    #[test]
    fn the_cyton_arm_joins_the_gripper_on_one_bus() {
        let c = parse(r#"{"cyton_gripper":true,"cyton_arm":{"pty_link":"/tmp/x/arm.pty"}}"#)
            .expect("valid servo_bus");
        assert_eq!(c.buses([1, 2]).1, Some(vec![0, 1, 2, 3, 4, 5, 6, 7]));
        let arm = c.cyton_arm.clone().expect("the arm");
        assert_eq!(arm.pty_link, Some(PathBuf::from("/tmp/x/arm.pty")));
        assert_eq!((arm.zero_count, arm.count(0.0)), (2048, Some(2048)));
        assert_eq!(c.validate([1, 2]), Ok(()));
        let alone = parse(r#"{"cyton_arm":{}}"#).expect("valid servo_bus");
        assert_eq!(alone.buses([1, 2]).1, Some(vec![0, 1, 2, 3, 4, 5, 6]));
        let p = bad(r#"{"cyton_arm":{"counts_per_rad":1000}}"#).expect("refused");
        assert!(
            p.contains("cyton_arm") && p.contains("shoulder_roll"),
            "{p}"
        );
        let p = bad(r#"{"cyton_arm":{"joint_speed_rad_s":0}}"#).expect("refused");
        assert!(p.contains("joint_speed_rad_s"), "{p}");
        assert_eq!(
            bad(r#"{"cyton_arm":{},"faults":[{"id":4,"kind":"stuck"}]}"#),
            None
        );
        assert!(bad(r#"{"faults":[{"id":4,"kind":"stuck"}]}"#).is_some());
        assert!(parse(r#"{"cyton_arm":{"ids":[0]}}"#).is_err());
    }

    #[test]
    fn faults_parse_and_bad_ones_are_named() {
        let c = parse(
            r#"{"faults":[{"id":2,"kind":"stuck"},{"kind":"error_bits","bits":32,"times":1},
                {"id":1,"kind":"corrupt_checksum","times":2},{"id":1,"kind":"drop_reply"}]}"#,
        )
        .expect("valid servo_bus");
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
        assert_eq!(c.validate([1, 2]), Ok(()));
        assert!(parse(r#"{"faults":[{"kind":"melt"}]}"#).is_err());
        assert!(parse(r#"{"faults":[{"kind":"stuck","servo":1}]}"#).is_err());
        assert!(parse(r#"{"bauds":1}"#).is_err());
        let p = bad(r#"{"faults":[{"kind":"error_bits"}]}"#).expect("refused");
        assert!(p.contains("faults[0]") && p.contains("needs `bits`"), "{p}");
        let p = bad(r#"{"faults":[{"kind":"stuck","bits":4}]}"#).expect("refused");
        assert!(p.contains("only for `error_bits`"), "{p}");
        let p = bad(r#"{"faults":[{"id":7,"kind":"stuck"}]}"#).expect("refused");
        assert!(p.contains("no emulated servo has id 7"), "{p}");
        assert_eq!(
            bad(r#"{"cyton_gripper":true,"faults":[{"id":7,"kind":"stuck"}]}"#),
            None
        );
        let p = bad(r#"{"faults":[{"kind":"drop_reply","times":0}]}"#).expect("refused");
        assert!(p.contains("at least 1"), "{p}");
        let p = bad(r#"{"cyton_pty_link":"/tmp/c"}"#).expect("refused");
        assert!(p.contains("cyton_gripper"), "{p}");
        let p = bad(r#"{"addresses":{"present_load":37}}"#).expect("refused");
        assert!(p.contains("overlap"), "{p}");
        assert!(bad(r#"{"baud":0}"#).is_some_and(|p| p.contains("baud")));
    }
}
