//! The simulator's configuration (JSON from `--config`): the coin world's and the S0 rig's
//! sections (their types and checks are `temper-sim-world`'s), the smart camera, the pacing and
//! the emulated servo buses, checked once at load.

use serde::{Deserialize, Serialize};
use temper_sim_world::coin::{ArmConfig, CoinConfig, CoinConfigError, GripperConfig, WorldConfig};
use temper_sim_world::graspability::{PresentConfig, RigConfig, RigConfigError};

use crate::coin::{EgmEmulatorConfig, EgmEmulatorError, SmartCameraConfig, SmartCameraMode};
use crate::emulated_bus::{ServoBusConfig, ServoBusError};

/// Configuration of the simulator (JSON from `--config`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The two finger servos.
    pub gripper: GripperConfig,
    /// The coin and its contact with the fingers.
    pub coin: CoinConfig,
    /// The arm and the rig geometry.
    pub arm: ArmConfig,
    /// The simulated UDP smart camera.
    pub smart_camera: SmartCameraConfig,
    /// Sleep for the simulated durations (robot time) instead of answering at once.
    pub realtime: bool,
    /// How S0 objects are presented for a trial.
    pub present: PresentConfig,
    /// The S0 rig: the arm's home, the Cyton gripper's servo, the grasp model.
    pub s0_rig: RigConfig,
    /// Emulator mode: the rig's servos also as a wire-level Dynamixel bus on a pty.
    pub servo_bus: Option<ServoBusConfig>,
    /// S1's arm also as an emulated ABB IRB 140 controller running EGM over UDP.
    pub egm: Option<EgmEmulatorConfig>,
}

/// A configuration the simulator cannot run with, naming the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The coin world's `gripper`, `coin` or `arm` section.
    #[error("invalid simulator configuration: {0}")]
    Coin(#[from] CoinConfigError),
    /// A cyclic smart camera with nowhere to send.
    #[error("invalid simulator configuration: `smart_camera.send_to` is required in cycle mode")]
    NoDestination,
    /// The `s0_rig` section.
    #[error("invalid simulator configuration: {0}")]
    Rig(#[from] RigConfigError),
    /// Emulated servos paced in wall time.
    #[error(
        "invalid simulator configuration: `servo_bus` cannot run with `realtime`: the emulated servos answer at once"
    )]
    RealtimeBus,
    /// The `servo_bus` section.
    #[error("invalid simulator configuration: {0}")]
    ServoBus(#[from] ServoBusError),
    /// The `egm` section.
    #[error("invalid simulator configuration: {0}")]
    Egm(#[from] EgmEmulatorError),
}

impl Config {
    /// The coin world's sections, as [`temper_sim_world::coin::World::new`] takes them.
    pub fn world(&self) -> WorldConfig {
        WorldConfig {
            gripper: self.gripper.clone(),
            coin: self.coin.clone(),
            arm: self.arm.clone(),
        }
    }

    /// Checks the configuration once, at load.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.gripper.validate()?;
        self.coin.validate()?;
        self.arm.validate()?;
        let s = &self.smart_camera;
        if s.mode == SmartCameraMode::Cycle && s.send_to.is_none() {
            return Err(ConfigError::NoDestination);
        }
        self.s0_rig.validate()?;
        if let Some(bus) = &self.servo_bus {
            // The emulated servos answer at once (a status within the host's reply timeout);
            // pacing them in wall time would need servos that move while polled.
            if self.realtime {
                return Err(ConfigError::RealtimeBus);
            }
            bus.validate(self.gripper.servo_ids)?;
        }
        if let Some(egm) = &self.egm {
            egm.validate(&self.arm)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(json: &str) -> Result<Config, serde_json::Error> {
        serde_json::from_str(json)
    }

    fn invalid(c: &Config) -> String {
        c.validate()
            .map_or_else(|e| e.to_string(), |()| String::new())
    }

    #[test]
    fn defaults_are_valid_and_fields_are_strict() {
        let c = Config::default();
        assert_eq!(c.validate(), Ok(()));
        let parsed = parse(
            r#"{"realtime":true,"smart_camera":{"bind":"127.0.0.1:9999","mode":"cycle","send_to":"127.0.0.1:9998"}}"#,
        )
        .expect("valid config");
        assert!(parsed.realtime);
        assert_eq!(parsed.smart_camera.mode, SmartCameraMode::Cycle);
        assert_eq!(parsed.smart_camera.cycle_s.get(), 2.0);
        assert_eq!(parsed.validate(), Ok(()));
        assert!(parse(r#"{"coin":{"diametr_mm":[1,2]}}"#).is_err());
        assert!(parse(r#"{"smart_camera":{"mode":"push"}}"#).is_err());
    }

    #[test]
    fn a_bad_cycle_is_refused_at_parse_naming_the_bound() {
        assert_eq!(
            temper_protocol::seconds::out_of_bounds_accepted::<Config>(&["smart_camera.cycle_s"]),
            Vec::<String>::new()
        );
        let c = parse(r#"{"smart_camera":{"cycle_s":0.5}}"#).expect("valid config");
        assert_eq!(c.smart_camera.cycle_s.get(), 0.5);
    }

    #[test]
    fn bad_values_are_named() {
        let mut c = Config::default();
        c.coin.diameter_mm = [30.0, 20.0];
        assert!(invalid(&c).contains("coin.diameter_mm"));
        c = Config::default();
        c.smart_camera.mode = SmartCameraMode::Cycle;
        assert!(invalid(&c).contains("send_to"));
        c = Config::default();
        c.gripper.fingers[1].closed = 900;
        assert!(invalid(&c).contains("finger 2"));
        c = Config::default();
        c.arm.speed_m_s = 0.0;
        assert!(invalid(&c).contains("arm.speed_m_s"));
        c = Config::default();
        c.gripper.servo_ids = [1, 7];
        assert!(invalid(&c).contains("S0 Cyton gripper"));
        c = Config::default();
        c.s0_rig.holding_load = 0;
        assert!(invalid(&c).contains("s0_rig.holding_load"));
        c = Config::default();
        c.servo_bus = Some(ServoBusConfig::default());
        assert_eq!(c.validate(), Ok(()));
        c.realtime = true;
        assert!(invalid(&c).contains("realtime"));
        c.realtime = false;
        c.gripper.servo_ids = [3, 4];
        c.servo_bus = Some(
            serde_json::from_str(r#"{"faults":[{"id":1,"kind":"stuck"}]}"#).expect("servo_bus"),
        );
        assert!(invalid(&c).contains("no emulated servo has id 1"));
        c = Config::default();
        c.egm = Some(serde_json::from_str(r#"{"sensor":"127.0.0.1:6510"}"#).expect("egm"));
        assert_eq!(c.validate(), Ok(()));
        c.egm = Some(serde_json::from_str(r#"{"sensor":"robot"}"#).expect("egm"));
        assert!(invalid(&c).contains("`egm.sensor`"));
        c.egm = Some(
            serde_json::from_str(
                r#"{"sensor":"127.0.0.1:1","controller":{"faults":[{"kind":"e-stop","motion":0}]}}"#,
            )
            .expect("egm"),
        );
        assert!(
            invalid(&c).contains("needs `motion` ≥ 1"),
            "{}",
            invalid(&c)
        );
        assert!(parse(r#"{"egm":{"sensor":"127.0.0.1:1","controller":{"faults":[{"kind":"meteor","motion":1}]}}}"#).is_err());
    }
}
