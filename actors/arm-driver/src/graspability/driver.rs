//! One S0 arm goal in, one S0 arm status out (DESIGN "One S0 trial", steps 3, 5 and 7):
//! Reach plans the whole trial and moves to the grasp, Lift lifts that plan's grasp, Home
//! retreats and goes home. Refusals never move the arm; backend failures are faults.

use nalgebra::{Isometry3, Point3};
use temper_kinematics::cyton::{self, JointGrid, Joints};
use temper_protocol::Reason;
use temper_protocol::arm::ArmOutcome;
use temper_protocol::grasp::{ACTION_COUNT, Approach, GraspAction};
use temper_protocol::s0_scene::{pose_from_wire, pose_to_wire};
use temper_protocol::s0_trial::{S0ArmGoal, S0ArmStatus, S0Step};

use crate::backend::BackendFault;
use crate::graspability::approach::{PairGoal, pair_orientation};
use crate::graspability::backend::{ToolBackend, ToolMove};
use crate::graspability::grasp_plan::{Plan, plan_grasp, plan_home};
use crate::graspability::motion::MotionConfig;
use crate::graspability::motion_error::{Goal, MotionError};
use crate::graspability::trajectory::{TrajectoryError, joint_trajectory};

/// Why an S0 goal was refused; the arm did not move.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum S0Refusal {
    /// `step` is not an [`S0Step`].
    #[error("unknown S0 step {0} (expected 1 reach, 2 lift, 3 home)")]
    UnknownStep(u32),
    /// `action` is not an S0 action index.
    #[error("action index {0} is not one of the {ACTION_COUNT} S0 actions (0–5)")]
    UnknownAction(u32),
    /// The pair or the action cannot be carried out (unreachable, outside the workspace,
    /// malformed pair, …).
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// A planned step could not be timed.
    #[error("{goal}: no trajectory: {source}")]
    Trajectory {
        /// The goal.
        goal: Goal,
        /// Why.
        source: TrajectoryError,
    },
    /// A reach found the arm away from home (its last trial ended without Home) and no way back.
    #[error("the arm is not at home and cannot get there: {0}")]
    NotHome(MotionError),
    /// A lift with no reach since the last home.
    #[error("lift needs a pending reach, and none came since the last home")]
    NoReach,
    /// A second lift of the same reach.
    #[error("lift was already done for the pending reach; home comes next")]
    AlreadyLifted,
    /// A lift whose action is not the reach's.
    #[error("lift's action {lift} differs from the pending reach's action {reach}")]
    OtherAction {
        /// The lift's action index.
        lift: u32,
        /// The reach's.
        reach: u32,
    },
    /// A lift whose pair is not the reach's.
    #[error("lift's grasp pair differs from the pending reach's pair")]
    OtherPair,
}

/// How a goal failed.
enum Failure {
    Refused(S0Refusal),
    Fault(BackendFault),
}

impl From<S0Refusal> for Failure {
    fn from(e: S0Refusal) -> Self {
        Failure::Refused(e)
    }
}

impl From<MotionError> for Failure {
    fn from(e: MotionError) -> Self {
        Failure::Refused(S0Refusal::Motion(e))
    }
}

/// One motion about to be sent: the end of one step's trajectory.
#[derive(Debug, Clone, Copy)]
struct Leg {
    step: S0Step,
    joints: Joints,
    duration_s: f64,
}

/// The reached trial that Lift and Home continue.
#[derive(Debug, Clone)]
struct Pending {
    plan: Plan,
    /// Each plan step's trajectory duration, s, in plan order.
    durations: Vec<f64>,
    action: u32,
    pair: [f64; 6],
    lifted: bool,
}

impl Pending {
    fn leg(&self, goal: Goal, step: S0Step) -> Option<Leg> {
        let i = self.plan.steps.iter().position(|s| s.goal == goal)?;
        Some(Leg {
            step,
            joints: self.plan.steps[i].joints,
            duration_s: self.durations[i],
        })
    }
}

/// Serves S0 arm goals on a [`ToolBackend`].
///
/// \[I\] The driver starts believing the arm is at `motion.home_joints` (the simulator puts
/// its tool at home on every object reset). A Reach that finds the arm elsewhere (the last
/// trial ended without Home, e.g. aborted) first moves home, so that every trial is planned
/// from home and its poses do not depend on what happened before. After a fault the driver
/// assumes the arm went where it was sent.
///
/// With a [`JointGrid`] ([`S0Driver::with_joint_grid`]) every joint goal, home included, is
/// snapped onto the servos' counts before it is sent: the arm can stand nowhere else, and a
/// sim rig then gets exactly the goals a Dynamixel arm would.
pub struct S0Driver<B> {
    cfg: MotionConfig,
    grid: Option<JointGrid>,
    backend: B,
    position_tolerance_m: f64,
    orientation_tolerance_rad: f64,
    joints: Joints,
    tool_pose: [f64; 7],
    pending: Option<Pending>,
}

impl<B: ToolBackend> S0Driver<B> {
    /// A driver planning with `cfg` (validated) and moving `backend`; a motion that ends more
    /// than the tolerances from its commanded pose is a fault.
    pub fn new(
        cfg: MotionConfig,
        backend: B,
        position_tolerance_m: f64,
        orientation_tolerance_rad: f64,
    ) -> Self {
        let joints = cfg.home_joints;
        Self {
            tool_pose: pose_to_wire(&cyton::fk(&joints)),
            cfg,
            grid: None,
            backend,
            position_tolerance_m,
            orientation_tolerance_rad,
            joints,
            pending: None,
        }
    }

    /// This driver commanding only joints on `grid` (home snapped onto it too).
    pub fn with_joint_grid(mut self, grid: JointGrid) -> Self {
        let home = grid.snap(&self.cfg.home_joints);
        self.cfg.home_joints = home;
        self.joints = home;
        self.tool_pose = pose_to_wire(&cyton::fk(&home));
        self.grid = Some(grid);
        self
    }

    /// The joints the driver believes the arm is at, rad.
    pub fn joints(&self) -> Joints {
        self.joints
    }

    /// Whether a reached trial waits for its Lift or Home.
    pub fn has_pending_plan(&self) -> bool {
        self.pending.is_some()
    }

    /// The backend.
    pub fn backend(&self) -> &B {
        &self.backend
    }

    /// The backend, to act on its device between goals (tests: a twin rig).
    pub fn backend_mut(&mut self) -> &mut B {
        &mut self.backend
    }

    /// Serves one goal; the status echoes the goal's header.
    pub fn handle(&mut self, goal: &S0ArmGoal) -> S0ArmStatus {
        let h = goal.header;
        let _span = tracing::debug_span!("s0_arm_goal", trace = h.trace_id, seq = h.seq).entered();
        self.backend.set_trace(h.trace_id);
        let result = match S0Step::from_wire(goal.step) {
            None => Err(S0Refusal::UnknownStep(goal.step).into()),
            Some(S0Step::Reach) => self.reach(goal),
            Some(S0Step::Lift) => self.lift(goal),
            Some(S0Step::Home) => self.home(),
        };
        let (outcome, duration_s, reason) = match result {
            Ok(d) => {
                tracing::debug!("S0 step {} done in {d:.3} s", goal.step);
                (ArmOutcome::Reached, d, String::new())
            }
            Err(Failure::Refused(r)) => {
                // A learner tries unreachable actions as part of learning: the refusal goes back
                // to it (and into its trial record as a failure), not to the operator's console.
                tracing::info!("S0 arm goal {} (step {}) refused: {r}", h.seq, goal.step);
                (ArmOutcome::Refused, 0.0, r.to_string())
            }
            Err(Failure::Fault(f)) => {
                tracing::warn!("S0 arm goal {} (step {}) faulted: {f}", h.seq, goal.step);
                self.pending = None;
                self.tool_pose = [f64::NAN; 7];
                (ArmOutcome::Fault, 0.0, f.to_string())
            }
        };
        S0ArmStatus {
            header: h.reply(),
            outcome: outcome as u32,
            tool_pose: self.tool_pose,
            joints: self.joints,
            duration_s,
            reason: Reason::new(&reason),
        }
    }

    fn reach(&mut self, goal: &S0ArmGoal) -> Result<f64, Failure> {
        let action = decode_action(goal.action)?;
        let pair = pair_goal(&goal.pair);
        if self.pending.is_some() {
            tracing::warn!("a reach came while the last trial's plan was pending: it is replaced");
        }
        let mut legs = Vec::with_capacity(3);
        if self.joints != self.cfg.home_joints {
            tracing::warn!("a reach found the arm away from home: homing first");
            let home = plan_home(&self.joints, &self.cfg).map_err(S0Refusal::NotHome)?;
            let duration_s = self.duration(Goal::Home, &self.joints, &home.path)?;
            legs.push(Leg {
                step: S0Step::Home,
                joints: home.joints,
                duration_s,
            });
        }
        let plan = plan_grasp(&pair, &action, &self.cfg.home_joints, &self.cfg)?;
        let mut durations = Vec::with_capacity(plan.steps.len());
        let mut from = plan.start;
        for step in &plan.steps {
            durations.push(self.duration(step.goal, &from, &step.path)?);
            from = step.joints;
        }
        let pending = Pending {
            plan,
            durations,
            action: goal.action,
            pair: goal.pair,
            lifted: false,
        };
        legs.extend(
            [Goal::PreGrasp, Goal::Grasp]
                .into_iter()
                .filter_map(|g| pending.leg(g, S0Step::Reach)),
        );
        let total = self.execute(&legs, action.approach())?;
        self.pending = Some(pending);
        Ok(total)
    }

    fn lift(&mut self, goal: &S0ArmGoal) -> Result<f64, Failure> {
        decode_action(goal.action)?;
        let p = self.pending.as_ref().ok_or(S0Refusal::NoReach)?;
        if p.lifted {
            return Err(S0Refusal::AlreadyLifted.into());
        }
        if p.action != goal.action {
            return Err(S0Refusal::OtherAction {
                lift: goal.action,
                reach: p.action,
            }
            .into());
        }
        if p.pair != goal.pair {
            return Err(S0Refusal::OtherPair.into());
        }
        let approach = p.plan.action.approach();
        let legs: Vec<Leg> = p.leg(Goal::Lift, S0Step::Lift).into_iter().collect();
        let total = self.execute(&legs, approach)?;
        if let Some(p) = self.pending.as_mut() {
            p.lifted = true;
        }
        Ok(total)
    }

    fn home(&mut self) -> Result<f64, Failure> {
        let (legs, approach) = match &self.pending {
            Some(p) if p.lifted => (
                [Goal::Retreat, Goal::Home]
                    .into_iter()
                    .filter_map(|g| p.leg(g, S0Step::Home))
                    .collect(),
                p.plan.action.approach(),
            ),
            // No plan (a refused reach, a second home) or not lifted: the free move home from
            // where the arm is, checked on the way.
            other => {
                let approach = other
                    .as_ref()
                    .map_or(Approach::TopDown, |p| p.plan.action.approach());
                let home = plan_home(&self.joints, &self.cfg)?;
                let duration_s = self.duration(Goal::Home, &self.joints, &home.path)?;
                let leg = Leg {
                    step: S0Step::Home,
                    joints: home.joints,
                    duration_s,
                };
                (vec![leg], approach)
            }
        };
        self.pending = None;
        self.execute(&legs, approach)
    }

    /// The duration of the speed-limited trajectory from `from` along `path`, s.
    fn duration(&self, goal: Goal, from: &Joints, path: &[Joints]) -> Result<f64, S0Refusal> {
        joint_trajectory(from, path, &self.cfg.speeds)
            .map(|t| t.duration_s())
            .map_err(|source| S0Refusal::Trajectory { goal, source })
    }

    /// Sends each leg in turn; returns their total duration, s.
    fn execute(&mut self, legs: &[Leg], approach: Approach) -> Result<f64, Failure> {
        let mut total = 0.0;
        for leg in legs {
            let joints = self.grid.map_or(leg.joints, |g| g.snap(&leg.joints));
            let pose = cyton::fk(&joints);
            let m = ToolMove {
                tool_pose: pose_to_wire(&pose),
                joints,
                duration_s: leg.duration_s,
                step: leg.step,
                approach,
            };
            self.joints = joints;
            let state = self.backend.move_tool(&m).map_err(Failure::Fault)?;
            self.verify(&pose, &state.tool_pose)
                .map_err(Failure::Fault)?;
            tracing::debug!(holding = state.holding, "tool at {:?}", state.tool_pose);
            self.tool_pose = state.tool_pose;
            total += leg.duration_s;
        }
        Ok(total)
    }

    fn verify(&self, commanded: &Isometry3<f64>, reported: &[f64; 7]) -> Result<(), BackendFault> {
        let got = pose_from_wire(*reported).ok_or(BackendFault::BadToolPose(*reported))?;
        let miss = (got.translation.vector - commanded.translation.vector).norm();
        let angle = commanded.rotation.angle_to(&got.rotation);
        if miss > self.position_tolerance_m || angle > self.orientation_tolerance_rad {
            return Err(BackendFault::MissedToolPose {
                miss_mm: miss * 1e3,
                angle_deg: angle.to_degrees(),
                limit_mm: self.position_tolerance_m * 1e3,
                limit_deg: self.orientation_tolerance_rad.to_degrees(),
            });
        }
        Ok(())
    }
}

fn decode_action(index: u32) -> Result<GraspAction, S0Refusal> {
    usize::try_from(index)
        .ok()
        .and_then(GraspAction::from_index)
        .ok_or(S0Refusal::UnknownAction(index))
}

/// The wire pair (p₁, p₂) as a [`PairGoal`] with its φ (science §2.4); a non-finite pair is refused
/// by the planner, naming it.
fn pair_goal(w: &[f64; 6]) -> PairGoal {
    let p1 = Point3::new(w[0], w[1], w[2]);
    let p2 = Point3::new(w[3], w[4], w[5]);
    PairGoal {
        p1,
        p2,
        phi: pair_orientation(&p1, &p2),
    }
}

#[cfg(test)]
#[path = "driver_tests.rs"]
mod tests;
