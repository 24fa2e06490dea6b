//! The checked pieces of an S0 arm plan: free joint-space moves and straight tool moves, every
//! configuration within the joint limits and the workspace.

use nalgebra::Isometry3;
use temper_kinematics::cyton::{self, IkOptions, JOINT_COUNT, JOINT_NAMES, Joints};

use crate::graspability::motion::MotionConfig;
use crate::graspability::motion_error::{Goal, MotionError};

/// One goal of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanStep {
    /// Which goal.
    pub goal: Goal,
    /// The tool pose at the goal, world frame (`cyton::fk(&joints)`).
    pub pose: Isometry3<f64>,
    /// The configuration at the goal.
    pub joints: Joints,
    /// Configurations from the previous step's end (exclusive) to `joints` (inclusive): one
    /// entry for a free move, one per `path_step_m` along a straight segment.
    pub path: Vec<Joints>,
}

/// Checks the fingers and links at every `sweep_step_rad` of the joint-space move `a` → `b`.
pub(crate) fn sweep(
    goal: Goal,
    a: &Joints,
    b: &Joints,
    cfg: &MotionConfig,
) -> Result<(), MotionError> {
    let dq = (0..JOINT_COUNT)
        .map(|i| (b[i] - a[i]).abs())
        .fold(0.0, f64::max);
    let n = ((dq / cfg.sweep_step_rad).ceil() as usize).max(1);
    for k in 1..n {
        let s = k as f64 / n as f64;
        let q: Joints = std::array::from_fn(|i| a[i] + (b[i] - a[i]) * s);
        cfg.workspace
            .check_arm(&q, &cyton::fk(&q))
            .map_err(|violation| MotionError::Sweep {
                goal,
                fraction: s,
                violation,
            })?;
    }
    Ok(())
}

/// A free move from `from` to the configuration `joints` (already solved for `goal`'s pose),
/// the pose and the way there checked.
pub(crate) fn free_move(
    goal: Goal,
    from: &Joints,
    joints: Joints,
    cfg: &MotionConfig,
) -> Result<PlanStep, MotionError> {
    let pose = cyton::fk(&joints);
    cfg.workspace
        .check_arm(&joints, &pose)
        .map_err(|violation| MotionError::Workspace { goal, violation })?;
    sweep(goal, from, &joints, cfg)?;
    Ok(PlanStep {
        goal,
        pose,
        joints,
        path: vec![joints],
    })
}

/// A straight move of the tool from `from` to `target`, solved every `path_step_m` by IK
/// continued from the previous waypoint (no restarts, so the arm keeps its posture).
pub(crate) fn straight_move(
    goal: Goal,
    from: &PlanStep,
    target: &Isometry3<f64>,
    cfg: &MotionConfig,
) -> Result<PlanStep, MotionError> {
    let length = (target.translation.vector - from.pose.translation.vector).norm();
    let n = ((length / cfg.path_step_m).ceil() as usize).max(1);
    let opts = IkOptions {
        restarts: false,
        ..cfg.ik
    };
    let mut q = from.joints;
    let mut path = Vec::with_capacity(n);
    for k in 1..=n {
        let s = k as f64 / n as f64;
        let pose = from.pose.lerp_slerp(target, s);
        q = cyton::ik(&pose, &q, &opts).map_err(|source| MotionError::Path {
            goal,
            at_m: length * s,
            source,
        })?;
        cfg.workspace
            .check_arm(&q, &cyton::fk(&q))
            .map_err(|violation| MotionError::Workspace { goal, violation })?;
        path.push(q);
    }
    Ok(PlanStep {
        goal,
        pose: cyton::fk(&q),
        joints: q,
        path,
    })
}

/// Refuses a start configuration that is not finite or outside the joint limits.
pub(crate) fn check_start(from: &Joints) -> Result<(), MotionError> {
    match (0..JOINT_COUNT).find(|&i| {
        let [lo, hi] = cyton::JOINT_LIMITS[i];
        !(lo..=hi).contains(&from[i])
    }) {
        Some(i) => Err(MotionError::Start {
            joint: JOINT_NAMES[i],
            value: from[i],
        }),
        None => Ok(()),
    }
}
