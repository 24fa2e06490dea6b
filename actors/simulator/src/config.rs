//! The simulator's configuration: every \[I\] number of the coin world and the S0 rig, with its
//! default.

use serde::{Deserialize, Serialize};
use temper_protocol::cyton;

/// Steps of finger travel (S1: 25 positions per finger, 0..=24).
pub const STEPS: u8 = 24;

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
    pub present: crate::s0::PresentConfig,
    /// The S0 rig: the arm's home, the Cyton gripper's servo, the grasp model.
    pub s0_rig: crate::s0::RigConfig,
    /// Emulator mode: the rig's servos also as a wire-level Dynamixel bus on a pty.
    pub servo_bus: Option<crate::ServoBusConfig>,
}

/// One finger servo's travel and loads, raw Dynamixel counts (S1 Table II).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct FingerLimits {
    /// Position when fully open (i = 0).
    pub open: u16,
    /// Position when fully closed (i = 24); closing decreases the count.
    pub closed: u16,
    /// Load reported at the closed limit.
    pub close_load: u16,
}

/// The gripper's two servos on the simulated bus.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GripperConfig {
    /// Bus ids of finger 1 (the nail finger) and finger 2.
    pub servo_ids: [u8; 2],
    /// Travel and loads of finger 1 and finger 2 (S1 Table II).
    pub fingers: [FingerLimits; 2],
    /// Counts per step (S1 Table I: 50).
    pub step_counts: u16,
    /// Simulated seconds per step of the largest move of a write (SPEC §4: ≈ 0.21 s).
    pub seconds_per_step: f64,
    /// Load above the close load that a finger blocked by the coin reports.
    pub blocked_load_extra: u16,
}

impl Default for GripperConfig {
    fn default() -> Self {
        Self {
            servo_ids: [1, 2],
            fingers: [
                FingerLimits {
                    open: 2000,
                    closed: 800,
                    close_load: 140,
                },
                FingerLimits {
                    open: 1850,
                    closed: 650,
                    close_load: 380,
                },
            ],
            step_counts: 50,
            seconds_per_step: 0.21,
            blocked_load_extra: 20,
        }
    }
}

/// The coin: where it lies, how big it is, and how the fingers pick it (SPEC §4 "Coin physics").
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CoinConfig {
    /// Half-widths of the region of the coin's centre around the camera origin (x, y), mm.
    pub region_half_mm: [f64; 2],
    /// Range of the coin diameter, mm (Table IV area filter 500–800 mm² → 25.2–31.9 mm).
    pub diameter_mm: [f64; 2],
    /// Coin diameter per step of earlier contact: `i_c = 24 − round(d / this) + jitter`.
    pub contact_mm_per_step: f64,
    /// The seeded jitter of the contact index is uniform in `−this..=this` steps.
    pub contact_jitter_steps: u8,
    /// A finger reaching the coin more than this many steps ahead of the other is blocked.
    pub block_lead: u8,
    /// Extraction probability of perfectly synchronous fingers (the 0.9 of SPEC §4).
    pub p_success: f64,
    /// Asynchrony scale of `P = p_success · exp(−A / this)` (the 4 of SPEC §4), steps.
    pub asynchrony_scale: f64,
    /// Range of the seeded distance a coin slips when an extraction fails, mm.
    pub slip_mm: [f64; 2],
    /// The fingers touch the coin only when the tool is over it (else they close on air).
    pub require_tool_over_coin: bool,
    /// The tool is over the coin within this horizontal distance, mm.
    pub grasp_radius_mm: f64,
    /// ... and below this height above the table, m.
    pub grasp_max_height_m: f64,
}

impl Default for CoinConfig {
    fn default() -> Self {
        Self {
            region_half_mm: [60.0, 60.0],
            diameter_mm: [25.2, 31.9],
            contact_mm_per_step: 4.0,
            contact_jitter_steps: 1,
            block_lead: 8,
            p_success: 0.9,
            asynchrony_scale: 4.0,
            slip_mm: [2.0, 6.0],
            require_tool_over_coin: true,
            grasp_radius_mm: 20.0,
            grasp_max_height_m: 0.3,
        }
    }
}

/// The arm (S1's ABB IRB 140) and where the camera frame sits in its base frame.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ArmConfig {
    /// Tool speed, m/s.
    pub speed_m_s: f64,
    /// The camera frame's origin (on the table) in the arm's base frame, m; the camera's x, y
    /// axes are the base's x, y.
    pub camera_origin_m: [f64; 3],
    /// Where the tool is when the simulator starts, base frame, m.
    pub initial_tool_m: [f64; 3],
    /// The tool hides the coin from the camera within this horizontal distance, mm ...
    pub occlusion_radius_mm: f64,
    /// ... when it is lower than this above the table, m.
    pub occlusion_max_height_m: f64,
}

impl Default for ArmConfig {
    fn default() -> Self {
        Self {
            speed_m_s: 0.5,
            camera_origin_m: [0.5, 0.0, 0.0],
            initial_tool_m: [0.5, 0.0, 0.6],
            occlusion_radius_mm: 80.0,
            occlusion_max_height_m: 0.3,
        }
    }
}

/// When the smart camera sends a reading.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SmartCameraMode {
    /// One reading in reply to each trigger datagram.
    #[default]
    OnRequest,
    /// A reading every `cycle_s` to `send_to` (the paper's 2 s state machine).
    Cycle,
}

/// The simulated UDP smart camera (SPEC §4 "Smart camera (UDP)").
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SmartCameraConfig {
    /// The address to bind, e.g. `127.0.0.1:0` (port 0: any free port).
    pub bind: String,
    /// On request or cyclic.
    pub mode: SmartCameraMode,
    /// Period of the cyclic mode, s.
    pub cycle_s: f64,
    /// Destination of the cyclic mode.
    pub send_to: Option<String>,
}

impl Default for SmartCameraConfig {
    fn default() -> Self {
        Self {
            bind: "127.0.0.1:0".into(),
            mode: SmartCameraMode::OnRequest,
            cycle_s: 2.0,
            send_to: None,
        }
    }
}

/// A configuration the simulator cannot run with.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid simulator configuration: {0}")]
pub struct ConfigError(pub String);

fn check(ok: bool, what: impl FnOnce() -> String) -> Result<(), ConfigError> {
    if ok { Ok(()) } else { Err(ConfigError(what())) }
}

fn positive(name: &str, v: f64) -> Result<(), ConfigError> {
    check(v.is_finite() && v > 0.0, || {
        format!("`{name}` must be a positive number, is {v}")
    })
}

fn range(name: &str, r: [f64; 2], min: f64) -> Result<(), ConfigError> {
    check(
        r.iter().all(|v| v.is_finite()) && min <= r[0] && r[0] <= r[1],
        || format!("`{name}` must be an ordered range [lo, hi] with lo ≥ {min}, is {r:?}"),
    )
}

impl Config {
    /// Checks the configuration once, at load.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let g = &self.gripper;
        check(g.servo_ids[0] != g.servo_ids[1], || {
            format!("`gripper.servo_ids` must differ, are {:?}", g.servo_ids)
        })?;
        check(!g.servo_ids.contains(&cyton::GRIPPER_SERVO_ID), || {
            format!(
                "`gripper.servo_ids` {:?} must not use {}: the S0 Cyton gripper answers there",
                g.servo_ids,
                cyton::GRIPPER_SERVO_ID
            )
        })?;
        let step = u32::from(g.step_counts);
        for (k, f) in g.fingers.iter().enumerate() {
            check(f.open > f.closed && step > 0, || {
                format!(
                    "finger {}: open must be above closed and step_counts > 0",
                    k + 1
                )
            })?;
            let travel = u32::from(f.open - f.closed);
            check((travel + step / 2) / step == u32::from(STEPS), || {
                format!(
                    "finger {}: travel of {travel} counts is not {STEPS} steps",
                    k + 1
                )
            })?;
            check(f.open <= 4095, || {
                format!("finger {}: open beyond 4095", k + 1)
            })?;
        }
        check(
            g.seconds_per_step.is_finite() && g.seconds_per_step >= 0.0,
            || "`gripper.seconds_per_step` must be ≥ 0".into(),
        )?;
        let c = &self.coin;
        check(
            c.region_half_mm.iter().all(|v| v.is_finite() && *v >= 0.0),
            || {
                format!(
                    "`coin.region_half_mm` must be ≥ 0, is {:?}",
                    c.region_half_mm
                )
            },
        )?;
        range("coin.diameter_mm", c.diameter_mm, f64::MIN_POSITIVE)?;
        range("coin.slip_mm", c.slip_mm, 0.0)?;
        positive("coin.contact_mm_per_step", c.contact_mm_per_step)?;
        positive("coin.asynchrony_scale", c.asynchrony_scale)?;
        check((0.0..=1.0).contains(&c.p_success), || {
            format!("`coin.p_success` must be in [0, 1], is {}", c.p_success)
        })?;
        positive("coin.grasp_radius_mm", c.grasp_radius_mm)?;
        positive("coin.grasp_max_height_m", c.grasp_max_height_m)?;
        let a = &self.arm;
        positive("arm.speed_m_s", a.speed_m_s)?;
        positive("arm.occlusion_radius_mm", a.occlusion_radius_mm)?;
        positive("arm.occlusion_max_height_m", a.occlusion_max_height_m)?;
        check(
            a.camera_origin_m
                .iter()
                .chain(&a.initial_tool_m)
                .all(|v| v.is_finite()),
            || "`arm` positions must be finite".into(),
        )?;
        let s = &self.smart_camera;
        positive("smart_camera.cycle_s", s.cycle_s)?;
        check(
            s.mode == SmartCameraMode::OnRequest || s.send_to.is_some(),
            || "`smart_camera.send_to` is required in cycle mode".into(),
        )?;
        if let Some(p) = self.s0_rig.problem() {
            return Err(ConfigError(p));
        }
        if let Some(bus) = &self.servo_bus {
            // The emulated servos answer at once (a status within the host's reply timeout);
            // pacing them in wall time would need servos that move while polled.
            check(!self.realtime, || {
                "`servo_bus` cannot run with `realtime`: the emulated servos answer at once".into()
            })?;
            if let Some(p) = bus.problem(g.servo_ids) {
                return Err(ConfigError(p));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_fields_are_strict() {
        let c = Config::default();
        assert_eq!(c.validate(), Ok(()));
        let parsed: Config = serde_json::from_str(
            r#"{"realtime":true,"smart_camera":{"bind":"127.0.0.1:9999","mode":"cycle","send_to":"127.0.0.1:9998"}}"#,
        )
        .expect("valid config");
        assert!(parsed.realtime);
        assert_eq!(parsed.smart_camera.mode, SmartCameraMode::Cycle);
        assert_eq!(parsed.smart_camera.cycle_s, 2.0);
        assert_eq!(parsed.validate(), Ok(()));
        assert!(serde_json::from_str::<Config>(r#"{"coin":{"diametr_mm":[1,2]}}"#).is_err());
        assert!(serde_json::from_str::<Config>(r#"{"smart_camera":{"mode":"push"}}"#).is_err());
    }

    #[test]
    fn bad_values_are_named() {
        let mut c = Config::default();
        c.coin.diameter_mm = [30.0, 20.0];
        assert!(c.validate().unwrap_err().0.contains("coin.diameter_mm"));
        c = Config::default();
        c.smart_camera.mode = SmartCameraMode::Cycle;
        assert!(c.validate().unwrap_err().0.contains("send_to"));
        c = Config::default();
        c.gripper.fingers[1].closed = 900;
        assert!(c.validate().unwrap_err().0.contains("finger 2"));
        c = Config::default();
        c.arm.speed_m_s = 0.0;
        assert!(c.validate().unwrap_err().0.contains("arm.speed_m_s"));
        c = Config::default();
        c.gripper.servo_ids = [1, 7];
        assert!(c.validate().unwrap_err().0.contains("S0 Cyton gripper"));
        c = Config::default();
        c.s0_rig.holding_load = 0;
        assert!(c.validate().unwrap_err().0.contains("s0_rig.holding_load"));
        c = Config::default();
        c.servo_bus = Some(crate::ServoBusConfig::default());
        assert_eq!(c.validate(), Ok(()));
        c.realtime = true;
        assert!(c.validate().unwrap_err().0.contains("realtime"));
        c.realtime = false;
        c.gripper.servo_ids = [3, 4];
        c.servo_bus = serde_json::from_str(r#"{"faults":[{"id":1,"kind":"stuck"}]}"#).ok();
        assert!(
            c.validate()
                .unwrap_err()
                .0
                .contains("no emulated servo has id 1")
        );
    }
}
