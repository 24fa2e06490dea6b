//! The S0 motion settings of the arm driver: clearances, lift, speeds, workspace, IK.

use serde::{Deserialize, Serialize};
use temper_kinematics::cyton::{self, IkOptions, Joints};

use crate::graspability::approach::PoseDistances;
use crate::graspability::trajectory::SpeedLimits;
use crate::graspability::workspace::Workspace;

/// S0 motion settings (part of the arm driver's JSON config), with science §3.11's defaults.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MotionConfig {
    /// \[I\] Pre-grasp distance back from the grasp along the approach, m.
    pub pre_grasp_clearance_m: f64,
    /// \[I\] Lift height above the grasp, m.
    pub lift_height_m: f64,
    /// \[I\] Retreat distance back from the lift along the approach, m.
    pub retreat_m: f64,
    /// \[I\] How far below a grasp pair the fingers close, m (they hold the faces below the
    /// outline the pair lies on).
    pub grasp_depth_m: f64,
    /// \[I\] The lowest closing line the depth may give, m above the table (the fingertips
    /// reach 14 mm below it: this keeps them 6 mm over the table).
    pub min_grasp_height_m: f64,
    /// \[I\] Spacing of the IK waypoints on the straight approach, lift and retreat, m.
    pub path_step_m: f64,
    /// \[I\] Largest joint change between the workspace checks of a free joint-space move, rad.
    pub sweep_step_rad: f64,
    /// \[I\] Largest disagreement between a pair's φ and its p1→p2 direction, degrees.
    pub phi_tolerance_deg: f64,
    /// \[I\] The home configuration, rad: tool 25 cm above the table, 21 cm in front of the
    /// base, pointing (8° off) down, clear of the camera's view of the object.
    pub home_joints: Joints,
    /// Joint and tool speed limits and the waypoint period.
    pub speeds: SpeedLimits,
    /// The workspace envelope.
    pub workspace: Workspace,
    /// Inverse kinematics settings.
    pub ik: IkOptions,
}

impl Default for MotionConfig {
    fn default() -> Self {
        Self {
            pre_grasp_clearance_m: 0.06,
            lift_height_m: 0.08,
            retreat_m: 0.06,
            grasp_depth_m: 0.015,
            min_grasp_height_m: 0.02,
            path_step_m: 0.01,
            sweep_step_rad: 0.05,
            phi_tolerance_deg: 1.0,
            home_joints: [0.0, 0.0, 0.0, -1.5, 0.0, -1.5, 0.0],
            speeds: SpeedLimits::default(),
            workspace: Workspace::default(),
            ik: IkOptions::default(),
        }
    }
}

/// A [`MotionConfig`] value that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{field}`: {problem}")]
pub struct MotionConfigError {
    /// The field.
    pub field: &'static str,
    /// What is wrong with it.
    pub problem: String,
}

impl MotionConfig {
    /// The pose distances of [`crate::graspability::approach::grasp_poses`].
    pub fn distances(&self) -> PoseDistances {
        PoseDistances {
            clearance_m: self.pre_grasp_clearance_m,
            lift_m: self.lift_height_m,
            retreat_m: self.retreat_m,
            depth_m: self.grasp_depth_m,
            min_height_m: self.min_grasp_height_m,
        }
    }

    /// Checks every field once at load; home must be within the joint limits and the workspace.
    pub fn validate(&self) -> Result<(), MotionConfigError> {
        let bad = |field, problem: String| Err(MotionConfigError { field, problem });
        for (field, v, zero_ok) in [
            ("pre_grasp_clearance_m", self.pre_grasp_clearance_m, false),
            ("lift_height_m", self.lift_height_m, false),
            ("retreat_m", self.retreat_m, true),
            ("grasp_depth_m", self.grasp_depth_m, true),
            ("min_grasp_height_m", self.min_grasp_height_m, true),
            ("path_step_m", self.path_step_m, false),
            ("sweep_step_rad", self.sweep_step_rad, false),
            ("phi_tolerance_deg", self.phi_tolerance_deg, true),
        ] {
            if !(v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0))) {
                return bad(
                    field,
                    format!(
                        "{v} must be a {} number",
                        if zero_ok { "finite, ≥ 0" } else { "positive" }
                    ),
                );
            }
        }
        if let Some(p) = self.speeds.problem() {
            return bad("speeds", p);
        }
        if let Some(p) = self.workspace.problem() {
            return bad("workspace", p);
        }
        if let Some(p) = self.ik.problem() {
            return bad("ik", p);
        }
        let home = &self.home_joints;
        if !cyton::within_limits(home) {
            return bad(
                "home_joints",
                format!("{home:?} is outside the joint limits"),
            );
        }
        if let Err(v) = self.workspace.check_arm(home, &cyton::fk(home)) {
            return bad("home_joints", v.to_string());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_json_is_strict() {
        let c = MotionConfig::default();
        assert_eq!(c.validate(), Ok(()));
        let home = cyton::fk(&c.home_joints).translation.vector;
        assert!(
            (home.z - 0.255).abs() < 0.001 && (home.x - 0.211).abs() < 0.001,
            "{home:?}"
        );
        let c: MotionConfig = serde_json::from_str(
            r#"{"lift_height_m":0.1,"speeds":{"joint_speed_rad_s":0.5},"ik":{"damping":0.1}}"#,
        )
        .unwrap();
        assert_eq!(
            (
                c.lift_height_m,
                c.speeds.joint_speed_rad_s,
                c.speeds.tool_speed_m_s
            ),
            (0.1, 0.5, 0.4)
        );
        assert_eq!((c.ik.damping, c.workspace.max_grasp_reach_m), (0.1, 0.45));
        let e = serde_json::from_str::<MotionConfig>(r#"{"lift_m":0.1}"#).unwrap_err();
        assert!(e.to_string().contains("`lift_m`"), "{e}");
        assert!(serde_json::from_str::<MotionConfig>(r#"{"workspace":{"reach":1}}"#).is_err());
    }

    #[test]
    fn unusable_values_are_named() {
        fn bad(f: impl Fn(&mut MotionConfig)) -> String {
            let mut c = MotionConfig::default();
            f(&mut c);
            c.validate().unwrap_err().to_string()
        }
        assert_eq!(
            bad(|c| c.lift_height_m = 0.0),
            "`lift_height_m`: 0 must be a positive number"
        );
        assert!(bad(|c| c.retreat_m = f64::NAN).starts_with("`retreat_m`"));
        assert!(bad(|c| c.speeds.tool_speed_m_s = -0.4).contains("speeds.tool_speed_m_s"));
        assert!(
            bad(|c| c.workspace.table_clearance_m = f64::INFINITY).contains("table_clearance_m")
        );
        assert!(bad(|c| c.ik.max_iterations = 0).contains("max_iterations"));
        assert!(bad(|c| c.home_joints[1] = 2.0).contains("outside the joint limits"));
        // Within the limits, but the hand down in the table.
        let e = bad(|c| c.home_joints = [0.0, 1.5, 0.0, -1.5, 0.0, 0.0, 0.0]);
        assert!(
            e.starts_with("`home_joints`: ") && e.contains("below"),
            "{e}"
        );
    }
}
