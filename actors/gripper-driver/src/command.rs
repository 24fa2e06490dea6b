//! Decoding a gripper command's wire values, and why a command is rejected before it touches
//! the servos (both grippers: S1's two fingers and S0's Cyton gripper).

use temper_protocol::gripper::{FingerAction, GripperCommand, GripperOp};

/// A decoded [`GripperCommand`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GripperRequest {
    /// Open both fingers fully.
    Open,
    /// Apply one S1 Table I action.
    Step(FingerAction),
    /// Report without moving.
    Query,
    /// S0: close the Cyton gripper.
    Close,
}

/// Why a command was rejected before touching the servos.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum CommandError {
    /// `op` is not a [`GripperOp`].
    #[error("unknown gripper op {0} (expected 1 open, 2 step, 3 query, 4 close)")]
    UnknownOp(u32),
    /// [`GripperOp::Close`] sent to the S1 two-finger gripper.
    #[error(
        "close (op 4) is the S0 Cyton gripper's op; the S1 two-finger gripper closes by steps (op 2)"
    )]
    CloseOnTwoFinger,
    /// [`GripperOp::Step`] sent to the Cyton gripper.
    #[error("step (op 2) is an S1 two-finger action; the Cyton gripper takes open, close or query")]
    StepOnCyton,
    /// `action` is not an S1 Table I action.
    #[error("unknown finger action {0} (S1 Table I has 0, 1, 2)")]
    UnknownAction(u32),
}

/// Decodes a command's wire values.
pub fn decode(cmd: &GripperCommand) -> Result<GripperRequest, CommandError> {
    match GripperOp::from_wire(cmd.op) {
        Some(GripperOp::Open) => Ok(GripperRequest::Open),
        Some(GripperOp::Query) => Ok(GripperRequest::Query),
        Some(GripperOp::Close) => Ok(GripperRequest::Close),
        Some(GripperOp::Step) => FingerAction::from_index(cmd.action)
            .map(GripperRequest::Step)
            .ok_or(CommandError::UnknownAction(cmd.action)),
        None => Err(CommandError::UnknownOp(cmd.op)),
    }
}
