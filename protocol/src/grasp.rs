//! The S0 grasp vocabulary shared by the learner, the arm driver, grasp planning and the
//! simulator: the actions A = [|R_v|, ω] (science §3.1 \[I\]: |R_v| ∈ {0, 1, 2} cm × ω ∈ {top-down,
//! side}) and the one convention for a grasp's approach direction and hand orientation.

use nalgebra::{Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Number of actions |A| (science §3.1 \[I\]: 6).
pub const ACTION_COUNT: usize = 6;

/// The approach direction ω of a grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Approach {
    /// From above: the tool's z axis points down (−z).
    TopDown,
    /// Horizontal, perpendicular to the pair axis, moving away from the arm's base.
    Side,
}

impl Approach {
    /// Both approaches, top-down first.
    pub const ALL: [Approach; 2] = [Self::TopDown, Self::Side];
}

impl core::fmt::Display for Approach {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Approach::TopDown => "top-down",
            Approach::Side => "side",
        })
    }
}

/// The approach direction (the tool's z axis, palm → fingertips) for a pair whose closing line
/// is `closing` (horizontal) at grasp point `at`, with the arm's base at `base` (z up).
/// \[I\] A side approach points away from the base: the hand comes from the base's side and
/// reaches past nothing. A pair axis pointing straight at the base takes (−closing_y, closing_x, 0).
pub fn approach_direction(
    approach: Approach,
    closing: &Vector3<f64>,
    at: &Point3<f64>,
    base: &Point3<f64>,
) -> Vector3<f64> {
    match approach {
        Approach::TopDown => -Vector3::z(),
        Approach::Side => {
            let n = Vector3::new(-closing.y, closing.x, 0.0);
            if n.dot(&(at - base)) < -1e-12 { -n } else { n }
        }
    }
}

/// The tool orientation with z along `approach` and x along `closing` (y = z × x).
pub fn tool_rotation(approach: &Vector3<f64>, closing: &Vector3<f64>) -> UnitQuaternion<f64> {
    let y = approach.cross(closing);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(
        &[*closing, y, *approach],
    )))
}

/// A slide or approach outside science §3.1's action set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("slide |R_v| = {0} cm is not one of the S0 actions' 0, 1, 2 cm")]
pub struct ActionError(pub u8);

/// One of the 6 S0 actions A = [|R_v|, ω]: slide the gripper `slide_cm` along x, approach `ω`.
///
/// Its index in a Q row is `2·|R_v| + ω` (top-down 0, side 1), the order of [`GraspAction::ALL`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "RawAction", into = "RawAction")]
pub struct GraspAction {
    slide_cm: u8,
    approach: Approach,
}

/// The serde form of an action, checked on the way in.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAction {
    slide_cm: u8,
    approach: Approach,
}

impl TryFrom<RawAction> for GraspAction {
    type Error = ActionError;
    fn try_from(r: RawAction) -> Result<Self, ActionError> {
        Self::new(r.slide_cm, r.approach)
    }
}

impl From<GraspAction> for RawAction {
    fn from(a: GraspAction) -> Self {
        Self {
            slide_cm: a.slide_cm,
            approach: a.approach,
        }
    }
}

impl GraspAction {
    /// Largest slide, cm.
    pub const MAX_SLIDE_CM: u8 = 2;

    /// Every action, in Q-row order.
    pub const ALL: [GraspAction; ACTION_COUNT] = {
        let mut all = [GraspAction {
            slide_cm: 0,
            approach: Approach::TopDown,
        }; ACTION_COUNT];
        let mut i = 0;
        while i < ACTION_COUNT {
            all[i] = GraspAction {
                slide_cm: (i / 2) as u8,
                approach: if i % 2 == 0 {
                    Approach::TopDown
                } else {
                    Approach::Side
                },
            };
            i += 1;
        }
        all
    };

    /// The action that slides `slide_cm` (0, 1 or 2) and approaches from `approach`.
    pub fn new(slide_cm: u8, approach: Approach) -> Result<Self, ActionError> {
        if slide_cm > Self::MAX_SLIDE_CM {
            return Err(ActionError(slide_cm));
        }
        Ok(Self { slide_cm, approach })
    }

    /// The action at Q-row index `i`, if `i < 6`.
    pub fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }

    /// Its index in a Q row, 0..6.
    pub fn index(self) -> usize {
        2 * usize::from(self.slide_cm)
            + match self.approach {
                Approach::TopDown => 0,
                Approach::Side => 1,
            }
    }

    /// |R_v|, the slide along x, cm.
    pub fn slide_cm(self) -> u8 {
        self.slide_cm
    }

    /// ω, the approach.
    pub fn approach(self) -> Approach {
        self.approach
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_distinct_actions_whose_index_is_their_position() {
        for (i, a) in GraspAction::ALL.into_iter().enumerate() {
            assert_eq!(a.index(), i);
            assert_eq!(GraspAction::from_index(i), Some(a));
            assert_eq!(GraspAction::new(a.slide_cm(), a.approach()), Ok(a));
        }
        assert_eq!(GraspAction::from_index(6), None);
        assert_eq!(
            GraspAction::ALL[3],
            GraspAction::new(1, Approach::Side).unwrap()
        );
    }

    #[test]
    fn serde_round_trips_and_refuses_a_slide_outside_the_set() {
        let a = GraspAction::new(2, Approach::TopDown).unwrap();
        let s = serde_json::to_string(&a).unwrap();
        assert_eq!(s, r#"{"slide_cm":2,"approach":"top-down"}"#);
        assert_eq!(serde_json::from_str::<GraspAction>(&s).unwrap(), a);
        let err =
            serde_json::from_str::<GraspAction>(r#"{"slide_cm":3,"approach":"side"}"#).unwrap_err();
        assert!(err.to_string().contains("slide |R_v| = 3"), "{err}");
        assert_eq!(GraspAction::new(3, Approach::Side), Err(ActionError(3)));
    }
}
