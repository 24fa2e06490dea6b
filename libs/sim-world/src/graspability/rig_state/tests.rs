//! One S0 trial driven the way the arm driver and the gripper driver drive the rig.

use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use temper_protocol::s0_world::ObjectKind;

use super::*;
use crate::graspability::GraspReason;

fn rig() -> RigState {
    RigState::new(&RigConfig::default(), &PresentConfig::default()).expect("shapes")
}

/// The top-down grasp of a pair through the object's axis at `height`, along its local x
/// (across two faces of the cube), `half` either side of the axis.
fn across(rig: &RigState, height: f64, half: f64) -> Grasp {
    let (_, pose) = rig.world().expect("an object");
    let c = pose * Point3::new(0.0, 0.0, height);
    let x = pose.rotation * Vector3::x() * half;
    Grasp::from_pair(&(c - x), &(c + x), Approach::TopDown).expect("a pair")
}

/// Step 3 as the arm driver executes a Reach: pre-grasp above, then the grasp pose.
fn reach(rig: &mut RigState, g: &Grasp) {
    let pre = Translation3::new(0.0, 0.0, 0.08) * g.tool;
    rig.tool_moved(pre, &cyton::READY, Some(g.approach));
    rig.tool_moved(g.tool, &cyton::READY, Some(g.approach));
}

fn lift(rig: &mut RigState, g: &Grasp) -> Isometry3<f64> {
    let up = Translation3::new(0.0, 0.0, 0.10) * g.tool;
    rig.tool_moved(up, &cyton::READY, None);
    up
}

fn close(rig: &mut RigState) -> GraspOutcome {
    match rig.gripper_written(closed_count()).event {
        GripperEvent::Grasped(o) => o,
        e => panic!("a close with an object resolves a grasp, got {e:?}"),
    }
}

fn cube_trial(seed: u64) -> (RigState, Grasp, GraspOutcome) {
    let mut r = rig();
    r.reset(seed, Some(ObjectKind::Cube));
    let g = across(&r, 0.025, 0.025);
    reach(&mut r, &g);
    let out = close(&mut r);
    (r, g, out)
}

#[test]
fn a_reset_presents_the_object_with_the_tool_home_and_the_gripper_open() {
    let mut r = rig();
    assert_eq!(r.world(), None);
    r.reset(11, Some(ObjectKind::Pin));
    let (kind, pose) = r.world().expect("the pin");
    assert_eq!(kind, ObjectKind::Pin);
    assert_eq!(pose, presented(&PresentConfig::default(), 11));
    assert_eq!(r.tool(), r.home());
    assert_eq!(r.servo(), (open_count(), 0));
    assert!(!r.holding());
    r.reset(12, None);
    assert_eq!(r.world(), None);
}

#[test]
fn a_top_down_grasp_of_the_cube_on_a_good_pair_lifts_it_and_it_follows_the_tool() {
    let mut lifted = 0;
    for seed in 0..8 {
        let (mut r, g, out) = cube_trial(seed);
        if !out.success {
            continue;
        }
        lifted += 1;
        assert_eq!(out.reason, GraspReason::Lifted);
        assert!(r.holding());
        let (_, at_grasp) = r.world().expect("the cube");
        assert!((at_grasp.translation.vector - out.new_pose.translation.vector).norm() < 1e-12);
        // Held between the fingers: the servo stops on the cube's 5 cm, under load.
        let (position, load) = r.servo();
        assert!(position.abs_diff(width_count(0.05)) <= 3, "{position}");
        assert_eq!(load, RigConfig::default().holding_load);
        // Step 5: the lift takes it up 10 cm with the tool.
        let up = lift(&mut r, &g);
        let (_, in_air) = r.world().expect("the cube");
        let rise = in_air.translation.vector - at_grasp.translation.vector;
        assert!(
            (rise - Vector3::new(0.0, 0.0, 0.10)).norm() < 1e-9,
            "{rise}"
        );
        assert_eq!(r.tool(), up);
    }
    assert_eq!(lifted, 8, "a good pair lifts the cube under every seed");
}

#[test]
fn opening_puts_a_held_object_back_on_the_table() {
    let seed = (0..8).find(|s| cube_trial(*s).2.success).expect("a lift");
    let (mut r, g, out) = cube_trial(seed);
    lift(&mut r, &g);
    let m = r.gripper_written(open_count());
    assert_eq!(m.event, GripperEvent::Released(out.new_pose));
    assert!(m.duration_s > 0.0);
    assert!(!r.holding());
    let (_, pose) = r.world().expect("the cube");
    assert_eq!(pose, out.new_pose);
    assert!(pose.translation.z.abs() < 1e-9, "back on the table: {pose}");
    assert_eq!(r.servo(), (open_count(), 0));
    // Opening again moves nothing.
    assert_eq!(
        r.gripper_written(open_count()).event,
        GripperEvent::Unchanged
    );
}

#[test]
fn a_failed_grasp_on_the_ball_displaces_it() {
    let mut r = rig();
    r.reset(5, Some(ObjectKind::Ball));
    let (_, before) = r.world().expect("the ball");
    let g = across(&r, 0.04, 0.04);
    reach(&mut r, &g);
    let out = close(&mut r);
    assert!(!out.success, "{:?}", out.reason);
    assert!(!r.holding());
    let (_, after) = r.world().expect("the ball");
    assert_eq!(after, out.new_pose);
    let moved = (after.translation.vector - before.translation.vector).norm();
    assert!(moved > 0.01, "the ball moved {moved} m ({:?})", out.reason);
    // Fingers closed on nothing: closed count, no load; the lift leaves the ball behind.
    assert_eq!(r.servo(), (closed_count(), 0));
    lift(&mut r, &g);
    assert_eq!(r.world().expect("the ball").1, after);
}

#[test]
fn a_close_without_a_reach_misses_from_home_and_one_on_an_empty_table_closes_on_nothing() {
    let mut r = rig();
    r.reset(3, Some(ObjectKind::Cube));
    let (_, before) = r.world().expect("the cube");
    let out = close(&mut r);
    assert_eq!(out.reason, GraspReason::Miss);
    assert_eq!(r.world().expect("the cube").1, before);
    assert_eq!(r.servo(), (closed_count(), 0));
    assert_eq!(
        r.gripper_written(closed_count()).event,
        GripperEvent::Unchanged
    );
    assert_eq!(r.gripper_written(open_count()).event, GripperEvent::Opened);

    r.reset(4, None);
    let m = r.gripper_written(closed_count());
    assert_eq!(m.event, GripperEvent::ClosedOnNothing);
    assert_eq!(r.servo(), (closed_count(), 0));
    // Each pad travels half the full aperture at the finger speed.
    let cfg = RigConfig::default().grasp;
    let expected = cfg.approach_opening_m / 2.0 / cfg.finger_speed_mps;
    assert!((m.duration_s - expected).abs() < 1e-12);
}

#[test]
fn the_same_trial_seed_gives_identical_outcomes() {
    let run = |seed: u64| {
        let mut r = rig();
        // Another trial first: the reset must leave nothing of it behind.
        r.reset(seed ^ 0xff, Some(ObjectKind::Cube));
        r.tool_moved(
            Translation3::new(0.0, 0.0, -0.2) * r.home(),
            &cyton::READY,
            Some(Approach::Side),
        );
        r.gripper_written(closed_count());
        let mut outcomes = Vec::new();
        for kind in ObjectKind::ALL {
            r.reset(seed, Some(kind));
            let g = across(&r, kind.spec().com_height_m, 0.02);
            reach(&mut r, &g);
            outcomes.push((r.gripper_written(closed_count()), r.world()));
            lift(&mut r, &g);
            outcomes.push((r.gripper_written(open_count()), r.world()));
        }
        outcomes
    };
    let a = run(77);
    assert_eq!(a, run(77));
    // Another trial draws other errors.
    assert_ne!(a, run(78));
}

#[test]
fn servo_counts_follow_the_cyton_gripper() {
    assert_eq!(
        (open_count(), closed_count(), close_below()),
        (707, 317, 512)
    );
    assert_eq!(width_count(0.0), closed_count());
    assert_eq!(width_count(GRIPPER.max_aperture_m), open_count());
    assert_eq!(width_count(1.0), open_count());
}

#[test]
fn a_closing_line_through_the_object_beyond_the_open_pads_misses() {
    let mut r = rig();
    r.reset(8, Some(ObjectKind::Cube));
    let (_, before) = r.world().expect("the cube");
    let g = across(&r, 0.025, 0.025);
    // 10 cm along the closing line: the line still crosses the cube, the pads do not reach it.
    let beside = g.tool * Translation3::new(0.10, 0.0, 0.0);
    r.tool_moved(beside, &cyton::READY, Some(Approach::TopDown));
    assert_eq!(close(&mut r).reason, GraspReason::Miss);
    assert_eq!(r.world().expect("the cube").1, before);
}

#[test]
fn the_trays_rim_stops_a_ball_that_rolls_far_and_a_held_pin_goes_back_upright() {
    let cfg = RigConfig::default();
    let [hx, hy] = cfg.tray_half_m;
    let mut rolled = 0;
    for seed in 0..40 {
        let mut r = rig();
        r.reset(seed, Some(ObjectKind::Ball));
        let g = across(&r, 0.04, 0.03);
        reach(&mut r, &g);
        let out = close(&mut r);
        assert!(!out.success);
        let (_, pose) = r.world().expect("the ball");
        let t = pose.translation.vector;
        assert!(
            (t.x - PRESENT_AT[0]).abs() <= hx + 1e-12 && (t.y - PRESENT_AT[1]).abs() <= hy + 1e-12,
            "seed {seed}: the ball left the tray to {t}"
        );
        assert!((out.new_pose.translation.vector - t).norm() < 1e-12);
        rolled += usize::from(out.displacement_m.norm() > 0.01);
    }
    assert!(rolled > 20, "the ball rolls: {rolled}/40");
    // A pin lifted by its body is put back standing, whatever its tilt in the fingers.
    for seed in 0..40 {
        let mut r = rig();
        r.reset(seed, Some(ObjectKind::Pin));
        let g = across(&r, 0.06, 0.02);
        reach(&mut r, &g);
        if !close(&mut r).success {
            continue;
        }
        r.gripper_written(open_count());
        let (_, pose) = r.world().expect("the pin");
        let up = pose.rotation * Vector3::z();
        assert!(
            (up - Vector3::z()).norm() < 1e-9,
            "seed {seed}: put back tilted {up}"
        );
        assert!(pose.translation.vector.z.abs() < 1e-12);
        return;
    }
    panic!("no pin grasp across its body succeeded in 40 seeds");
}
