//! Unit tests of [`super::S0Driver`] on an in-memory tool backend (no IPC).

use nalgebra::Vector3;
use temper_protocol::Header;
use temper_protocol::s0_world::PRESENT_AT;

use super::*;
use crate::graspability::backend::ToolState;

/// Records every motion; the tool goes where it is sent (plus an offset), or fails when told.
#[derive(Default)]
struct FakeTool {
    moves: Vec<ToolMove>,
    offset_m: f64,
    fail: Option<BackendFault>,
    trace: u64,
}

impl ToolBackend for FakeTool {
    fn move_tool(&mut self, m: &ToolMove) -> Result<ToolState, BackendFault> {
        self.moves.push(*m);
        if let Some(f) = &self.fail {
            return Err(f.clone());
        }
        let mut tool_pose = m.tool_pose;
        tool_pose[0] += self.offset_m;
        Ok(ToolState {
            tool_pose,
            holding: false,
            device_time_ns: 0,
        })
    }
    fn set_trace(&mut self, trace_id: u64) {
        self.trace = trace_id;
    }
}

fn driver() -> S0Driver<FakeTool> {
    S0Driver::new(
        MotionConfig::default(),
        FakeTool::default(),
        0.005,
        1f64.to_radians(),
    )
}

/// A 5 cm cube's pair across the object's place at half its height, turned by `phi`.
fn cube_pair(phi: f64) -> [f64; 6] {
    let [x, y] = PRESENT_AT;
    let (dx, dy) = (phi.cos() * 0.025, phi.sin() * 0.025);
    [x - dx, y - dy, 0.025, x + dx, y + dy, 0.025]
}

fn goal(seq: u64, step: S0Step, action: u32, pair: [f64; 6]) -> S0ArmGoal {
    S0ArmGoal {
        header: Header::new(seq, 900 + seq),
        step: step as u32,
        action,
        pair,
    }
}

fn outcome(s: &S0ArmStatus) -> Option<ArmOutcome> {
    ArmOutcome::from_wire(s.outcome)
}

fn steps(d: &S0Driver<FakeTool>) -> Vec<S0Step> {
    d.backend().moves.iter().map(|m| m.step).collect()
}

#[test]
fn a_reachable_cube_pair_reaches_then_lifts_then_homes() {
    let mut d = driver();
    let pair = cube_pair(0.7);
    // Action 3: slide 1 cm, side approach; action 0: top-down, no slide.
    for (action, approach) in [(0, Approach::TopDown), (3, Approach::Side)] {
        let before = d.backend().moves.len();
        let s = d.handle(&goal(1, S0Step::Reach, action, pair));
        assert_eq!(outcome(&s), Some(ArmOutcome::Reached), "{:?}", s.reason);
        assert_eq!((s.header.seq, s.header.trace_id), (1, 901));
        assert_eq!(d.backend().trace, 901);
        assert!(s.reason.is_empty() && d.has_pending_plan());
        let m = &d.backend().moves[before..];
        assert_eq!(m.len(), 2, "pre-grasp and grasp");
        assert!(
            m.iter()
                .all(|m| m.step == S0Step::Reach && m.approach == approach)
        );
        // Each motion's pose is FK of its joints; the grasp sits on the slid midpoint.
        for m in m {
            assert_eq!(m.tool_pose, pose_to_wire(&cyton::fk(&m.joints)));
            assert!(m.duration_s > 0.0);
        }
        let slide = if action == 3 { 0.01 } else { 0.0 };
        // The closing line runs the grasp depth below the pair, not below its floor.
        let m_cfg = crate::graspability::motion::MotionConfig::default();
        let z = (0.025 - m_cfg.grasp_depth_m).max(0.025f64.min(m_cfg.min_grasp_height_m));
        let want = Vector3::new(PRESENT_AT[0] + slide, PRESENT_AT[1], z);
        let at = Vector3::new(m[1].tool_pose[0], m[1].tool_pose[1], m[1].tool_pose[2]);
        assert!((at - want).norm() < 1e-3, "grasp at {at:?}");
        assert_eq!(s.tool_pose, m[1].tool_pose);
        assert_eq!(s.joints, m[1].joints);
        assert!((s.duration_s - (m[0].duration_s + m[1].duration_s)).abs() < 1e-12);

        let s = d.handle(&goal(2, S0Step::Lift, action, pair));
        assert_eq!(outcome(&s), Some(ArmOutcome::Reached), "{:?}", s.reason);
        let lift = d.backend().moves[before + 2];
        assert_eq!((lift.step, lift.approach), (S0Step::Lift, approach));
        assert!((lift.tool_pose[2] - (z + 0.08)).abs() < 2e-3, "{lift:?}");
        assert_eq!(s.duration_s, lift.duration_s);

        let s = d.handle(&goal(3, S0Step::Home, action, pair));
        assert_eq!(outcome(&s), Some(ArmOutcome::Reached), "{:?}", s.reason);
        let m = &d.backend().moves[before + 3..];
        assert_eq!(m.len(), 2, "retreat and home");
        assert!(m.iter().all(|m| m.step == S0Step::Home));
        assert_eq!(m[1].joints, MotionConfig::default().home_joints);
        assert_eq!(s.joints, MotionConfig::default().home_joints);
        assert!(!d.has_pending_plan());
    }
}

#[test]
fn every_trial_is_planned_from_home_whatever_came_before() {
    let pair = cube_pair(0.3);
    let mut fresh = driver();
    fresh.handle(&goal(1, S0Step::Reach, 0, pair));
    let grasp = fresh.backend().moves[1];
    // A trial that ended after its reach (aborted, no Home): the next reach homes first and
    // then moves exactly as on a fresh driver.
    let mut d = driver();
    d.handle(&goal(1, S0Step::Reach, 4, cube_pair(2.0)));
    let before = d.backend().moves.len();
    let s = d.handle(&goal(2, S0Step::Reach, 0, pair));
    assert_eq!(outcome(&s), Some(ArmOutcome::Reached), "{:?}", s.reason);
    let m = &d.backend().moves[before..];
    assert_eq!(m.len(), 3);
    assert_eq!(m[0].step, S0Step::Home);
    assert_eq!(m[0].joints, MotionConfig::default().home_joints);
    assert_eq!(m[2], grasp);
}

#[test]
fn lift_without_a_matching_reach_is_refused_without_moving() {
    let mut d = driver();
    let pair = cube_pair(0.0);
    let s = d.handle(&goal(1, S0Step::Lift, 0, pair));
    assert_eq!(outcome(&s), Some(ArmOutcome::Refused));
    assert_eq!(
        s.reason.as_str(),
        "lift needs a pending reach, and none came since the last home"
    );
    assert!(d.backend().moves.is_empty());
    assert_eq!(s.joints, MotionConfig::default().home_joints);

    d.handle(&goal(2, S0Step::Reach, 2, pair));
    let n = d.backend().moves.len();
    let s = d.handle(&goal(3, S0Step::Lift, 0, pair));
    assert_eq!(outcome(&s), Some(ArmOutcome::Refused));
    assert_eq!(
        s.reason.as_str(),
        "lift's action 0 differs from the pending reach's action 2"
    );
    let mut other = pair;
    other[0] += 0.001;
    let s = d.handle(&goal(4, S0Step::Lift, 2, other));
    assert!(s.reason.as_str().contains("grasp pair differs"), "{s:?}");
    assert_eq!(d.backend().moves.len(), n);
    // The matching lift still works once, and only once.
    let s = d.handle(&goal(5, S0Step::Lift, 2, pair));
    assert_eq!(outcome(&s), Some(ArmOutcome::Reached));
    let s = d.handle(&goal(6, S0Step::Lift, 2, pair));
    assert_eq!(outcome(&s), Some(ArmOutcome::Refused));
    assert!(s.reason.as_str().contains("already done"));
    // After Home, no plan is pending.
    d.handle(&goal(7, S0Step::Home, 0, [0.0; 6]));
    let s = d.handle(&goal(8, S0Step::Lift, 2, pair));
    assert!(s.reason.as_str().starts_with("lift needs a pending reach"));
}

#[test]
fn an_unreachable_pair_is_refused_naming_reach_and_home_still_works() {
    let mut d = driver();
    // 1 m in front of the base.
    let far = [0.99, -0.02, 0.025, 1.01, 0.02, 0.025];
    let s = d.handle(&goal(1, S0Step::Reach, 0, far));
    assert_eq!(outcome(&s), Some(ArmOutcome::Refused));
    assert!(
        s.reason
            .as_str()
            .starts_with("grasp: the grasp point is 1.000 m")
            && s.reason.as_str().contains("reach"),
        "{:?}",
        s.reason
    );
    assert!(d.backend().moves.is_empty() && !d.has_pending_plan());
    // The trial ends with Home anyway: planned from where the arm is (home).
    let s = d.handle(&goal(2, S0Step::Home, 0, far));
    assert_eq!(outcome(&s), Some(ArmOutcome::Reached), "{:?}", s.reason);
    assert_eq!(steps(&d), [S0Step::Home]);
    assert_eq!(d.backend().moves[0].duration_s, 0.0);
    // A pair wider than the fingers open is refused by its width.
    let wide = [0.26, 0.0, 0.04, 0.34, 0.0, 0.04];
    let s = d.handle(&goal(3, S0Step::Reach, 0, wide));
    assert!(s.reason.as_str().contains("wider than"), "{:?}", s.reason);
}

#[test]
fn malformed_goals_are_refused_by_name() {
    let mut d = driver();
    let pair = cube_pair(0.0);
    let s = d.handle(&goal(1, S0Step::Reach, 6, pair));
    assert_eq!(outcome(&s), Some(ArmOutcome::Refused));
    assert_eq!(
        s.reason.as_str(),
        "action index 6 is not one of the 6 S0 actions (0–5)"
    );
    let s = d.handle(&goal(2, S0Step::Lift, u32::MAX, pair));
    assert!(s.reason.as_str().starts_with("action index 4294967295"));
    let mut g = goal(3, S0Step::Reach, 0, pair);
    g.step = 9;
    let s = d.handle(&g);
    assert_eq!(
        s.reason.as_str(),
        "unknown S0 step 9 (expected 1 reach, 2 lift, 3 home)"
    );
    let mut nan = pair;
    nan[4] = f64::NAN;
    let s = d.handle(&goal(4, S0Step::Reach, 0, nan));
    assert_eq!(outcome(&s), Some(ArmOutcome::Refused));
    assert!(s.reason.as_str().contains("non-finite"), "{:?}", s.reason);
    let same = [0.3, 0.0, 0.02, 0.3, 0.0, 0.04];
    let s = d.handle(&goal(5, S0Step::Reach, 0, same));
    assert!(
        s.reason.as_str().contains("no closing line"),
        "{:?}",
        s.reason
    );
    assert!(d.backend().moves.is_empty());
    // Still serving.
    let s = d.handle(&goal(6, S0Step::Reach, 1, pair));
    assert_eq!(outcome(&s), Some(ArmOutcome::Reached), "{:?}", s.reason);
}

#[test]
fn backend_failures_are_faults_and_drop_the_plan() {
    let mut d = driver();
    let pair = cube_pair(0.0);
    d.backend.fail = Some(BackendFault::NoReply {
        waited: std::time::Duration::from_secs(10),
    });
    let s = d.handle(&goal(1, S0Step::Reach, 0, pair));
    assert_eq!(outcome(&s), Some(ArmOutcome::Fault));
    assert_eq!(s.reason.as_str(), "the arm did not report back within 10s");
    assert!(s.tool_pose.iter().all(|v| v.is_nan()));
    assert_eq!(steps(&d), [S0Step::Reach], "stopped at the first failure");
    assert!(!d.has_pending_plan());
    // A tool that ends 2 cm off its goal is a fault naming the miss.
    d.backend.fail = None;
    d.backend.offset_m = 0.02;
    let s = d.handle(&goal(2, S0Step::Home, 0, pair));
    assert_eq!(outcome(&s), Some(ArmOutcome::Fault));
    assert!(
        s.reason.as_str().starts_with("the tool stopped 20.0 mm"),
        "{:?}",
        s.reason
    );
    // Garbage from the device is a fault too.
    d.backend.offset_m = f64::NAN;
    let s = d.handle(&goal(3, S0Step::Home, 0, pair));
    assert!(
        s.reason
            .as_str()
            .starts_with("the arm reported an unusable tool pose")
    );
}

#[test]
fn with_a_joint_grid_every_goal_is_a_servo_count_and_home_stays_home() {
    let grid = crate::graspability::dynamixel::ArmDynamixel::default().grid();
    let mut d = driver().with_joint_grid(grid);
    let home = grid.snap(&MotionConfig::default().home_joints);
    assert_ne!(
        home,
        MotionConfig::default().home_joints,
        "home is off the grid"
    );
    assert_eq!(d.joints(), home);
    let pair = cube_pair(0.7);
    for (seq, step) in [(1, S0Step::Reach), (2, S0Step::Lift), (3, S0Step::Home)] {
        let s = d.handle(&goal(seq, step, 3, pair));
        assert_eq!(outcome(&s), Some(ArmOutcome::Reached), "{:?}", s.reason);
    }
    let m = &d.backend().moves;
    assert_eq!(
        m.len(),
        5,
        "no homing first: the driver starts at the snapped home"
    );
    for m in m {
        for (q, [lo, hi]) in m.joints.iter().zip(cyton::JOINT_LIMITS) {
            let c = grid
                .count(*q)
                .unwrap_or_else(|| panic!("{q} rad has a count"));
            assert_eq!(
                grid.rad(c).to_bits(),
                q.to_bits(),
                "{q} rad is a count's angle"
            );
            assert!((lo..=hi).contains(q), "{q} within [{lo}, {hi}]");
        }
        assert_eq!(m.tool_pose, pose_to_wire(&cyton::fk(&m.joints)));
    }
    assert_eq!(m[4].joints, home);
    // Snapping is idempotent, and it keeps a joint at its limit inside it.
    assert_eq!(grid.snap(&home), home);
    let mut edge = home;
    edge[3] = 1.5; // elbow_pitch's upper limit (science §5.1): its nearest count lies beyond.
    assert!(grid.rad(grid.count(1.5).unwrap_or(0)) > 1.5);
    assert!(grid.snap(&edge)[3] <= 1.5);
}
