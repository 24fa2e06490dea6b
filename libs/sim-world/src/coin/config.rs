//! The coin world's numbers (the `gripper`, `coin` and `arm` sections of the simulator's
//! config): every \[I\] value of S1's coin physics, with its default, checked once at load.

use serde::{Deserialize, Serialize};
use temper_kinematics::cyton;

/// Steps of finger travel (S1: 25 positions per finger, 0..=24).
pub const STEPS: u8 = 24;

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
    /// Simulated seconds per step of the largest move of a write (science §4.5: ≈ 0.21 s).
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

/// The coin: where it lies, how big it is, and how the fingers pick it (science §4.5).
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
    /// Extraction probability of perfectly synchronous fingers (the 0.9 of science §4.5).
    pub p_success: f64,
    /// Asynchrony scale of `P = p_success · exp(−A / this)` (the 4 of science §4.5), steps.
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

/// The coin world's three sections, as [`super::World::new`] takes them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WorldConfig {
    /// The two finger servos.
    pub gripper: GripperConfig,
    /// The coin and its contact with the fingers.
    pub coin: CoinConfig,
    /// The arm and the rig geometry.
    pub arm: ArmConfig,
}

/// A coin-world value the simulator cannot run with, naming the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoinConfigError {
    /// Both fingers on one bus id.
    #[error("`gripper.servo_ids` must differ, are {0:?}")]
    SameServoIds([u8; 2]),
    /// A finger on the Cyton gripper's bus id.
    #[error("`gripper.servo_ids` {ids:?} must not use {cyton}: the S0 Cyton gripper answers there")]
    CytonServoId {
        /// The configured ids.
        ids: [u8; 2],
        /// The Cyton gripper's id.
        cyton: u8,
    },
    /// A finger that does not close (or no step size).
    #[error("finger {0}: open must be above closed and step_counts > 0")]
    NoTravel(usize),
    /// A finger's travel is not [`STEPS`] steps.
    #[error("finger {finger}: travel of {travel} counts is not {STEPS} steps")]
    Steps {
        /// The finger, 1 or 2.
        finger: usize,
        /// Its travel, counts.
        travel: u32,
    },
    /// A finger's open count beyond the servo's range.
    #[error("finger {0}: open beyond 4095")]
    OpenBeyondRange(usize),
    /// A negative or non-finite step time.
    #[error("`gripper.seconds_per_step` must be ≥ 0")]
    SecondsPerStep,
    /// A negative or non-finite half-width of the coin's region.
    #[error("`coin.region_half_mm` must be ≥ 0, is {0:?}")]
    Region([f64; 2]),
    /// A range that is not `[lo, hi]` with `min ≤ lo ≤ hi`.
    #[error("`{field}` must be an ordered range [lo, hi] with lo ≥ {min}, is {range:?}")]
    Range {
        /// The field.
        field: &'static str,
        /// Its value.
        range: [f64; 2],
        /// The least `lo` allowed.
        min: f64,
    },
    /// A value that must be positive is not.
    #[error("`{field}` must be a positive number, is {value}")]
    NotPositive {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A probability outside [0, 1].
    #[error("`coin.p_success` must be in [0, 1], is {0}")]
    Probability(f64),
    /// A position with a NaN or infinite coordinate.
    #[error("`arm` positions must be finite")]
    Positions,
}

fn positive(field: &'static str, value: f64) -> Result<(), CoinConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(CoinConfigError::NotPositive { field, value })
    }
}

fn range(field: &'static str, range: [f64; 2], min: f64) -> Result<(), CoinConfigError> {
    if range.iter().all(|v| v.is_finite()) && min <= range[0] && range[0] <= range[1] {
        Ok(())
    } else {
        Err(CoinConfigError::Range { field, range, min })
    }
}

impl GripperConfig {
    /// Checks the finger servos once, at load.
    pub fn validate(&self) -> Result<(), CoinConfigError> {
        let ids = self.servo_ids;
        if ids[0] == ids[1] {
            return Err(CoinConfigError::SameServoIds(ids));
        }
        if ids.contains(&cyton::GRIPPER_SERVO_ID) {
            return Err(CoinConfigError::CytonServoId {
                ids,
                cyton: cyton::GRIPPER_SERVO_ID,
            });
        }
        let step = u32::from(self.step_counts);
        for (k, f) in self.fingers.iter().enumerate() {
            if !(f.open > f.closed && step > 0) {
                return Err(CoinConfigError::NoTravel(k + 1));
            }
            let travel = u32::from(f.open - f.closed);
            if (travel + step / 2) / step != u32::from(STEPS) {
                return Err(CoinConfigError::Steps {
                    finger: k + 1,
                    travel,
                });
            }
            if f.open > 4095 {
                return Err(CoinConfigError::OpenBeyondRange(k + 1));
            }
        }
        if !(self.seconds_per_step.is_finite() && self.seconds_per_step >= 0.0) {
            return Err(CoinConfigError::SecondsPerStep);
        }
        Ok(())
    }
}

impl CoinConfig {
    /// Checks the coin's numbers once, at load.
    pub fn validate(&self) -> Result<(), CoinConfigError> {
        if !self
            .region_half_mm
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0)
        {
            return Err(CoinConfigError::Region(self.region_half_mm));
        }
        range("coin.diameter_mm", self.diameter_mm, f64::MIN_POSITIVE)?;
        range("coin.slip_mm", self.slip_mm, 0.0)?;
        positive("coin.contact_mm_per_step", self.contact_mm_per_step)?;
        positive("coin.asynchrony_scale", self.asynchrony_scale)?;
        if !(0.0..=1.0).contains(&self.p_success) {
            return Err(CoinConfigError::Probability(self.p_success));
        }
        positive("coin.grasp_radius_mm", self.grasp_radius_mm)?;
        positive("coin.grasp_max_height_m", self.grasp_max_height_m)
    }
}

impl ArmConfig {
    /// Checks the arm's numbers once, at load.
    pub fn validate(&self) -> Result<(), CoinConfigError> {
        positive("arm.speed_m_s", self.speed_m_s)?;
        positive("arm.occlusion_radius_mm", self.occlusion_radius_mm)?;
        positive("arm.occlusion_max_height_m", self.occlusion_max_height_m)?;
        let finite = self
            .camera_origin_m
            .iter()
            .chain(&self.initial_tool_m)
            .all(|v| v.is_finite());
        if finite {
            Ok(())
        } else {
            Err(CoinConfigError::Positions)
        }
    }
}

impl WorldConfig {
    /// Checks the three sections once, at load: the gripper, then the coin, then the arm.
    pub fn validate(&self) -> Result<(), CoinConfigError> {
        self.gripper.validate()?;
        self.coin.validate()?;
        self.arm.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_fields_are_strict() {
        assert_eq!(WorldConfig::default().validate(), Ok(()));
        let coin: CoinConfig = serde_json::from_str(r#"{"p_success":0.5}"#).unwrap();
        assert_eq!(coin.p_success, 0.5);
        assert_eq!(coin.diameter_mm, CoinConfig::default().diameter_mm);
        assert!(serde_json::from_str::<CoinConfig>(r#"{"diametr_mm":[1,2]}"#).is_err());
        assert!(serde_json::from_str::<FingerLimits>(r#"{"open":1}"#).is_err());
    }

    #[test]
    fn bad_values_are_named() {
        let bad = |f: &dyn Fn(&mut WorldConfig)| {
            let mut c = WorldConfig::default();
            f(&mut c);
            c.validate().unwrap_err().to_string()
        };
        assert!(bad(&|c| c.coin.diameter_mm = [30.0, 20.0]).contains("coin.diameter_mm"));
        assert!(bad(&|c| c.coin.slip_mm = [-1.0, 2.0]).contains("coin.slip_mm"));
        assert!(bad(&|c| c.gripper.fingers[1].closed = 900).contains("finger 2"));
        assert!(bad(&|c| c.gripper.servo_ids = [2, 2]).contains("must differ"));
        assert!(bad(&|c| c.arm.speed_m_s = 0.0).contains("arm.speed_m_s"));
        assert!(bad(&|c| c.arm.initial_tool_m[2] = f64::NAN).contains("`arm` positions"));
        assert!(bad(&|c| c.gripper.servo_ids = [1, 7]).contains("S0 Cyton gripper"));
        assert!(bad(&|c| c.coin.p_success = 1.5).contains("coin.p_success"));
        assert!(bad(&|c| c.gripper.seconds_per_step = -1.0).contains("seconds_per_step"));
    }
}
