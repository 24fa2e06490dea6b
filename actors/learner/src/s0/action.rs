//! The S0 actions, SPEC §3 \[I\]: |R_v| ∈ {0, 1, 2} cm × ω ∈ {top-down, side}.

use serde::{Deserialize, Serialize};

/// Number of actions |A| (SPEC §3 \[I\]: 6).
pub const ACTION_COUNT: usize = 6;

/// The approach direction ω of a grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Approach {
    /// From above, along −z.
    TopDown,
    /// Horizontal, perpendicular to the pair axis.
    Side,
}

/// A slide or approach outside SPEC §3's action set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("slide |R_v| = {0} cm is not one of the S0 actions' 0, 1, 2 cm")]
pub struct ActionError(pub u8);

/// One of the 6 S0 actions A = [|R_v|, ω]: slide the gripper `slide_cm` along x, approach `ω`.
///
/// Its index in a Q row is `2·|R_v| + ω` (top-down 0, side 1), the order of [`S0Action::ALL`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "RawAction", into = "RawAction")]
pub struct S0Action {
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

impl TryFrom<RawAction> for S0Action {
    type Error = ActionError;
    fn try_from(r: RawAction) -> Result<Self, ActionError> {
        Self::new(r.slide_cm, r.approach)
    }
}

impl From<S0Action> for RawAction {
    fn from(a: S0Action) -> Self {
        Self {
            slide_cm: a.slide_cm,
            approach: a.approach,
        }
    }
}

impl S0Action {
    /// Largest slide, cm.
    pub const MAX_SLIDE_CM: u8 = 2;

    /// Every action, in Q-row order.
    pub const ALL: [S0Action; ACTION_COUNT] = {
        let mut all = [S0Action {
            slide_cm: 0,
            approach: Approach::TopDown,
        }; ACTION_COUNT];
        let mut i = 0;
        while i < ACTION_COUNT {
            all[i] = S0Action {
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
        for (i, a) in S0Action::ALL.into_iter().enumerate() {
            assert_eq!(a.index(), i);
            assert_eq!(S0Action::from_index(i), Some(a));
            assert_eq!(S0Action::new(a.slide_cm(), a.approach()), Ok(a));
        }
        assert_eq!(S0Action::from_index(6), None);
        assert_eq!(S0Action::ALL[3], S0Action::new(1, Approach::Side).unwrap());
    }

    #[test]
    fn serde_round_trips_and_refuses_a_slide_outside_the_set() {
        let a = S0Action::new(2, Approach::TopDown).unwrap();
        let s = serde_json::to_string(&a).unwrap();
        assert_eq!(s, r#"{"slide_cm":2,"approach":"top-down"}"#);
        assert_eq!(serde_json::from_str::<S0Action>(&s).unwrap(), a);
        let err =
            serde_json::from_str::<S0Action>(r#"{"slide_cm":3,"approach":"side"}"#).unwrap_err();
        assert!(err.to_string().contains("slide |R_v| = 3"), "{err}");
        assert_eq!(S0Action::new(3, Approach::Side), Err(ActionError(3)));
    }
}
