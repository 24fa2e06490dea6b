//! The safety envelope: a box in the arm's base frame cut by the arm's reach (science §4.8, §5.5).

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::backend::Shown;

/// Slack on every limit, m: a goal computed in f32 that lands a rounding error past a face of
/// the envelope is still on it. 1 µm is far below the IRB 140's repeatability.
pub const LIMIT_SLACK_M: f64 = 1e-6;

/// Where the tool may go, in the arm's base frame (z = 0 is the table), m.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Envelope {
    /// `[min, max]` along x.
    pub x: [f32; 2],
    /// `[min, max]` along y.
    pub y: [f32; 2],
    /// `[min, max]` along z.
    pub z: [f32; 2],
    /// Largest distance of the tool from the base origin (science §5.5: IRB 140 reach 810 mm).
    pub max_reach_m: f32,
}

impl Default for Envelope {
    fn default() -> Self {
        Self {
            x: [0.15, 0.75],
            y: [-0.45, 0.45],
            z: [0.0, 0.8],
            max_reach_m: 0.81,
        }
    }
}

/// An axis of the base frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
        })
    }
}

/// Why a goal is not allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvelopeError {
    /// The target on the table is NaN or infinite.
    #[error("target ({}, {}) mm is not finite", .target_mm[0], .target_mm[1])]
    NonFiniteTarget {
        /// The target in the camera frame, mm.
        target_mm: [f32; 2],
    },
    /// The goal is NaN or infinite.
    #[error("goal {} m is not finite", Shown(*.goal))]
    NonFiniteGoal {
        /// The goal, m.
        goal: [f32; 3],
    },
    /// The goal is below an axis's minimum.
    #[error("goal {} m is outside the arm envelope: {axis} {value:.3} < min {limit:.3}", Shown(*.goal))]
    BelowMin {
        /// The goal, m.
        goal: [f32; 3],
        /// The violated axis.
        axis: Axis,
        /// The goal's coordinate on it.
        value: f32,
        /// The limit.
        limit: f32,
    },
    /// The goal is above an axis's maximum.
    #[error("goal {} m is outside the arm envelope: {axis} {value:.3} > max {limit:.3}", Shown(*.goal))]
    AboveMax {
        /// The goal, m.
        goal: [f32; 3],
        /// The violated axis.
        axis: Axis,
        /// The goal's coordinate on it.
        value: f32,
        /// The limit.
        limit: f32,
    },
    /// The goal is farther from the base origin than the arm reaches.
    #[error("goal {} m is outside the arm envelope: reach {reach_m:.3} m > max {limit_m:.3} m", Shown(*.goal))]
    BeyondReach {
        /// The goal, m.
        goal: [f32; 3],
        /// Its distance from the base origin, m.
        reach_m: f32,
        /// The arm's reach, m.
        limit_m: f32,
    },
}

impl Envelope {
    /// Accepts `goal` (base frame, m) if it is finite, inside the box and within reach.
    pub fn check(&self, goal: [f32; 3]) -> Result<(), EnvelopeError> {
        if goal.iter().any(|v| !v.is_finite()) {
            return Err(EnvelopeError::NonFiniteGoal { goal });
        }
        for (axis, value, [min, max]) in [
            (Axis::X, goal[0], self.x),
            (Axis::Y, goal[1], self.y),
            (Axis::Z, goal[2], self.z),
        ] {
            if f64::from(value) < f64::from(min) - LIMIT_SLACK_M {
                return Err(EnvelopeError::BelowMin {
                    goal,
                    axis,
                    value,
                    limit: min,
                });
            }
            if f64::from(value) > f64::from(max) + LIMIT_SLACK_M {
                return Err(EnvelopeError::AboveMax {
                    goal,
                    axis,
                    value,
                    limit: max,
                });
            }
        }
        let reach = goal
            .iter()
            .map(|&v| f64::from(v).powi(2))
            .sum::<f64>()
            .sqrt();
        if reach > f64::from(self.max_reach_m) + LIMIT_SLACK_M {
            return Err(EnvelopeError::BeyondReach {
                goal,
                reach_m: reach as f32,
                limit_m: self.max_reach_m,
            });
        }
        Ok(())
    }

    /// Why this envelope cannot be used (a limit not finite, min ≥ max, reach ≤ 0), if so.
    pub fn problem(&self) -> Option<String> {
        for (axis, [min, max]) in [(Axis::X, self.x), (Axis::Y, self.y), (Axis::Z, self.z)] {
            if !(min.is_finite() && max.is_finite() && min < max) {
                return Some(format!(
                    "{axis} limits [{min}, {max}] need finite min < max"
                ));
            }
        }
        if !(self.max_reach_m.is_finite() && self.max_reach_m > 0.0) {
            return Some(format!("max_reach_m {} must be positive", self.max_reach_m));
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refused(goal: [f32; 3]) -> String {
        Envelope::default().check(goal).unwrap_err().to_string()
    }

    #[test]
    fn each_limit_is_refused_by_name() {
        assert_eq!(
            refused([0.912, 0.1, 0.02]),
            "goal (0.912, 0.100, 0.020) m is outside the arm envelope: x 0.912 > max 0.750"
        );
        assert!(refused([0.1, 0.0, 0.3]).ends_with("x 0.100 < min 0.150"));
        assert!(refused([0.4, 0.5, 0.3]).ends_with("y 0.500 > max 0.450"));
        assert!(refused([0.4, -0.46, 0.3]).ends_with("y -0.460 < min -0.450"));
        assert!(refused([0.3, 0.0, 0.85]).ends_with("z 0.850 > max 0.800"));
        assert!(refused([0.4, 0.0, -0.01]).ends_with("z -0.010 < min 0.000"));
        // Inside the box, outside the 0.81 m reach of the IRB 140.
        assert!(
            refused([0.7, 0.4, 0.3]).ends_with("reach 0.860 m > max 0.810 m"),
            "{}",
            refused([0.7, 0.4, 0.3])
        );
    }

    #[test]
    fn non_finite_goals_are_refused() {
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let e = Envelope::default().check([0.4, bad, 0.1]).unwrap_err();
            assert!(matches!(e, EnvelopeError::NonFiniteGoal { .. }));
            assert!(e.to_string().contains("is not finite"), "{e}");
        }
    }

    #[test]
    fn corners_and_edges_within_reach_are_accepted() {
        let e = Envelope::default();
        for goal in [
            [0.15, -0.45, 0.0],
            [0.15, 0.45, 0.0],
            [0.75, 0.0, 0.0],
            [0.75, 0.0, 0.2],
            [0.15, 0.45, 0.6],
            [0.15, 0.0, 0.79],
            [0.35, 0.45, 0.0],
        ] {
            assert_eq!(e.check(goal), Ok(()), "{goal:?}");
        }
        // Exactly on the reach sphere (0.6² + 0.5443² ≈ 0.81²), up to f32 rounding.
        let z = (0.81f32 * 0.81 - 0.36).sqrt();
        assert_eq!(e.check([0.6, 0.0, z]), Ok(()));
        // A hair past a face, within the slack of f32 rounding.
        assert_eq!(e.check([0.750_000_4, 0.0, 0.0]), Ok(()));
    }

    #[test]
    fn an_unusable_envelope_is_named() {
        let mut e = Envelope::default();
        assert_eq!(e.problem(), None);
        e.y = [0.2, 0.1];
        assert!(e.problem().unwrap().starts_with("y limits"));
        e = Envelope {
            max_reach_m: f32::NAN,
            ..Envelope::default()
        };
        assert!(e.problem().unwrap().contains("max_reach_m"));
    }
}
