//! The arm driver's configuration, validated once at load.

use std::time::Duration;

use serde::{Deserialize, Serialize};
use temper_protocol::Seconds;
use temper_protocol::arm::ArmMotion;

use crate::coin::egm::EgmArmConfig;
use crate::coin::envelope::{Envelope, EnvelopeError};
use crate::coin::geometry::RigGeometry;
use crate::coin::planner::{Irb140Tool, Planner, Poses};
use crate::graspability::dynamixel::ArmDynamixel;
use crate::graspability::motion::{MotionConfig, MotionConfigError};

/// Which arm the driver moves.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// The simulator's arm bus.
    #[default]
    Sim,
    /// S0's Cyton on a Dynamixel bus ([`crate::DynamixelJoints`], `graspability` mode only:
    /// S1's ABB arm has no Dynamixel bus), configured by `dynamixel`.
    Dynamixel,
    /// S1's ABB IRB 140 over Externally Guided Motion ([`crate::EgmArm`], `coin` mode only),
    /// configured by `egm`.
    AbbEgm,
}

/// Which rig the driver serves: the goals it answers and the arm it moves.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// S1 coin grasping: `arm/goal` → `arm/status` on the simulator's arm bus.
    #[default]
    Coin,
    /// S0 graspability: `arm/s0_goal` → `arm/s0_status` with the Cyton on the simulator's tool
    /// link.
    Graspability,
}

/// The arm driver's configuration (JSON from `--config`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The rig kind: S1 `coin` or S0 `graspability`.
    pub mode: Mode,
    /// The backend.
    pub backend: Backend,
    /// The safety envelope in the base frame.
    pub envelope: Envelope,
    /// Camera frame → base frame.
    pub geometry: RigGeometry,
    /// Home, away and over-target poses.
    pub poses: Poses,
    /// S1: the tool on the IRB 140 (every goal's axes, on either backend).
    pub tool: Irb140Tool,
    /// S1: the IRB 140's EGM link (`backend = "abb-egm"`).
    pub egm: EgmArmConfig,
    /// How long to wait at start for the backend (the simulator) to appear, s.
    pub connect_timeout_s: Seconds,
    /// How long one motion may take before it is a fault, s.
    pub reply_timeout_s: Seconds,
    /// Largest distance between goal and reached position before it is a fault, m.
    pub reach_tolerance_m: f32,
    /// \[I\] S0: largest angle between the commanded and the reached tool orientation before
    /// it is a fault, degrees.
    pub orientation_tolerance_deg: f64,
    /// S0 motion settings (used in `graspability` mode).
    pub motion: MotionConfig,
    /// The Cyton's Dynamixel bus (`backend = "dynamixel"`); in `graspability` mode its joint
    /// mapping is also the joint grid every goal is snapped onto, on either backend.
    pub dynamixel: ArmDynamixel,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            mode: Mode::Coin,
            backend: Backend::Sim,
            envelope: Envelope::default(),
            geometry: RigGeometry::default(),
            poses: Poses::default(),
            tool: Irb140Tool::default(),
            egm: EgmArmConfig::default(),
            connect_timeout_s: Seconds::lit(10.0),
            reply_timeout_s: Seconds::lit(10.0),
            reach_tolerance_m: 0.005,
            orientation_tolerance_deg: 1.0,
            motion: MotionConfig::default(),
            dynamixel: ArmDynamixel::default(),
        }
    }
}

/// A [`Config`] after validation.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The rig kind.
    pub mode: Mode,
    /// The backend.
    pub backend: Backend,
    /// Envelope, geometry and poses.
    pub planner: Planner,
    /// Wait for the backend at start.
    pub connect_timeout: Duration,
    /// Wait for one motion.
    pub reply_timeout: Duration,
    /// Goal-to-reached tolerance, m.
    pub reach_tolerance_m: f32,
    /// S0 commanded-to-reached orientation tolerance, rad.
    pub orientation_tolerance_rad: f64,
    /// S0 motion settings, validated.
    pub motion: MotionConfig,
    /// The Cyton's Dynamixel bus, validated in `graspability` mode.
    pub dynamixel: ArmDynamixel,
    /// The IRB 140's EGM link, validated with `backend = "abb-egm"`.
    pub egm: EgmArmConfig,
}

/// A configuration value that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The envelope itself is unusable.
    #[error("`envelope`: {0}")]
    Envelope(String),
    /// A value is not finite.
    #[error("`{0}` must be finite")]
    NotFinite(&'static str),
    /// A fixed pose lies outside the envelope.
    #[error("`poses.{pose}` is unusable: {source}")]
    Pose {
        /// Which pose.
        pose: &'static str,
        /// Why.
        source: EnvelopeError,
    },
    /// The S0 motion settings are unusable.
    #[error("`motion.{}`: {}", .0.field, .0.problem)]
    Motion(MotionConfigError),
    /// The Dynamixel backend is unusable (or asked for in `coin` mode).
    #[error("`dynamixel`: {0}")]
    Dynamixel(String),
    /// The EGM backend or the IRB 140's tool is unusable (or EGM asked for in S0).
    #[error("{0}")]
    Egm(String),
    /// A tolerance is not positive.
    #[error("`{field}` = {value} must be a positive number")]
    NotPositive {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
}

impl Config {
    /// Checks every field; home and away must lie inside the envelope.
    pub fn validate(&self) -> Result<Settings, ConfigError> {
        if let Some(p) = self.envelope.problem() {
            return Err(ConfigError::Envelope(p));
        }
        if self
            .geometry
            .camera_origin_in_base_m
            .iter()
            .any(|v| !v.is_finite())
        {
            return Err(ConfigError::NotFinite("geometry.camera_origin_in_base_m"));
        }
        if !self.poses.over_target_height_m.is_finite() {
            return Err(ConfigError::NotFinite("poses.over_target_height_m"));
        }
        if let Some(p) = self.tool.problem() {
            return Err(ConfigError::Egm(format!("`tool`: {p}")));
        }
        let planner = Planner {
            envelope: self.envelope,
            geometry: self.geometry,
            poses: self.poses,
            tool: self.tool,
        };
        for (pose, motion) in [("home_m", ArmMotion::Home), ("away_m", ArmMotion::Away)] {
            let goal = planner
                .plan(motion, [0.0; 2])
                .map_err(|source| ConfigError::Pose { pose, source })?;
            if self.mode == Mode::Coin
                && let Err(e) = planner.tool.goal(goal)
            {
                return Err(ConfigError::Egm(format!("`poses.{pose}` is unusable: {e}")));
            }
        }
        let tol = self.reach_tolerance_m;
        if !(tol.is_finite() && tol > 0.0) {
            return Err(ConfigError::NotPositive {
                field: "reach_tolerance_m",
                value: f64::from(tol),
            });
        }
        let deg = self.orientation_tolerance_deg;
        if !(deg.is_finite() && deg > 0.0) {
            return Err(ConfigError::NotPositive {
                field: "orientation_tolerance_deg",
                value: deg,
            });
        }
        self.motion.validate().map_err(ConfigError::Motion)?;
        if self.backend == Backend::Dynamixel && self.mode != Mode::Graspability {
            return Err(ConfigError::Dynamixel(
                "drives S0's Cyton (mode `graspability`); S1's ABB arm has no Dynamixel bus".into(),
            ));
        }
        if self.backend == Backend::AbbEgm {
            if self.mode != Mode::Coin {
                return Err(ConfigError::Egm(
                    "`backend = \"abb-egm\"` drives S1's IRB 140 (mode `coin`); S0's Cyton is on a Dynamixel bus".into(),
                ));
            }
            if let Some(p) = self.egm.problem() {
                return Err(ConfigError::Egm(p));
            }
        }
        // S0 on either backend: the joint grid comes from this section.
        if self.mode == Mode::Graspability
            && let Some(p) = self.dynamixel.problem()
        {
            return Err(ConfigError::Dynamixel(p));
        }
        Ok(Settings {
            mode: self.mode,
            backend: self.backend,
            planner,
            connect_timeout: self.connect_timeout_s.duration(),
            reply_timeout: self.reply_timeout_s.duration(),
            reach_tolerance_m: tol,
            orientation_tolerance_rad: deg.to_radians(),
            motion: self.motion.clone(),
            dynamixel: self.dynamixel.clone(),
            egm: self.egm.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_json_is_strict() {
        let s = Config::default().validate().unwrap();
        assert_eq!((s.mode, s.backend), (Mode::Coin, Backend::Sim));
        assert_eq!(s.motion, MotionConfig::default());
        let c: Config = serde_json::from_str(
            r#"{"mode":"graspability","motion":{"lift_height_m":0.1},"reply_timeout_s":5}"#,
        )
        .unwrap();
        assert_eq!((c.mode, c.motion.lift_height_m), (Mode::Graspability, 0.1));
        assert!(serde_json::from_str::<Config>(r#"{"mode":"s0"}"#).is_err());
        // What the orchestrator writes (every field) reads back the same.
        let all = serde_json::to_string(&c).unwrap();
        assert_eq!(serde_json::from_str::<Config>(&all).unwrap(), c);
        assert_eq!(s.reply_timeout, Duration::from_secs(10));
        let c: Config = serde_json::from_str(
            r#"{"backend":"sim","envelope":{"x":[0.2,0.7]},"reply_timeout_s":2.5}"#,
        )
        .unwrap();
        assert_eq!(c.envelope.x, [0.2, 0.7]);
        assert_eq!(c.envelope.max_reach_m, 0.81);
        assert!(serde_json::from_str::<Config>(r#"{"backend":"ros"}"#).is_err());
        let c: Config = serde_json::from_str(
            r#"{"mode":"graspability","backend":"dynamixel","dynamixel":{"bus":{"port":"/dev/pts/3","baud":1000000}}}"#,
        )
        .unwrap();
        let s = c.validate().unwrap();
        assert_eq!(
            (s.dynamixel.bus.baud, s.dynamixel.joint_ids[6]),
            (1_000_000, 6)
        );
        let coin: Config = serde_json::from_str(r#"{"backend":"dynamixel"}"#).unwrap();
        assert!(
            coin.validate()
                .unwrap_err()
                .to_string()
                .contains("graspability")
        );
        let egm: Config = serde_json::from_str(
            r#"{"backend":"abb-egm","egm":{"bind":"127.0.0.1:6510","controller":"127.0.0.1"}}"#,
        )
        .unwrap();
        assert_eq!(egm.validate().unwrap().backend, Backend::AbbEgm);
        let s0_egm = Config {
            mode: Mode::Graspability,
            ..egm.clone()
        };
        assert!(
            s0_egm
                .validate()
                .unwrap_err()
                .to_string()
                .contains("S1's IRB 140")
        );
        let mut bad = egm.clone();
        bad.egm.controller = "robot".into();
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("`egm.controller`")
        );
        bad = egm;
        bad.egm.stream.tolerance_deg = -1.0;
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("tolerance_deg")
        );
        let e = serde_json::from_str::<Config>(r#"{"envelope":{"w":[0,1]}}"#).unwrap_err();
        assert!(e.to_string().contains("`w`"), "{e}");
    }

    #[test]
    fn rejects_unusable_values_by_name() {
        fn bad(f: impl Fn(&mut Config)) -> String {
            let mut c = Config::default();
            f(&mut c);
            c.validate().unwrap_err().to_string()
        }
        assert!(bad(|c| c.envelope.z = [0.8, 0.0]).starts_with("`envelope`: z limits"));
        let e = bad(|c| c.poses.home_m = [0.35, 0.0, 0.9]);
        assert!(
            e.starts_with("`poses.home_m` is unusable") && e.ends_with("z 0.900 > max 0.800"),
            "{e}"
        );
        assert!(bad(|c| c.poses.away_m[0] = f32::NAN).contains("poses.away_m"));
        assert!(bad(|c| c.poses.over_target_height_m = f32::NAN).contains("over_target_height_m"));
        assert!(
            bad(|c| c.geometry.camera_origin_in_base_m[1] = f32::INFINITY).contains("geometry")
        );
        assert!(bad(|c| c.reach_tolerance_m = -1.0).contains("reach_tolerance_m"));
        assert!(bad(|c| c.orientation_tolerance_deg = 0.0).contains("orientation_tolerance_deg"));
        assert_eq!(
            bad(|c| c.motion.lift_height_m = 0.0),
            "`motion.lift_height_m`: 0 must be a positive number"
        );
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
        let c: Config = serde_json::from_str(r#"{"motion":{"speeds":{"period_s":0.5}}}"#).unwrap();
        assert_eq!(c.motion.speeds.period_s, Seconds::lit(0.5));
        let e = serde_json::from_str::<Config>(r#"{"motion":{"speeds":{"period_s":1e20}}}"#)
            .unwrap_err();
        assert!(e.to_string().contains("beyond the bound"), "{e}");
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
