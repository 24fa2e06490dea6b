//! S1 arm motions → a checked tool goal in the base frame.

use serde::{Deserialize, Serialize};
use temper_egm::JointsDeg;
use temper_egm::tool::{joint_goal, tool_position};
use temper_kinematics::irb140::IkError;
use temper_protocol::arm::ArmMotion;

use crate::backend::Shown;
use crate::coin::backend::ToolGoal;
use crate::coin::envelope::{Envelope, EnvelopeError};
use crate::coin::geometry::RigGeometry;

/// S1's tool on the IRB 140 (`docs/egm.md`): where its tool point sits on the flange, and the
/// axes whose nearest inverse-kinematics branch every goal takes.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Irb140Tool {
    /// \[I\] The tool point in the flange frame, m: the YOH gripper's fingertips 150 mm out.
    pub tcp_m: [f64; 3],
    /// \[I\] The branch every goal's axes are nearest, °: the arm upright, the flange down.
    pub seed_deg: JointsDeg,
}

impl Default for Irb140Tool {
    fn default() -> Self {
        Self {
            tcp_m: [0.0, 0.0, 0.15],
            seed_deg: [0.0, 0.0, 0.0, 0.0, 90.0, 0.0],
        }
    }
}

impl Irb140Tool {
    /// The axes that put the tool point at `target_m` pointing down, and where they put it.
    pub fn goal(&self, target_m: [f32; 3]) -> Result<ToolGoal, GoalError> {
        let joints_deg =
            joint_goal(target_m.map(f64::from), self.tcp_m, &self.seed_deg).map_err(|source| {
                GoalError::Joints {
                    goal: target_m,
                    source,
                }
            })?;
        Ok(ToolGoal {
            joints_deg,
            position_m: tool_position(&joints_deg, self.tcp_m),
        })
    }

    /// Why this tool cannot be used, if so.
    pub fn problem(&self) -> Option<String> {
        if self
            .tcp_m
            .iter()
            .chain(&self.seed_deg)
            .any(|v| !v.is_finite())
        {
            return Some("`tcp_m` and `seed_deg` must be finite".into());
        }
        temper_kinematics::irb140::check_limits(&self.seed_deg.map(f64::to_radians))
            .err()
            .map(|e| format!("`seed_deg`: {e}"))
    }
}

/// The fixed poses of the S1 episode loop (science §4.8), base frame, m.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Poses {
    /// The home pose.
    pub home_m: [f32; 3],
    /// Away from the coin, out of the camera's view of the table.
    pub away_m: [f32; 3],
    /// Height of the over-target pose above the table, m.
    pub over_target_height_m: f32,
}

impl Default for Poses {
    fn default() -> Self {
        Self {
            home_m: [0.35, 0.0, 0.5],
            away_m: [0.3, -0.35, 0.4],
            over_target_height_m: 0.02,
        }
    }
}

/// A goal that cannot be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GoalError {
    /// The motion's wire value is none of [`ArmMotion`]'s.
    #[error("unknown arm motion {0} (expected 0 home, 1 over target, 2 away)")]
    UnknownMotion(u32),
    /// The goal is not inside the envelope.
    #[error(transparent)]
    Envelope(#[from] EnvelopeError),
    /// The IRB 140 cannot put its tool there within its joint ranges.
    #[error("goal {} m is out of the IRB 140's reach with the tool down: {source}", Shown(*.goal))]
    Joints {
        /// The goal, m.
        goal: [f32; 3],
        /// Why.
        source: IkError,
    },
}

/// Turns motions into goals and refuses every goal outside the envelope.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Planner {
    /// The safety envelope.
    pub envelope: Envelope,
    /// Camera frame → base frame.
    pub geometry: RigGeometry,
    /// The fixed poses.
    pub poses: Poses,
    /// The tool on the IRB 140.
    pub tool: Irb140Tool,
}

impl Planner {
    /// The checked tool goal of `motion`, m in the base frame. `target_mm` (camera frame) is
    /// used by [`ArmMotion::OverTarget`] only; home and away ignore it.
    pub fn plan(&self, motion: ArmMotion, target_mm: [f32; 2]) -> Result<[f32; 3], EnvelopeError> {
        let goal = match motion {
            ArmMotion::Home => self.poses.home_m,
            ArmMotion::Away => self.poses.away_m,
            ArmMotion::OverTarget => {
                if target_mm.iter().any(|v| !v.is_finite()) {
                    return Err(EnvelopeError::NonFiniteTarget { target_mm });
                }
                self.geometry
                    .over_table(target_mm, self.poses.over_target_height_m)
            }
        };
        self.envelope.check(goal)?;
        Ok(goal)
    }

    /// As [`Planner::plan`] for a motion's wire value, as it comes from a peer, then the
    /// IRB 140's axes for it ([`Irb140Tool::goal`]).
    pub fn plan_wire(&self, motion: u32, target_mm: [f32; 2]) -> Result<ToolGoal, GoalError> {
        let m = ArmMotion::from_wire(motion).ok_or(GoalError::UnknownMotion(motion))?;
        self.tool.goal(self.plan(m, target_mm)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn home_and_away_are_inside_the_default_envelope() {
        let p = Planner::default();
        assert_eq!(p.plan(ArmMotion::Home, [0.0; 2]), Ok([0.35, 0.0, 0.5]));
        assert_eq!(
            p.plan(ArmMotion::Away, [f32::NAN; 2]),
            Ok([0.3, -0.35, 0.4])
        );
    }

    #[test]
    fn over_target_transforms_the_coin_into_the_base_frame() {
        let p = Planner::default();
        assert_eq!(
            p.plan(ArmMotion::OverTarget, [0.0, 0.0]),
            Ok([0.5, 0.0, 0.02])
        );
        let [x, y, z] = p.plan(ArmMotion::OverTarget, [-150.0, 200.0]).unwrap();
        assert!((x - 0.35).abs() < 1e-6 && (y - 0.2).abs() < 1e-6 && z == 0.02);
        // 412 mm along camera x is 0.912 m along base x: past the envelope.
        assert_eq!(
            p.plan(ArmMotion::OverTarget, [412.0, 100.0])
                .unwrap_err()
                .to_string(),
            "goal (0.912, 0.100, 0.020) m is outside the arm envelope: x 0.912 > max 0.750"
        );
    }

    #[test]
    fn nan_targets_and_unknown_motions_are_refused() {
        let p = Planner::default();
        let e = p.plan(ArmMotion::OverTarget, [f32::NAN, 0.0]).unwrap_err();
        assert_eq!(e.to_string(), "target (NaN, 0) mm is not finite");
        let e = p.plan_wire(1, [0.0, f32::INFINITY]).unwrap_err();
        assert!(matches!(
            e,
            GoalError::Envelope(EnvelopeError::NonFiniteTarget { .. })
        ));
        let e = p.plan_wire(7, [0.0; 2]).unwrap_err();
        assert_eq!(e, GoalError::UnknownMotion(7));
        assert!(e.to_string().contains("unknown arm motion 7"));
        let away = p.plan_wire(2, [0.0; 2]).unwrap();
        assert_eq!(away.position_m, [0.3, -0.35, 0.4]);
    }

    #[test]
    fn every_goal_over_the_table_has_axes_that_put_the_tool_there() {
        let p = Planner::default();
        let e = p.envelope;
        let mut n = 0;
        for i in 0..=12 {
            for j in 0..=12 {
                for k in 0..=8 {
                    let t =
                        |r: [f32; 2], s: i32, of: i32| r[0] + (r[1] - r[0]) * s as f32 / of as f32;
                    // The table 0.3–0.7 m out and ±0.3 m across, up to 0.4 m above it: S1's
                    // goals (the coin lies within ±60 mm of the camera origin at 0.5 m) with a
                    // wide margin. Nearer the base, low, axis 3 would pass its range; the box's
                    // far corners are beyond the wrist's reach with the tool down.
                    let goal = [
                        t([0.3, 0.7], i, 12),
                        t([-0.3, 0.3], j, 12),
                        t([0.0, 0.4], k, 8),
                    ];
                    if e.check(goal).is_err() {
                        continue;
                    }
                    let g = p.tool.goal(goal).unwrap_or_else(|e| panic!("{e}"));
                    for (a, b) in g.position_m.iter().zip(goal) {
                        assert!((a - b).abs() < 1e-6, "{goal:?} -> {:?}", g.position_m);
                    }
                    n += 1;
                }
            }
        }
        assert!(n > 500, "{n}");
        let e = p.tool.goal([0.2, 0.0, -0.5]).unwrap_err();
        assert!(e.to_string().contains("out of the IRB 140's reach"), "{e}");
    }
}
