//! S1 arm motions → a checked tool goal in the base frame.

use serde::{Deserialize, Serialize};
use temper_protocol::arm::ArmMotion;

use crate::coin::envelope::{Envelope, EnvelopeError};
use crate::coin::geometry::RigGeometry;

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

    /// As [`Planner::plan`] for a motion's wire value, as it comes from a peer.
    pub fn plan_wire(&self, motion: u32, target_mm: [f32; 2]) -> Result<[f32; 3], GoalError> {
        let m = ArmMotion::from_wire(motion).ok_or(GoalError::UnknownMotion(motion))?;
        Ok(self.plan(m, target_mm)?)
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
        assert_eq!(p.plan_wire(2, [0.0; 2]), Ok([0.3, -0.35, 0.4]));
    }
}
