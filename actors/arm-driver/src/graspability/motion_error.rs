//! Why an S0 arm motion is refused: every error names the goal and the broken limit.

use std::fmt;

use temper_kinematics::cyton::IkError;

use crate::graspability::approach::PairError;
use crate::graspability::workspace::WorkspaceViolation;

/// The arm goals of one S0 trial, in the order they run (DESIGN.md arm-driver inputs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Goal {
    /// Open fingers, back from the grasp along the approach.
    PreGrasp,
    /// Straight along the approach onto the pair.
    Grasp,
    /// Straight up.
    Lift,
    /// Straight back along the approach.
    Retreat,
    /// The home configuration.
    Home,
}

impl fmt::Display for Goal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Goal::PreGrasp => "pre-grasp",
            Goal::Grasp => "grasp",
            Goal::Lift => "lift",
            Goal::Retreat => "retreat",
            Goal::Home => "home",
        })
    }
}

/// Why a trial's motion was refused; every variant names the goal and the broken limit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MotionError {
    /// The grasp pair or the action is malformed.
    #[error("grasp pair: {0}")]
    Pair(#[from] PairError),
    /// The arm's current configuration is unusable as a start.
    #[error("start: {joint} = {value} rad is not finite or outside its limits")]
    Start {
        /// The joint.
        joint: &'static str,
        /// Its value.
        value: f64,
    },
    /// A goal pose breaks the workspace envelope.
    #[error("{goal}: {violation}")]
    Workspace {
        /// The goal.
        goal: Goal,
        /// The broken limit.
        violation: WorkspaceViolation,
    },
    /// The free joint-space move to a goal breaks the workspace on the way.
    #[error("{goal}: on the way there ({:.0} %), {violation}", .fraction * 100.0)]
    Sweep {
        /// The goal.
        goal: Goal,
        /// How far along the move, 0–1.
        fraction: f64,
        /// The broken limit.
        violation: WorkspaceViolation,
    },
    /// No joint configuration reaches a goal pose.
    #[error("{goal}: {source}")]
    Ik {
        /// The goal.
        goal: Goal,
        /// Why IK failed.
        source: IkError,
    },
    /// The straight segment to a goal cannot be followed.
    #[error("{goal}: the straight path stops {at_m:.3} m along: {source}")]
    Path {
        /// The goal.
        goal: Goal,
        /// Distance along the segment of the first unreachable waypoint, m.
        at_m: f64,
        /// Why IK failed there.
        source: IkError,
    },
}

impl MotionError {
    /// The goal the error is about (`None` for a malformed pair or start).
    pub fn goal(&self) -> Option<Goal> {
        match self {
            MotionError::Pair(_) | MotionError::Start { .. } => None,
            MotionError::Workspace { goal, .. }
            | MotionError::Sweep { goal, .. }
            | MotionError::Ik { goal, .. }
            | MotionError::Path { goal, .. } => Some(*goal),
        }
    }
}
