//! The S0 rig's own numbers around the grasp model: where the arm rests between trials and what
//! the Cyton gripper's servo reports while it holds an object.

use serde::{Deserialize, Serialize};
use temper_protocol::cyton::{self, Joints};

use super::grasp_config::GraspConfig;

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

impl RigConfig {
    /// Why this configuration cannot be used, naming the field, if so.
    pub fn problem(&self) -> Option<String> {
        if !cyton::within_limits(&self.home_joints) {
            return Some(format!(
                "`s0_rig.home_joints` {:?} is outside the Cyton's joint limits",
                self.home_joints
            ));
        }
        if !(1..=MAX_LOAD).contains(&self.holding_load) {
            return Some(format!(
                "`s0_rig.holding_load` must be in 1..={MAX_LOAD}, is {}",
                self.holding_load
            ));
        }
        if !self.tray_half_m.iter().all(|h| h.is_finite() && *h >= 0.05) {
            return Some(format!(
                "`s0_rig.tray_half_m` {:?} must be at least 0.05 m each (the object must fit)",
                self.tray_half_m
            ));
        }
        self.grasp.validate().err().map(|e| {
            format!(
                "`s0_rig.grasp.{}` = {} is outside {}",
                e.field, e.value, e.range
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_usable_and_bad_values_are_named() {
        assert_eq!(RigConfig::default().problem(), None);
        let home = cyton::fk(&RigConfig::default().home_joints)
            .translation
            .vector;
        assert!(
            (home.z - 0.255).abs() < 1e-3 && (home.x - 0.211).abs() < 1e-3,
            "{home}"
        );
        let mut c = RigConfig::default();
        c.home_joints[1] = 2.0;
        assert!(c.problem().unwrap().contains("s0_rig.home_joints"));
        c = RigConfig::default();
        c.holding_load = 0;
        assert!(c.problem().unwrap().contains("s0_rig.holding_load"));
        c.holding_load = 300;
        c.tray_half_m = [0.2, f64::NAN];
        assert!(c.problem().unwrap().contains("s0_rig.tray_half_m"));
        c = RigConfig::default();
        c.grasp.table_friction = -1.0;
        assert!(c.problem().unwrap().contains("s0_rig.grasp.table_friction"));
        let parsed: RigConfig = serde_json::from_str(r#"{"holding_load": 250}"#).unwrap();
        assert_eq!(parsed.holding_load, 250);
        assert_eq!(parsed.grasp, GraspConfig::default());
        assert!(serde_json::from_str::<RigConfig>(r#"{"home": [0, 0]}"#).is_err());
    }
}
