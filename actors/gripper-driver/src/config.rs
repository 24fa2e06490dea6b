//! The gripper driver's configuration, with the defaults of science §4.1 and §5.3 in one place.

use std::time::Duration;

use serde::{Deserialize, Serialize};
use temper_protocol::Seconds;
use temper_servo_bus::{BusConfig, BusConfigError};

use crate::{BackendKind, FingerCalibration, Fingers, STEP_COUNTS, STEPS};

/// Which gripper the driver serves.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum GripperModel {
    /// S1's under-actuated two-finger gripper: open, Table I steps, query.
    #[default]
    TwoFinger,
    /// S0's Cyton Veta gripper on servo `cyton::GRIPPER_SERVO_ID`: open, close, query. The
    /// two-finger fields (`fingers`, `servo_ids`, `step_counts`) are not used.
    Cyton,
}

/// Configuration of the gripper driver (JSON from `--config`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The gripper: S1 `two-finger` or S0 `cyton`.
    pub model: GripperModel,
    /// Which backend drives the servos (`"sim"` or `"dynamixel"`).
    pub backend: BackendKind,
    /// The Dynamixel bus (`backend = "dynamixel"`): port, baud, protocol, addresses, timeout,
    /// retries. Defaults: S1's MX-28 bus (science §4.1). Ids: `servo_ids` (two-finger), servo 7
    /// (Cyton, science §5.3).
    pub dynamixel: BusConfig,
    /// Calibration of finger 1 (the nail finger) and finger 2 (S1 Table II).
    pub fingers: [FingerCalibration; 2],
    /// Dynamixel ids of finger 1 and finger 2 on the bus.
    pub servo_ids: [u8; 2],
    /// Counts per step (S1 Table I: 50).
    pub step_counts: u16,
    /// How long to wait for the bus's peer (the simulator) at start, s.
    pub connect_timeout_s: Seconds,
    /// How long to wait for each bus reply, s.
    pub reply_timeout_s: Seconds,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            model: GripperModel::TwoFinger,
            backend: BackendKind::Sim,
            dynamixel: BusConfig::default(),
            fingers: [FingerCalibration::FINGER1, FingerCalibration::FINGER2],
            servo_ids: [1, 2],
            step_counts: STEP_COUNTS,
            connect_timeout_s: Seconds::lit(10.0),
            reply_timeout_s: Seconds::lit(10.0),
        }
    }
}

/// A configuration that cannot drive the gripper.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A finger's open count is not above its closed count (closing decreases the count).
    #[error("finger {finger}: open ({open}) must be greater than closed ({closed})")]
    Travel {
        /// 1-based finger number.
        finger: usize,
        /// Its open count.
        open: u16,
        /// Its closed count.
        closed: u16,
    },
    /// A finger's travel does not round to 24 steps of `step_counts` (S1: 25 positions).
    #[error(
        "finger {finger}: travel of {travel} counts does not round to {STEPS} steps of {step_counts} counts"
    )]
    Steps {
        /// 1-based finger number.
        finger: usize,
        /// open − closed.
        travel: u16,
        /// The configured step.
        step_counts: u16,
    },
    /// Both fingers on one servo id.
    #[error("servo ids must differ, both are {0}")]
    SameServo(u8),
    /// The Dynamixel bus configuration is unusable.
    #[error(transparent)]
    Bus(#[from] BusConfigError),
}

impl Config {
    /// Checks the configuration once, at load.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (k, cal) in self.fingers.iter().enumerate() {
            if cal.open <= cal.closed {
                return Err(ConfigError::Travel {
                    finger: k + 1,
                    open: cal.open,
                    closed: cal.closed,
                });
            }
            let travel = cal.open - cal.closed;
            let step = u32::from(self.step_counts);
            // Rounded like the step index, so a recalibrated real finger may be a few counts off.
            if step == 0 || (u32::from(travel) + step / 2) / step != u32::from(STEPS) {
                return Err(ConfigError::Steps {
                    finger: k + 1,
                    travel,
                    step_counts: self.step_counts,
                });
            }
        }
        if self.servo_ids[0] == self.servo_ids[1] {
            return Err(ConfigError::SameServo(self.servo_ids[0]));
        }
        if self.backend == BackendKind::Dynamixel {
            self.dynamixel.validate()?;
        }
        Ok(())
    }

    /// The calibration and step size as the planner uses them.
    pub fn fingers(&self) -> Fingers {
        Fingers {
            calibration: self.fingers,
            step_counts: self.step_counts,
        }
    }

    /// [`Config::connect_timeout_s`] as a duration.
    pub fn connect_timeout(&self) -> Duration {
        self.connect_timeout_s.duration()
    }

    /// [`Config::reply_timeout_s`] as a duration.
    pub fn reply_timeout(&self) -> Duration {
        self.reply_timeout_s.duration()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_ii_and_valid() {
        let c = Config::default();
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(c.fingers[0], FingerCalibration::FINGER1);
        assert_eq!(c.fingers[1].closed, 650);
        let parsed: Config = serde_json::from_str(r#"{"backend":"sim","servo_ids":[3,4]}"#)
            .expect("valid config parses");
        assert_eq!(parsed.servo_ids, [3, 4]);
        assert_eq!(parsed.fingers, c.fingers);
        assert_eq!(parsed.model, GripperModel::TwoFinger);
        let cyton: Config = serde_json::from_str(r#"{"model":"cyton","reply_timeout_s":5}"#)
            .expect("the S0 config parses");
        assert_eq!(cyton.model, GripperModel::Cyton);
        assert_eq!(cyton.validate(), Ok(()));
        assert!(serde_json::from_str::<Config>(r#"{"model":"three-finger"}"#).is_err());
        let all = serde_json::to_string(&cyton).expect("serializes");
        assert_eq!(serde_json::from_str::<Config>(&all).ok(), Some(cyton));
    }

    #[test]
    fn rejects_unknown_fields_and_bad_values() {
        assert!(serde_json::from_str::<Config>(r#"{"bakend":"sim"}"#).is_err());
        assert!(serde_json::from_str::<Config>(r#"{"backend":"ros"}"#).is_err());
        let dxl: Config = serde_json::from_str(
            r#"{"backend":"dynamixel","dynamixel":{"port":"/dev/pts/5","retries":0}}"#,
        )
        .expect("a dynamixel config parses");
        assert_eq!(dxl.validate(), Ok(()));
        assert_eq!(
            (dxl.dynamixel.port.as_str(), dxl.dynamixel.baud),
            ("/dev/pts/5", 57_600)
        );
        let mut bad_bus = dxl.clone();
        bad_bus.dynamixel.retries = 2;
        assert!(matches!(bad_bus.validate(), Err(ConfigError::Bus(_))));
        let mut c = Config::default();
        c.fingers[1].closed = 700;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::Steps { finger: 2, .. })
        ));
        c.fingers[1].closed = 660;
        assert_eq!(c.validate(), Ok(()));
        c.step_counts = 0;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::Steps { finger: 1, .. })
        ));
        c = Config::default();
        c.fingers[0].open = 800;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::Travel { finger: 1, .. })
        ));
        c = Config::default();
        c.servo_ids = [5, 5];
        assert_eq!(c.validate(), Err(ConfigError::SameServo(5)));
    }

    #[test]
    fn seconds_out_of_range_are_refused_at_parse_naming_the_bound() {
        assert_eq!(
            temper_protocol::seconds::out_of_bounds_accepted::<Config>(&[
                "connect_timeout_s",
                "reply_timeout_s"
            ]),
            Vec::<String>::new()
        );
        let c: Config = serde_json::from_str(r#"{"reply_timeout_s":2.5}"#).expect("parses");
        assert_eq!(c.reply_timeout(), Duration::from_millis(2500));
        assert_eq!(c.connect_timeout(), Duration::from_secs(10));
    }

    #[test]
    fn the_actor_refuses_a_bad_seconds_field_before_it_starts() {
        let mut args = temper_runtime::ActorArgs::new("temper-unused-domain", "rig0");
        args.config = Some(r#"{"connect_timeout_s":1e20}"#.into());
        let e = format!("{:#}", crate::run(&args).unwrap_err());
        assert!(
            e.contains("`connect_timeout_s`") && e.contains("beyond the bound of 1000000 s"),
            "{e}"
        );
    }
}
