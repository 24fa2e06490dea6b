//! The S0 rig's numbers (the `s0_rig` section of the simulator's config): where the arm rests
//! between trials, what the Cyton gripper's servo reports while it holds an object, the tray,
//! and every \[I\] number of the grasp model, with its default (science §3.10:
//! calibration targets for a physically motivated model). The objects' own numbers
//! (shape, mass, friction against the pads) come from `temper_protocol::s0_world`.

use serde::{Deserialize, Serialize};
use temper_kinematics::cyton::{self, Joints};
use temper_protocol::s0_world::GRIPPER;

/// The grasp model's parameters.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GraspConfig {
    /// \[I\] Squeeze force of each pad, N (the Cyton's small gripper servo).
    pub grip_force_n: f64,
    /// \[I\] Pad friction varies by ±this fraction per trial (uniform), around the object's μ.
    pub friction_variation: f64,
    /// \[I\] Coulomb friction between an object and the table.
    pub table_friction: f64,
    /// \[I\] Tool position error, σ per axis of the tool frame, m (science §5.1: the Cyton's
    /// repeatability, 3 mm).
    pub position_sigma_m: f64,
    /// \[I\] Tool yaw error about the approach axis, σ, rad.
    pub yaw_sigma_rad: f64,
    /// \[I\] Overshoot of a side approach along its horizontal approach direction, mean, m: the
    /// long horizontal move at the edge of the arm's reach stops past its target.
    pub side_overshoot_m: f64,
    /// \[I\] Overshoot of a top-down approach (a short vertical descent), mean, m.
    pub top_down_overshoot_m: f64,
    /// \[I\] The closing line lies this far from the fingertips, m.
    pub contact_from_tip_m: f64,
    /// \[I\] The fingertips stop this far above the table when a grasp would go below it, m.
    pub table_clearance_m: f64,
    /// \[I\] Radius of the fingertips' rounded edge, m (at most half the 8 mm finger thickness):
    /// a pad landing on an object's top edge
    /// with at most this much overlap is deflected and shoves the object aside; more blocks it.
    pub tip_chamfer_m: f64,
    /// \[I\] Pad opening during the approach, m (the gripper opens fully).
    pub approach_opening_m: f64,
    /// \[I\] Finger speed when approaching or closing, m/s.
    pub finger_speed_mps: f64,
    /// \[I\] Coefficient of restitution of a finger striking an object.
    pub restitution: f64,
    /// \[I\] Rolling resistance coefficient of a rolling object on the table (calibrated so a
    /// struck ball rolls ≈ 12 cm, science §3.10).
    pub rolling_resistance: f64,
    /// \[I\] The ball's I/(m·r²): a thin hard shell (45 g for Ø 8 cm) is 2/3.
    pub ball_inertia_ratio: f64,
    /// \[I\] A lying pin rolling about its axis: I/(m·r²) of a solid of revolution ≈ 1/2.
    pub lying_inertia_ratio: f64,
    /// \[I\] Pads squeezing an upright object off its faces turn it until a face lies on a pad
    /// (the squeeze grasp of parallel jaws; matters for the cube, not for solids of revolution).
    pub squeeze_align: bool,
}

impl Default for GraspConfig {
    fn default() -> Self {
        Self {
            squeeze_align: true,
            grip_force_n: 3.0,
            friction_variation: 0.10,
            table_friction: 0.35,
            position_sigma_m: 0.003,
            yaw_sigma_rad: 0.02,
            side_overshoot_m: 0.008,
            top_down_overshoot_m: 0.0,
            contact_from_tip_m: 0.005,
            table_clearance_m: 0.002,
            tip_chamfer_m: 0.004,
            approach_opening_m: GRIPPER.max_aperture_m,
            finger_speed_mps: 0.1,
            restitution: 0.6,
            rolling_resistance: 0.002,
            ball_inertia_ratio: 2.0 / 3.0,
            lying_inertia_ratio: 0.5,
        }
    }
}

/// A configuration value is out of its physical range.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[error("grasp config: {field} = {value} is outside {range}")]
pub struct GraspConfigError {
    /// The field's name.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// The allowed range, in words.
    pub range: &'static str,
}

impl GraspConfig {
    /// Checks every field once, at load.
    pub fn validate(&self) -> Result<(), GraspConfigError> {
        let pos = |field, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(GraspConfigError {
                    field,
                    value,
                    range: "(0, ∞)",
                })
            }
        };
        let nonneg = |field, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(GraspConfigError {
                    field,
                    value,
                    range: "[0, ∞)",
                })
            }
        };
        pos("grip_force_n", self.grip_force_n)?;
        pos("table_friction", self.table_friction)?;
        pos("finger_speed_mps", self.finger_speed_mps)?;
        pos("rolling_resistance", self.rolling_resistance)?;
        pos("ball_inertia_ratio", self.ball_inertia_ratio)?;
        pos("lying_inertia_ratio", self.lying_inertia_ratio)?;
        nonneg("position_sigma_m", self.position_sigma_m)?;
        nonneg("yaw_sigma_rad", self.yaw_sigma_rad)?;
        nonneg("contact_from_tip_m", self.contact_from_tip_m)?;
        nonneg("table_clearance_m", self.table_clearance_m)?;
        nonneg("tip_chamfer_m", self.tip_chamfer_m)?;
        for (field, v) in [
            ("side_overshoot_m", self.side_overshoot_m),
            ("top_down_overshoot_m", self.top_down_overshoot_m),
        ] {
            if !v.is_finite() {
                return Err(GraspConfigError {
                    field,
                    value: v,
                    range: "finite",
                });
            }
        }
        if !(0.0..1.0).contains(&self.friction_variation) {
            return Err(GraspConfigError {
                field: "friction_variation",
                value: self.friction_variation,
                range: "[0, 1)",
            });
        }
        if !(0.0..=1.0).contains(&self.restitution) {
            return Err(GraspConfigError {
                field: "restitution",
                value: self.restitution,
                range: "[0, 1]",
            });
        }
        if !(self.approach_opening_m > 0.0 && self.approach_opening_m <= GRIPPER.max_aperture_m) {
            return Err(GraspConfigError {
                field: "approach_opening_m",
                value: self.approach_opening_m,
                range: "(0, max aperture]",
            });
        }
        Ok(())
    }
}

/// The S0 rig (JSON `s0_rig` of the simulator's config).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RigConfig {
    /// \[I\] The arm's home configuration, rad: every trial starts with the tool at its forward
    /// kinematics. The default is the arm driver's `home_joints` (tool 25.5 cm above the
    /// table, 21 cm in front of the base).
    pub home_joints: Joints,
    /// \[I\] Load the gripper servo reports while the fingers hold an object, counts (0 while
    /// they close freely or stand open).
    pub holding_load: u16,
    /// The grasp model.
    pub grasp: GraspConfig,
    /// \[I\] Half the inner size (x, y) of the tray the object stands in, centred on
    /// `PRESENT_AT`, m. Its rim stops an object that rolls or slides further, as the rimmed
    /// trays of a grasping lab do: a ball pushed hard stays in the camera's view.
    pub tray_half_m: [f64; 2],
}

impl Default for RigConfig {
    fn default() -> Self {
        Self {
            home_joints: [0.0, 0.0, 0.0, -1.5, 0.0, -1.5, 0.0],
            holding_load: 300,
            tray_half_m: [0.15, 0.15],
            grasp: GraspConfig::default(),
        }
    }
}

/// Largest load magnitude a Dynamixel reports (bits 0–9; bit 10 is the direction).
const MAX_LOAD: u16 = 1023;

/// An `s0_rig` value the simulator cannot run with, naming the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigConfigError {
    /// A home configuration outside the Cyton's joint limits.
    #[error("`s0_rig.home_joints` {0:?} is outside the Cyton's joint limits")]
    Home(Joints),
    /// A holding load no Dynamixel reports.
    #[error("`s0_rig.holding_load` must be in 1..={MAX_LOAD}, is {0}")]
    HoldingLoad(u16),
    /// A tray too small for the object.
    #[error("`s0_rig.tray_half_m` {0:?} must be at least 0.05 m each (the object must fit)")]
    Tray([f64; 2]),
    /// A grasp-model value out of its range.
    #[error("`s0_rig.grasp.{}` = {} is outside {}", .0.field, .0.value, .0.range)]
    Grasp(GraspConfigError),
}

impl RigConfig {
    /// Checks every field once, at load.
    pub fn validate(&self) -> Result<(), RigConfigError> {
        if !cyton::within_limits(&self.home_joints) {
            return Err(RigConfigError::Home(self.home_joints));
        }
        if !(1..=MAX_LOAD).contains(&self.holding_load) {
            return Err(RigConfigError::HoldingLoad(self.holding_load));
        }
        if !self.tray_half_m.iter().all(|h| h.is_finite() && *h >= 0.05) {
            return Err(RigConfigError::Tray(self.tray_half_m));
        }
        self.grasp.validate().map_err(RigConfigError::Grasp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_are_named() {
        assert_eq!(GraspConfig::default().validate(), Ok(()));
        let bad = GraspConfig {
            table_friction: -1.0,
            ..GraspConfig::default()
        };
        assert_eq!(bad.validate().map_err(|e| e.field), Err("table_friction"));
        let json = r#"{"grip_force_n": 2.0, "nonsense": 1}"#;
        assert!(
            serde_json::from_str::<GraspConfig>(json).is_err(),
            "unknown fields are refused"
        );
    }

    #[test]
    fn defaults_are_usable_and_bad_values_are_named() {
        assert_eq!(RigConfig::default().validate(), Ok(()));
        let home = cyton::fk(&RigConfig::default().home_joints)
            .translation
            .vector;
        assert!(
            (home.z - 0.255).abs() < 1e-3 && (home.x - 0.211).abs() < 1e-3,
            "{home}"
        );
        let mut c = RigConfig::default();
        c.home_joints[1] = 2.0;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("s0_rig.home_joints")
        );
        c = RigConfig::default();
        c.holding_load = 0;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("s0_rig.holding_load")
        );
        c.holding_load = 300;
        c.tray_half_m = [0.2, f64::NAN];
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("s0_rig.tray_half_m")
        );
        c = RigConfig::default();
        c.grasp.table_friction = -1.0;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("s0_rig.grasp.table_friction")
        );
        let parsed: RigConfig = serde_json::from_str(r#"{"holding_load": 250}"#).unwrap();
        assert_eq!(parsed.holding_load, 250);
        assert_eq!(parsed.grasp, GraspConfig::default());
        assert!(serde_json::from_str::<RigConfig>(r#"{"home": [0, 0]}"#).is_err());
    }
}
