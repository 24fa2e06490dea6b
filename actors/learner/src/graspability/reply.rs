//! Reading the S0 rig's replies: the arm's step statuses, the gripper's close/open statuses
//! and grasp planning's pairs. A declined, faulted or malformed reply becomes an error naming
//! the device and what it said (the trial is then aborted, or the run refused).

use temper_protocol::arm::ArmOutcome;
use temper_protocol::gripper::{GripperOp, GripperOutcome, GripperStatus};
use temper_protocol::s0_trial::{GraspPairs, MAX_PAIRS, PairsOutcome, S0ArmStatus, S0Step};
use temper_protocol::s0_world::ObjectKind;

use crate::rig_error::reason_text;

/// An arm or gripper reply that ends the trial: the device declined, faulted or sent garbage.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReplyError {
    /// The arm refused a goal it must execute (Lift, Home).
    #[error("arm refused the {step} goal: {reason}")]
    ArmRefused {
        /// The goal's name.
        step: &'static str,
        /// The arm's reason.
        reason: String,
    },
    /// The arm faulted.
    #[error("arm faulted on the {step} goal: {reason}")]
    ArmFault {
        /// The goal's name.
        step: &'static str,
        /// The arm's reason.
        reason: String,
    },
    /// The arm's status has an unknown outcome.
    #[error("arm sent a malformed status to the {step} goal: unknown outcome {outcome}")]
    ArmMalformed {
        /// The goal's name.
        step: &'static str,
        /// The outcome on the wire.
        outcome: u32,
    },
    /// The gripper rejected the command.
    #[error("gripper rejected the {op} command: {reason}")]
    GripperRejected {
        /// The command's name.
        op: &'static str,
        /// The gripper's reason.
        reason: String,
    },
    /// The gripper faulted.
    #[error("gripper faulted on the {op} command: {reason}")]
    GripperFault {
        /// The command's name.
        op: &'static str,
        /// The gripper's reason.
        reason: String,
    },
    /// The gripper's status has an unknown outcome.
    #[error("gripper sent a malformed status to the {op} command: unknown outcome {outcome}")]
    GripperMalformed {
        /// The command's name.
        op: &'static str,
        /// The outcome on the wire.
        outcome: u32,
    },
}

/// Grasp planning's reply gives the run no pairs to learn over.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PairsReplyError {
    /// Grasp planning found none.
    #[error("grasp planning has no pairs for the {object}: {reason}")]
    NoPairs {
        /// The object's name.
        object: &'static str,
        /// Grasp planning's reason.
        reason: String,
    },
    /// The reply does not make sense.
    #[error("grasp planning sent a malformed reply for the {object}: {what}")]
    Malformed {
        /// The object's name.
        object: &'static str,
        /// What is wrong with it.
        what: String,
    },
}

/// The goal's name in messages.
pub fn step_name(step: S0Step) -> &'static str {
    match step {
        S0Step::Reach => "reach",
        S0Step::Lift => "lift",
        S0Step::Home => "home",
    }
}

fn op_name(op: GripperOp) -> &'static str {
    match op {
        GripperOp::Open => "open",
        GripperOp::Close => "close",
        GripperOp::Step => "step",
        GripperOp::Query => "query",
    }
}

/// How the arm answered an S0 goal it did not fault on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ArmAnswer {
    /// The step was executed.
    Reached,
    /// The goal was refused before moving; the arm's reason.
    Refused(String),
}

/// The arm's answer to `step`; a fault or a malformed status is an error naming it.
pub fn arm_answer(status: &S0ArmStatus, step: S0Step) -> Result<ArmAnswer, ReplyError> {
    let step = step_name(step);
    match ArmOutcome::from_wire(status.outcome) {
        Some(ArmOutcome::Reached) => Ok(ArmAnswer::Reached),
        Some(ArmOutcome::Refused) => Ok(ArmAnswer::Refused(reason_text(&status.reason))),
        Some(ArmOutcome::Fault) => Err(ReplyError::ArmFault {
            step,
            reason: reason_text(&status.reason),
        }),
        None => Err(ReplyError::ArmMalformed {
            step,
            outcome: status.outcome,
        }),
    }
}

/// Ok when the arm executed `step`; a refusal is an error too (Lift and Home follow a
/// reached Reach, or may start anywhere: refusing them is a rig fault).
pub fn arm_executed(status: &S0ArmStatus, step: S0Step) -> Result<(), ReplyError> {
    match arm_answer(status, step)? {
        ArmAnswer::Reached => Ok(()),
        ArmAnswer::Refused(reason) => Err(ReplyError::ArmRefused {
            step: step_name(step),
            reason,
        }),
    }
}

/// Ok when the gripper did `op`.
pub fn gripper_done(status: &GripperStatus, op: GripperOp) -> Result<(), ReplyError> {
    let op = op_name(op);
    match GripperOutcome::from_wire(status.outcome) {
        Some(GripperOutcome::Done) => Ok(()),
        Some(GripperOutcome::Rejected) => Err(ReplyError::GripperRejected {
            op,
            reason: reason_text(&status.reason),
        }),
        Some(GripperOutcome::Fault) => Err(ReplyError::GripperFault {
            op,
            reason: reason_text(&status.reason),
        }),
        None => Err(ReplyError::GripperMalformed {
            op,
            outcome: status.outcome,
        }),
    }
}

/// The pairs in grasp planning's reply for `object`, index ρ = position; at least one, every
/// coordinate finite. A reply truncated to [`MAX_PAIRS`] is used as carried (with a warning).
pub fn grasp_pairs(
    reply: &GraspPairs,
    object: ObjectKind,
) -> Result<Vec<[f64; 6]>, PairsReplyError> {
    let name = object.name();
    let malformed = |what: String| PairsReplyError::Malformed { object: name, what };
    match PairsOutcome::from_wire(reply.outcome) {
        Some(PairsOutcome::Planned) => {}
        Some(PairsOutcome::Failed) => {
            return Err(PairsReplyError::NoPairs {
                object: name,
                reason: reason_text(&reply.reason),
            });
        }
        None => return Err(malformed(format!("unknown outcome {}", reply.outcome))),
    }
    let count = reply.count as usize;
    if count == 0 || count > MAX_PAIRS || reply.total < reply.count {
        return Err(malformed(format!(
            "{} pairs carried of {} found (1 to {MAX_PAIRS} expected)",
            reply.count, reply.total
        )));
    }
    let pairs = &reply.pairs[..count];
    if let Some(i) = pairs.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(malformed(format!("pair {i} has a non-finite coordinate")));
    }
    if reply.total > reply.count {
        tracing::warn!(
            "grasp planning found {} pairs for the {name}; one reply carries {count}: learning \
             over those",
            reply.total
        );
    }
    Ok(pairs.to_vec())
}

#[cfg(test)]
mod tests {
    use temper_protocol::{Header, Reason};

    use super::*;

    fn arm(outcome: u32, reason: &str) -> S0ArmStatus {
        S0ArmStatus {
            header: Header::new(1, 2),
            outcome,
            tool_pose: [0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 1.0],
            joints: [0.0; 7],
            duration_s: 1.5,
            reason: Reason::new(reason),
        }
    }

    fn gripper(outcome: u32, reason: &str) -> GripperStatus {
        GripperStatus {
            header: Header::new(1, 2),
            outcome,
            position: [0; 2],
            load: [0; 2],
            step: [0; 2],
            closed: [0; 2],
            clamped: [0; 2],
            device_time_ns: 0,
            reason: Reason::new(reason),
        }
    }

    fn pairs(outcome: u32, count: u32, total: u32, reason: &str) -> Box<GraspPairs> {
        let mut p = Box::new(GraspPairs {
            header: Header::new(1, 2),
            outcome,
            count,
            total,
            pairs: [[0.0; 6]; MAX_PAIRS],
            reason: Reason::new(reason),
        });
        for (i, pair) in p.pairs.iter_mut().enumerate() {
            let x = 0.3 + i as f64 * 1e-3;
            *pair = [x, -0.025, 0.02, x, 0.025, 0.02];
        }
        p
    }

    #[test]
    fn arm_statuses() {
        assert_eq!(
            arm_answer(&arm(0, ""), S0Step::Reach),
            Ok(ArmAnswer::Reached)
        );
        assert_eq!(
            arm_answer(&arm(1, "no IK for the side approach"), S0Step::Reach),
            Ok(ArmAnswer::Refused("no IK for the side approach".into()))
        );
        assert_eq!(
            arm_executed(&arm(1, "no reach plan is pending"), S0Step::Lift)
                .unwrap_err()
                .to_string(),
            "arm refused the lift goal: no reach plan is pending"
        );
        assert_eq!(
            arm_executed(&arm(2, "joint 3 stalled"), S0Step::Home)
                .unwrap_err()
                .to_string(),
            "arm faulted on the home goal: joint 3 stalled"
        );
        let e = arm_answer(&arm(9, ""), S0Step::Reach)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("malformed") && e.contains("unknown outcome 9"),
            "{e}"
        );
        assert_eq!(arm_executed(&arm(0, ""), S0Step::Home), Ok(()));
    }

    #[test]
    fn gripper_statuses() {
        assert_eq!(gripper_done(&gripper(0, ""), GripperOp::Close), Ok(()));
        assert_eq!(
            gripper_done(
                &gripper(1, "op 4 unknown to the coin model"),
                GripperOp::Close
            )
            .unwrap_err()
            .to_string(),
            "gripper rejected the close command: op 4 unknown to the coin model"
        );
        assert_eq!(
            gripper_done(&gripper(2, ""), GripperOp::Open),
            Err(ReplyError::GripperFault {
                op: "open",
                reason: "(no reason given)".into()
            })
        );
        let e = gripper_done(&gripper(5, ""), GripperOp::Open)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown outcome 5"), "{e}");
    }

    #[test]
    fn planned_pairs_come_in_order() {
        let got = grasp_pairs(&pairs(0, 84, 84, ""), ObjectKind::Cube).unwrap();
        assert_eq!(got.len(), 84);
        assert_eq!(got[3], [0.303, -0.025, 0.02, 0.303, 0.025, 0.02]);
        // Truncated: learned over what came.
        assert_eq!(
            grasp_pairs(&pairs(0, 256, 300, ""), ObjectKind::Pin)
                .unwrap()
                .len(),
            256
        );
    }

    #[test]
    fn failed_and_malformed_pair_replies_are_named() {
        let e = grasp_pairs(&pairs(1, 0, 0, "no fixture for the ball"), ObjectKind::Ball);
        assert_eq!(
            e.unwrap_err().to_string(),
            "grasp planning has no pairs for the ball: no fixture for the ball"
        );
        for (p, want) in [
            (pairs(3, 1, 1, ""), "unknown outcome 3"),
            (pairs(0, 0, 0, ""), "0 pairs carried of 0"),
            (pairs(0, 257, 257, ""), "257 pairs carried"),
            (pairs(0, 5, 4, ""), "5 pairs carried of 4"),
        ] {
            let e = grasp_pairs(&p, ObjectKind::Cube).unwrap_err().to_string();
            assert!(e.contains(want), "{e}");
        }
        let mut nan = pairs(0, 4, 4, "");
        nan.pairs[2][4] = f64::INFINITY;
        let e = grasp_pairs(&nan, ObjectKind::Cube).unwrap_err().to_string();
        assert!(e.contains("pair 2 has a non-finite"), "{e}");
        // Past `count`, garbage does not matter.
        let mut tail = pairs(0, 4, 4, "");
        tail.pairs[9][0] = f64::NAN;
        assert!(grasp_pairs(&tail, ObjectKind::Cube).is_ok());
    }
}
