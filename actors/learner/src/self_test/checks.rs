//! The self-test's checks: pure judgements over what the rig answered, each a
//! [`CheckFailed`] naming what is wrong, unit-tested with no IPC. The order in which the rig is
//! asked is the process's ([`super::process`]).

use temper_coin::{CameraReading, CoinSighting, FingerState};
use temper_graspability::TrialError;
use temper_protocol::arm::ArmOutcome;
use temper_protocol::percept::{PerceptOutcome, ScenePercept};
use temper_protocol::s0_trial::S0ArmStatus;

use crate::graspability::PairsError;
use crate::rig_error::{Declined, RigError};

/// The trace id of the self-test's requests, so its traffic is easy to find in a trace.
pub const SELF_TEST_TRACE: u64 = 0x5e1f_7e57;

/// How far a reached pose may lie from the goal pair's midpoint, m: the arm closes 1.5 cm below
/// a pair (never below 2 cm), so a healthy arm ends within a few centimetres of it.
pub const REACH_TOLERANCE_M: f64 = 0.05;

/// How far the home pose may differ between two homings, m.
pub const HOME_TOLERANCE_M: f64 = 0.001;

/// A goal pair no Cyton reaches: 3 m from the table's origin.
pub const UNREACHABLE: [f64; 6] = [3.0, 0.0, 0.05, 3.0, 0.06, 0.05];

/// A coin-rig target no arm reaches: 5 m away, mm.
pub const UNREACHABLE_MM: [f32; 2] = [5000.0, 5000.0];

/// The first check a rig failed, and why.
#[derive(Debug, thiserror::Error)]
pub enum CheckFailed {
    /// The rig's actors did not come up.
    #[error("cannot connect to the rig: {0}")]
    Connect(String),
    /// Grasp planning gave the S0 rig no pairs.
    #[error("grasp planning: {0}")]
    Planning(#[from] PairsError),
    /// Grasp planning answered with an empty list.
    #[error("grasp planning gave no pairs for the {0}")]
    NoPairs(&'static str),
    /// An S0 request did not get its answer.
    #[error("{0}")]
    Aborted(String),
    /// SIGINT/SIGTERM arrived.
    #[error("interrupted")]
    Interrupted,
    /// A coin rig's request failed.
    #[error(transparent)]
    Coin(#[from] RigError),
    /// The depth camera and perception do not see the table.
    #[error("the camera does not see the table: {reason}")]
    TableNotSeen {
        /// Perception's reason.
        reason: String,
    },
    /// The arm does not go home.
    #[error("the arm does not go home: {reason}")]
    NotHome {
        /// The arm's reason.
        reason: String,
    },
    /// The arm does not reach a planned grasp.
    #[error("the arm does not reach a planned grasp: {reason}")]
    GraspNotReached {
        /// The arm's reason.
        reason: String,
    },
    /// The arm reached, but reports a pose far from the grasp.
    #[error(
        "the arm reports {off:.3} m from the grasp it reached (more than {REACH_TOLERANCE_M} m)"
    )]
    ReachedElsewhere {
        /// The distance from the pair's midpoint, m.
        off: f64,
    },
    /// The arm does not come back to the same home pose.
    #[error("the arm does not return home ({outcome:?}, {drift:.4} m off): {reason}")]
    NotBackHome {
        /// Its answer to the second Home.
        outcome: Option<ArmOutcome>,
        /// How far the second home pose lies from the first, m.
        drift: f64,
        /// The arm's reason.
        reason: String,
    },
    /// The arm did not refuse an S0 goal 3 m away.
    #[error("the arm did not refuse a goal 3 m away (outcome {outcome:?}: {reason})")]
    FarGraspNotRefused {
        /// Its answer.
        outcome: Option<ArmOutcome>,
        /// The arm's reason.
        reason: String,
    },
    /// The coin camera sees no coin.
    #[error("the camera does not see the coin on the table")]
    CoinNotSeen,
    /// The arm failed (not refused) on a coin target 5 m away.
    #[error("the arm failed on a goal 5 m away: {0}")]
    FarTargetFailed(RigError),
    /// The arm took a coin target 5 m away.
    #[error("the arm did not refuse a goal 5 m away")]
    FarTargetTaken,
    /// The gripper does not open fully.
    #[error("the gripper does not open: steps {steps:?}, closed {closed:?}")]
    GripperNotOpen {
        /// The fingers' step indices after the open.
        steps: [u8; 2],
        /// The fingers' closed flags after the open.
        closed: [bool; 2],
    },
}

impl From<TrialError> for CheckFailed {
    fn from(e: TrialError) -> Self {
        match e {
            TrialError::Aborted(why) => Self::Aborted(why),
            TrialError::Interrupted => Self::Interrupted,
        }
    }
}

fn outcome(status: &S0ArmStatus) -> Option<ArmOutcome> {
    ArmOutcome::from_wire(status.outcome)
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Perception saw the table in the frame.
pub fn table_seen(percept: &ScenePercept) -> Result<(), CheckFailed> {
    if PerceptOutcome::from_wire(percept.outcome) == Some(PerceptOutcome::Seen) {
        Ok(())
    } else {
        Err(CheckFailed::TableNotSeen {
            reason: percept.reason.as_str().to_string(),
        })
    }
}

/// The arm reached its home pose.
pub fn went_home(home: &S0ArmStatus) -> Result<(), CheckFailed> {
    if outcome(home) == Some(ArmOutcome::Reached) {
        Ok(())
    } else {
        Err(CheckFailed::NotHome {
            reason: home.reason.as_str().to_string(),
        })
    }
}

/// The arm reached the grasp on `pair` and reports a tool position near the pair's midpoint;
/// returns how far from it, m.
pub fn reached_grasp(reach: &S0ArmStatus, pair: [f64; 6]) -> Result<f64, CheckFailed> {
    if outcome(reach) != Some(ArmOutcome::Reached) {
        return Err(CheckFailed::GraspNotReached {
            reason: reach.reason.as_str().to_string(),
        });
    }
    let mid = [
        (pair[0] + pair[3]) / 2.0,
        (pair[1] + pair[4]) / 2.0,
        (pair[2] + pair[5]) / 2.0,
    ];
    let off = distance(&reach.tool_pose[..3], &mid);
    if off > REACH_TOLERANCE_M {
        return Err(CheckFailed::ReachedElsewhere { off });
    }
    Ok(off)
}

/// The arm came back home, to within [`HOME_TOLERANCE_M`] of the first home pose; returns how
/// far from it, m.
pub fn returned_home(back: &S0ArmStatus, home: &S0ArmStatus) -> Result<f64, CheckFailed> {
    let drift = distance(&back.tool_pose[..3], &home.tool_pose[..3]);
    let outcome = outcome(back);
    if outcome != Some(ArmOutcome::Reached) || drift > HOME_TOLERANCE_M {
        return Err(CheckFailed::NotBackHome {
            outcome,
            drift,
            reason: back.reason.as_str().to_string(),
        });
    }
    Ok(drift)
}

/// The arm refused the [`UNREACHABLE`] goal.
pub fn refused_far_grasp(far: &S0ArmStatus) -> Result<(), CheckFailed> {
    match outcome(far) {
        Some(ArmOutcome::Refused) => Ok(()),
        outcome => Err(CheckFailed::FarGraspNotRefused {
            outcome,
            reason: far.reason.as_str().to_string(),
        }),
    }
}

/// What a passed S0 self-test checked.
pub fn s0_passed(off: f64, drift: f64) -> String {
    format!(
        "camera sees the table; arm reached a grasp ({off:.3} m off) and home twice \
         ({drift:.4} m apart), refused a goal 3 m away; gripper opens"
    )
}

/// The coin the camera sees on the table.
pub fn coin_seen(reading: &CameraReading) -> Result<CoinSighting, CheckFailed> {
    reading.coin.ok_or(CheckFailed::CoinNotSeen)
}

/// The arm refused the [`UNREACHABLE_MM`] target (its answer to it).
pub fn refused_far_target(answer: Result<(), RigError>) -> Result<(), CheckFailed> {
    match answer {
        Err(RigError::Peer {
            declined: Declined::Refused,
            ..
        }) => Ok(()),
        Err(e) => Err(CheckFailed::FarTargetFailed(e)),
        Ok(()) => Err(CheckFailed::FarTargetTaken),
    }
}

/// The gripper opened both fingers fully.
pub fn gripper_opened(open: &FingerState) -> Result<(), CheckFailed> {
    if open.step != [0, 0] || open.closed.iter().any(|&c| c) {
        return Err(CheckFailed::GripperNotOpen {
            steps: open.step,
            closed: open.closed,
        });
    }
    Ok(())
}

/// What a passed coin self-test checked.
pub fn coin_passed(coin: &CoinSighting) -> String {
    format!(
        "camera sees the coin at {:?} mm; arm went home and over it, refused a goal 5 m away; \
         gripper opens",
        coin.position_mm
    )
}

#[cfg(test)]
mod tests {
    use temper_protocol::percept::{MAX_OBJECTS, ObjectSummary};
    use temper_protocol::{Header, Reason};

    use super::*;
    use crate::rig_error::Device;

    const PAIR: [f64; 6] = [0.3, -0.025, 0.02, 0.3, 0.025, 0.02];

    fn arm(outcome: ArmOutcome, at: [f64; 3], reason: &str) -> S0ArmStatus {
        S0ArmStatus {
            header: Header::new(1, SELF_TEST_TRACE),
            outcome: outcome as u32,
            tool_pose: [at[0], at[1], at[2], 0.0, 0.0, 0.0, 1.0],
            joints: [0.0; 7],
            duration_s: 1.0,
            reason: Reason::new(reason),
        }
    }

    fn peer(declined: Declined) -> RigError {
        RigError::Peer {
            device: Device::Arm,
            declined,
            reason: "target outside the envelope".into(),
        }
    }

    #[test]
    fn a_grasp_is_reached_within_the_tolerance_of_the_pairs_midpoint() {
        let near = arm(ArmOutcome::Reached, [0.3, 0.0, 0.03], "");
        let off = reached_grasp(&near, PAIR).unwrap();
        assert!((off - 0.01).abs() < 1e-12, "{off}");
        let far = arm(ArmOutcome::Reached, [0.3, 0.1, 0.02], "");
        let e = reached_grasp(&far, PAIR).unwrap_err().to_string();
        assert_eq!(
            e,
            "the arm reports 0.100 m from the grasp it reached (more than 0.05 m)"
        );
        let refused = arm(ArmOutcome::Refused, [0.0; 3], "no IK");
        let e = reached_grasp(&refused, PAIR).unwrap_err().to_string();
        assert_eq!(e, "the arm does not reach a planned grasp: no IK");
    }

    #[test]
    fn home_twice_must_be_the_same_pose() {
        let home = arm(ArmOutcome::Reached, [0.1, 0.0, 0.4], "");
        assert!(went_home(&home).is_ok());
        let e = went_home(&arm(ArmOutcome::Fault, [0.0; 3], "joint 2 stalled")).unwrap_err();
        assert_eq!(e.to_string(), "the arm does not go home: joint 2 stalled");
        let back = arm(ArmOutcome::Reached, [0.1, 0.0005, 0.4], "");
        assert!((returned_home(&back, &home).unwrap() - 0.0005).abs() < 1e-12);
        let drifted = arm(ArmOutcome::Reached, [0.1, 0.01, 0.4], "");
        let e = returned_home(&drifted, &home).unwrap_err().to_string();
        assert!(e.contains("(Some(Reached), 0.0100 m off)"), "{e}");
    }

    #[test]
    fn only_a_refusal_of_the_far_goals_passes() {
        assert!(refused_far_grasp(&arm(ArmOutcome::Refused, [0.0; 3], "")).is_ok());
        let e = refused_far_grasp(&arm(ArmOutcome::Reached, [3.0, 0.0, 0.05], "")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the arm did not refuse a goal 3 m away (outcome Some(Reached): )"
        );
        assert!(refused_far_target(Err(peer(Declined::Refused))).is_ok());
        let e = refused_far_target(Ok(())).unwrap_err();
        assert_eq!(e.to_string(), "the arm did not refuse a goal 5 m away");
        let e = refused_far_target(Err(peer(Declined::Fault))).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the arm failed on a goal 5 m away: arm faulted: target outside the envelope"
        );
    }

    #[test]
    fn the_camera_must_see_the_table_and_the_coin() {
        let mut percept = ScenePercept {
            header: Header::new(2, SELF_TEST_TRACE),
            outcome: PerceptOutcome::Seen as u32,
            table: [0.0, 0.0, 1.0, 1.0],
            camera_to_table: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            count: 0,
            objects_total: 0,
            objects: [ObjectSummary::default(); MAX_OBJECTS],
            reason: Reason::EMPTY,
        };
        assert!(table_seen(&percept).is_ok());
        percept.outcome = PerceptOutcome::Failed as u32;
        percept.reason = Reason::new("no table plane found");
        let e = table_seen(&percept).unwrap_err().to_string();
        assert_eq!(e, "the camera does not see the table: no table plane found");
        let none = CameraReading {
            coin: None,
            malformed_datagrams: 0,
        };
        let e = coin_seen(&none).unwrap_err();
        assert!(matches!(e, CheckFailed::CoinNotSeen), "{e}");
    }

    #[test]
    fn the_gripper_must_open_both_fingers() {
        let mut open = FingerState {
            step: [0, 0],
            closed: [false, false],
            clamped: [false, false],
            device_time_ns: 0,
        };
        assert!(gripper_opened(&open).is_ok());
        open.step = [0, 3];
        let e = gripper_opened(&open).unwrap_err().to_string();
        assert_eq!(
            e,
            "the gripper does not open: steps [0, 3], closed [false, false]"
        );
    }
}
