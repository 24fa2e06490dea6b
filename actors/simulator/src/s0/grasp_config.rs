//! Every \[I\] number of the S0 grasp model, with its default (SPEC §3 "The simulated objects":
//! calibration targets for a physically motivated model). The objects' own numbers (shape,
//! mass, friction against the pads) come from `temper_protocol::s0_world`.

use serde::{Deserialize, Serialize};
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
    /// \[I\] Tool position error, σ per axis of the tool frame, m (SPEC §5: the Cyton's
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
    /// struck ball rolls ≈ 12 cm, SPEC §3).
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
#[derive(Debug, thiserror::Error, PartialEq)]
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
}
