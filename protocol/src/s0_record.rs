//! The S0 trial record as journaled (science §3.7: `record (trial, s, a,
//! success, Ov, f, L, tau, E, decision)`): written by the learner, carried to the orchestrator
//! in [`crate::control::Report::Trial`], one `trials.csv` row each.

use serde::{Deserialize, Serialize};

use crate::grasp::{Approach, GraspAction};

/// The decision the loop took after a trial (science §3.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Decision {
    /// Go on with the same pair.
    None,
    /// K consecutive successes on the pair: the object is graspable (ends the run).
    Graspable,
    /// f reached the frustration limit (M3/M4, Eq. 8): not graspable (ends the run).
    NotGraspable,
    /// The pair was dropped (Eq. 7 tolerance, or |A| consecutive failures); the next one follows.
    DropPair,
    /// The last pair was dropped: not graspable (ends the run).
    Exhausted,
}

impl Decision {
    /// The verdict this decision ends the run with, if it ends it.
    pub fn verdict(self) -> Option<Verdict> {
        match self {
            Self::Graspable => Some(Verdict::Graspable),
            Self::NotGraspable => Some(Verdict::NotGraspable),
            Self::Exhausted => Some(Verdict::Exhausted),
            Self::None | Self::DropPair => None,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// K consecutive successes on one pair.
    Graspable,
    /// The frustration limit was reached (M3/M4).
    NotGraspable,
    /// Every pair was dropped (science §3.6 \[I\]: not graspable).
    Exhausted,
}

impl Verdict {
    /// The object was judged graspable.
    pub fn is_graspable(self) -> bool {
        self == Self::Graspable
    }
}

/// One journaled trial, flat so it is one CSV row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialRecord {
    /// 1-based trial number on the object (φ).
    pub trial: u32,
    /// The rig's seed for this trial.
    pub seed: u64,
    /// The grasp-pair index ρ.
    pub pair: usize,
    /// |R_v| of the action, cm.
    pub slide_cm: u8,
    /// ω of the action.
    pub approach: Approach,
    /// The object was lifted.
    pub success: bool,
    /// ‖O_v‖, the object's displacement, cm.
    pub ov_cm: f64,
    /// Frustration after the trial.
    pub f: f64,
    /// The leak L used.
    pub leak: f64,
    /// The softmax temperature used (None for M1).
    pub tau: Option<f64>,
    /// The expectancy E before the trial.
    pub expectancy: f64,
    /// Eq. 7's tolerance of this trial, exp(−‖O_v‖·φ).
    pub tolerance: f64,
    /// What the loop decided.
    pub decision: Decision,
}

impl TrialRecord {
    /// The action of the trial.
    pub fn action(&self) -> Option<GraspAction> {
        GraspAction::new(self.slide_cm, self.approach).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_is_one_flat_json_object_and_round_trips() {
        let r = TrialRecord {
            trial: 4,
            seed: 17,
            pair: 31,
            slide_cm: 1,
            approach: Approach::Side,
            success: false,
            ov_cm: 1.5,
            f: 1.3366,
            leak: 1.25,
            tau: Some(0.1),
            expectancy: 0.2,
            tolerance: (-6.0f64).exp(),
            decision: Decision::NotGraspable,
        };
        let v = serde_json::to_value(r).unwrap();
        assert!(
            v.as_object().unwrap().values().all(|x| !x.is_object()),
            "{v}"
        );
        assert_eq!(v["decision"], "not-graspable");
        assert_eq!(v["approach"], "side");
        assert_eq!(serde_json::from_value::<TrialRecord>(v).unwrap(), r);
        assert_eq!(r.action(), GraspAction::new(1, Approach::Side).ok());
        assert_eq!(Decision::DropPair.verdict(), None);
        assert_eq!(Decision::Exhausted.verdict(), Some(Verdict::Exhausted));
        assert!(!Verdict::Exhausted.is_graspable());
    }
}
