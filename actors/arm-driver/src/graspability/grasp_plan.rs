//! One S0 trial's arm plan: pre-grasp, grasp, lift, retreat, home, each pose solved by IK
//! and checked against the workspace, the straight segments solved every `path_step_m`.

use nalgebra::{Point3, UnitQuaternion};
use temper_kinematics::cyton::{self, IkError, IkOptions, Joints};

use crate::graspability::approach::{self, GraspAction, PairGoal};
use crate::graspability::motion::MotionConfig;
use crate::graspability::motion_error::{Goal, MotionError};
use crate::graspability::segment::{PlanStep, check_start, free_move, straight_move, sweep};
use crate::graspability::trajectory::{self, Trajectory, TrajectoryError};

/// A checked S0 trial motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The configuration the plan starts from.
    pub start: Joints,
    /// The action it carries out.
    pub action: GraspAction,
    /// One step per [`Goal`], in order.
    pub steps: Vec<PlanStep>,
}

impl Plan {
    /// The step of `goal`.
    pub fn step(&self, goal: Goal) -> Option<&PlanStep> {
        self.steps.iter().find(|s| s.goal == goal)
    }

    /// The trajectory of `goal`'s step, from the previous step's end (or the start).
    pub fn trajectory(
        &self,
        goal: Goal,
        cfg: &MotionConfig,
    ) -> Option<Result<Trajectory, TrajectoryError>> {
        let i = self.steps.iter().position(|s| s.goal == goal)?;
        let from = if i == 0 {
            self.start
        } else {
            self.steps[i - 1].joints
        };
        Some(trajectory::joint_trajectory(
            &from,
            &self.steps[i].path,
            &cfg.speeds,
        ))
    }
}

/// Plans the whole trial for one hand orientation from the pre-grasp configuration `pre`.
fn plan_with(
    from: &Joints,
    pre: Joints,
    poses: &approach::GraspPoses,
    action: &GraspAction,
    cfg: &MotionConfig,
) -> Result<Plan, MotionError> {
    let pre = free_move(Goal::PreGrasp, from, pre, cfg)?;
    let grasp = straight_move(Goal::Grasp, &pre, &poses.grasp, cfg)?;
    let lift = straight_move(Goal::Lift, &grasp, &poses.lift, cfg)?;
    let retreat = straight_move(Goal::Retreat, &lift, &poses.retreat, cfg)?;
    let home_q = cfg.home_joints;
    sweep(Goal::Home, &retreat.joints, &home_q, cfg)?;
    let home = PlanStep {
        goal: Goal::Home,
        pose: cyton::fk(&home_q),
        joints: home_q,
        path: vec![home_q],
    };
    Ok(Plan {
        start: *from,
        action: *action,
        steps: vec![pre, grasp, lift, retreat, home],
    })
}

/// How far an attempt got: the goal it failed at, then how far into that goal (no
/// configuration, part of the straight path, a configuration outside the workspace, the way
/// there outside it).
fn progress(e: &MotionError) -> (Option<Goal>, u8) {
    let stage = match e {
        MotionError::Pair(_) | MotionError::Start { .. } | MotionError::Ik { .. } => 0,
        MotionError::Path { .. } => 1,
        MotionError::Workspace { .. } => 2,
        MotionError::Sweep { .. } => 3,
    };
    (e.goal(), stage)
}

/// The motion of one S0 trial (science §3.1 action A = [|R_v|, ω] on grasp pair ρ) from the arm's
/// configuration `from`: checks the pair and the grasp against the workspace, then tries the
/// hand either way round about the approach axis, each from every IK start of the pre-grasp
/// ([`cyton::ik_starts`]); the first that works is the plan. When nothing does, the error is
/// the one of the attempt that got furthest (the first on a tie).
pub fn plan_grasp(
    pair: &PairGoal,
    action: &GraspAction,
    from: &Joints,
    cfg: &MotionConfig,
) -> Result<Plan, MotionError> {
    check_start(from)?;
    let closing = pair.closing_line(cfg.phi_tolerance_deg.to_radians())?;
    let unturned =
        approach::grasp_poses(pair, action, &UnitQuaternion::identity(), &cfg.distances());
    let grasp_point = Point3::from(unturned.grasp.translation.vector);
    cfg.workspace
        .check_grasp(&grasp_point, pair.width())
        .map_err(|violation| MotionError::Workspace {
            goal: Goal::Grasp,
            violation,
        })?;
    let a =
        approach::approach_direction(action.approach(), &closing, &grasp_point, &Point3::origin());
    let single = IkOptions {
        restarts: false,
        ..cfg.ik
    };
    let mut furthest: Option<MotionError> = None;
    for rotation in approach::hand_rotations(&a, &closing) {
        let poses = approach::grasp_poses(pair, action, &rotation, &cfg.distances());
        // Each IK start gives the pre-grasp its own posture; a posture that runs into a joint
        // limit on the straight segments may be replaced by the next.
        for start in cyton::ik_starts(&poses.pre_grasp, from, cfg.ik.restarts) {
            let planned = cyton::ik(&poses.pre_grasp, &start, &single)
                .map_err(|source| MotionError::Ik {
                    goal: Goal::PreGrasp,
                    source,
                })
                .and_then(|pre| plan_with(from, pre, &poses, action, cfg));
            match planned {
                Ok(plan) => return Ok(plan),
                Err(e) if furthest.as_ref().is_none_or(|f| progress(&e) > progress(f)) => {
                    furthest = Some(e)
                }
                Err(_) => {}
            }
        }
    }
    match furthest {
        // Report the pre-grasp's failure over all starts, as `ik` itself names it.
        Some(MotionError::Ik {
            goal: Goal::PreGrasp,
            source,
        }) => {
            let rotation = approach::hand_rotations(&a, &closing)[0];
            let poses = approach::grasp_poses(pair, action, &rotation, &cfg.distances());
            let source = cyton::ik(&poses.pre_grasp, from, &cfg.ik)
                .err()
                .unwrap_or(source);
            Err(MotionError::Ik {
                goal: Goal::PreGrasp,
                source,
            })
        }
        Some(e) => Err(e),
        // Not reached: two hand rotations and at least one start each always leave an error.
        None => Err(MotionError::Ik {
            goal: Goal::PreGrasp,
            source: IkError::NoConvergence {
                starts: 0,
                position_error_m: f64::NAN,
                orientation_error_rad: f64::NAN,
            },
        }),
    }
}

/// The free move from `from` to the home configuration, checked on the way.
pub fn plan_home(from: &Joints, cfg: &MotionConfig) -> Result<PlanStep, MotionError> {
    check_start(from)?;
    let q = cfg.home_joints;
    sweep(Goal::Home, from, &q, cfg)?;
    Ok(PlanStep {
        goal: Goal::Home,
        pose: cyton::fk(&q),
        joints: q,
        path: vec![q],
    })
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;
    use temper_protocol::s0_world::PRESENT_AT;

    use super::*;
    use crate::graspability::approach::{Approach, PairError, pair_orientation};
    use temper_kinematics::cyton::JOINT_COUNT;

    fn pair(p1: [f64; 3], p2: [f64; 3]) -> PairGoal {
        let (p1, p2) = (Point3::from(p1), Point3::from(p2));
        PairGoal {
            p1,
            p2,
            phi: pair_orientation(&p1, &p2),
        }
    }

    /// A cube pair across the object's place at height `z`, turned by `phi`.
    fn cube_pair(z: f64, phi: f64) -> PairGoal {
        let [x, y] = PRESENT_AT;
        let d = Vector3::new(phi.cos(), phi.sin(), 0.0) * 0.025;
        pair([x - d.x, y - d.y, z], [x + d.x, y + d.y, z])
    }

    fn plan(p: &PairGoal, approach: Approach, slide_cm: u8) -> Result<Plan, MotionError> {
        let cfg = MotionConfig::default();
        plan_grasp(
            p,
            &GraspAction::new(slide_cm, approach).expect("a valid slide"),
            &cfg.home_joints,
            &cfg,
        )
    }

    fn assert_sound(plan: &Plan, p: &PairGoal, approach: Approach, slide_cm: u8) {
        let cfg = MotionConfig::default();
        let goals: Vec<Goal> = plan.steps.iter().map(|s| s.goal).collect();
        assert_eq!(
            goals,
            [
                Goal::PreGrasp,
                Goal::Grasp,
                Goal::Lift,
                Goal::Retreat,
                Goal::Home
            ]
        );
        let grasp = plan.step(Goal::Grasp).unwrap();
        let mut want = p.midpoint() + Vector3::x() * (f64::from(slide_cm) / 100.0);
        // The configured grasp depth lowers the closing line (not below its floor).
        want.z = (want.z - cfg.grasp_depth_m).max(want.z.min(cfg.min_grasp_height_m));
        assert!(
            (grasp.pose.translation.vector - want.coords).norm() <= 1e-3,
            "grasp point"
        );
        // The closing line along p1–p2 (either way round), the approach as asked, within 1°.
        let closing = (p.p2 - p.p1).normalize();
        let x = grasp.pose.rotation * Vector3::x();
        let z = grasp.pose.rotation * Vector3::z();
        assert!(
            x.dot(&closing).abs() >= 1f64.to_radians().cos(),
            "closing line {x:?}"
        );
        match approach {
            Approach::TopDown => assert!(z.dot(&-Vector3::z()) >= 1f64.to_radians().cos()),
            Approach::Side => {
                assert!(z.z.abs() <= 1f64.to_radians().sin() && z.dot(&closing).abs() < 0.02)
            }
        }
        let lift = plan.step(Goal::Lift).unwrap().pose.translation.vector;
        assert!((lift - want.coords - Vector3::z() * 0.08).norm() <= 2e-3);
        let pre = plan.step(Goal::PreGrasp).unwrap().pose.translation.vector;
        assert!((pre - want.coords + z * 0.06).norm() <= 2e-3);
        let mut prev = plan.start;
        for step in &plan.steps {
            for q in &step.path {
                assert!(cyton::within_limits(q));
                if step.goal != Goal::PreGrasp && step.goal != Goal::Home {
                    let jump = (0..JOINT_COUNT)
                        .map(|i| (q[i] - prev[i]).abs())
                        .fold(0.0, f64::max);
                    assert!(jump < 0.2, "{} path jumps {jump} rad", step.goal);
                }
                prev = *q;
            }
            let tr = plan.trajectory(step.goal, &cfg).unwrap().unwrap();
            assert_eq!(tr.end(), Some(&step.joints));
        }
    }

    #[test]
    fn cube_grasps_from_the_top_and_the_side_plan_for_every_slide() {
        for slide in [0, 1, 2] {
            for phi in [0.0, 0.7, 2.2] {
                let p = cube_pair(0.025, phi);
                let top = plan(&p, Approach::TopDown, slide)
                    .unwrap_or_else(|e| panic!("top φ {phi} slide {slide}: {e}"));
                assert_sound(&top, &p, Approach::TopDown, slide);
            }
            // A pair pointing at the base: the side approach comes across it, along +y.
            let p = cube_pair(0.03, 0.0);
            let side = plan(&p, Approach::Side, slide)
                .unwrap_or_else(|e| panic!("side slide {slide}: {e}"));
            assert_sound(&side, &p, Approach::Side, slide);
        }
    }

    #[test]
    fn a_pin_grasped_at_its_head_lifts_and_retreats() {
        let p = cube_pair(0.11, 1.0);
        let plan = plan(&p, Approach::TopDown, 2).unwrap();
        assert_sound(&plan, &p, Approach::TopDown, 2);
    }

    #[test]
    fn refusals_name_the_goal_and_the_limit() {
        // science §2.5: 0.46 m from the base is past the 0.45 m grasp reach.
        let far = pair([0.44, -0.01, 0.03], [0.48, 0.01, 0.03]);
        let e = plan(&far, Approach::Side, 0).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("grasp: the grasp point is 0.460 m from the base"),
            "{e}"
        );
        // Top-down at 0.40 m: the wrist would be past upper arm + forearm already at the pre-grasp.
        let out = pair([0.39, 0.0, 0.03], [0.41, 0.0, 0.03]);
        let e = plan(&out, Approach::TopDown, 0).unwrap_err();
        assert!(
            matches!(
                e,
                MotionError::Ik {
                    goal: Goal::PreGrasp,
                    source: IkError::WristBeyondReach { .. }
                }
            ),
            "{e}"
        );
        assert!(
            e.to_string()
                .starts_with("pre-grasp: unreachable in this orientation"),
            "{e}"
        );
        // 2 mm above the table from the top: the pre-grasp is fine, the fingers reach the
        // table on the way down.
        let low = cube_pair(0.002, 0.3);
        let e = plan(&low, Approach::TopDown, 0).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("grasp: a finger reaches down to z = 0.00"),
            "{e}"
        );
        // A pair wider than the aperture.
        let wide = pair([0.26, 0.0, 0.04], [0.34, 0.0, 0.04]);
        assert!(
            plan(&wide, Approach::TopDown, 0)
                .unwrap_err()
                .to_string()
                .starts_with("grasp: the pair is 0.080 m wide")
        );
    }

    #[test]
    fn malformed_pairs_actions_and_starts_are_refused() {
        let cfg = MotionConfig::default();
        let mut p = cube_pair(0.025, 0.5);
        let top = GraspAction::new(0, Approach::TopDown).unwrap();
        // A slide outside 0, 1, 2 cm cannot even be built (temper_protocol::grasp).
        assert_eq!(
            GraspAction::new(5, Approach::TopDown)
                .unwrap_err()
                .to_string(),
            "slide |R_v| = 5 cm is not one of the S0 actions' 0, 1, 2 cm"
        );
        p.phi += 0.1;
        assert!(matches!(
            plan_grasp(&p, &top, &cfg.home_joints, &cfg),
            Err(MotionError::Pair(PairError::Orientation { .. }))
        ));
        let mut start = cfg.home_joints;
        start[3] = f64::NAN;
        let e = plan_grasp(&cube_pair(0.025, 0.5), &top, &start, &cfg).unwrap_err();
        assert!(
            e.to_string().starts_with("start: elbow_pitch = NaN rad"),
            "{e}"
        );
        assert!(matches!(
            plan_home(&start, &cfg),
            Err(MotionError::Start {
                joint: "elbow_pitch",
                ..
            })
        ));
        let home = plan_home(&cyton::READY, &cfg).unwrap();
        assert_eq!(home.joints, cfg.home_joints);
    }
}
