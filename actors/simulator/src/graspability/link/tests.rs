//! The S0 links driven with the messages the arm and gripper drivers send.

use std::time::Duration;

use nalgebra::Translation3;
use temper_kinematics::cyton;
use temper_protocol::Header;
use temper_protocol::s0_world::ObjectKind;
use temper_protocol::servo::ServoBusWrite;
use temper_servo_bus::{ERR_INSTRUCTION, ERR_RANGE};
use temper_sim_world::graspability::{PresentConfig, RigConfig, closed_count, open_count};

use super::*;
use crate::coin::serve_gripper_bus;
use crate::{Config, serve_rig_bus};

fn rig() -> (World, RigState) {
    let rig = RigState::new(&RigConfig::default(), &PresentConfig::default()).expect("shapes");
    (World::new(&Config::default().world()), rig)
}

fn bus(ids: &[u8], goals: &[u16], write: u8) -> ServoBusWrite {
    // `write` beyond 1 is a bad instruction, on purpose in some tests.
    let mut m = ServoBusWrite::new(Header::new(9, 42), ids, Some(goals));
    m.write = write;
    m
}

fn tool(seq: u64, pose: &Isometry3<f64>, step: S0Step, approach: u32) -> SimToolCommand {
    super::fixtures::tool(Header::new(seq, 42), pose, step, approach)
}

fn present(world: &World, rig: &mut RigState, object: u32) -> SceneReady {
    let req = ObjectReset {
        header: Header::new(1, 42),
        trial_seed: 42,
        object,
    };
    serve_object_reset(world, rig, &req)
}

fn world_state(world: &World, rig: &RigState) -> WorldState {
    serve_world(
        world,
        rig,
        &WorldRequest {
            header: Header::new(2, 42),
        },
    )
}

#[test]
fn s1_servo_writes_are_not_intercepted() {
    let (mut w, mut r) = rig();
    present(&w, &mut r, ObjectKind::Cube.to_wire());
    let mut twin = w.clone();
    for (ids, goals, write) in [
        (&[1u8, 2][..], &[1950u16, 1800][..], 1),
        (&[2, 1], &[], 0),
        (&[1, 9], &[1000, 1000], 1),
    ] {
        let req = bus(ids, goals, write);
        let (a, ma) = serve_rig_bus(&mut w, &mut r, [1, 2], &req);
        let (b, mb) = serve_gripper_bus(&mut twin, [1, 2], &req);
        assert_eq!(
            (a.count, a.error, a.position, a.load, a.sim_time_ns),
            (b.count, b.error, b.position, b.load, b.sim_time_ns)
        );
        assert_eq!(ma, mb);
    }
    assert_eq!(r.servo(), (open_count(), 0));
    assert_eq!(r.tool(), r.home());
}

#[test]
fn the_cyton_gripper_answers_on_servo_7_next_to_the_s1_fingers() {
    let (mut w, mut r) = rig();
    let ready = present(&w, &mut r, ObjectKind::Cube.to_wire());
    assert_eq!((ready.header.seq, ready.header.trace_id), (1, 42));
    let id = cyton::GRIPPER_SERVO_ID;
    // No Reach since the reset: the tool is home, the close misses; time passes for the pads.
    let (s, m) = serve_rig_bus(&mut w, &mut r, [1, 2], &bus(&[id], &[closed_count()], 1));
    assert_eq!(
        (s.count, s.error[0], s.position[0], s.load[0]),
        (1, 0, closed_count(), 0)
    );
    assert!(m.duration > Duration::ZERO);
    assert_eq!(s.sim_time_ns, m.duration.as_nanos() as u64);
    // A mixed message: finger 1 moves, the gripper opens, each slot answers for its servo.
    let (s, _) = serve_rig_bus(
        &mut w,
        &mut r,
        [1, 2],
        &bus(&[1, id], &[1950, open_count()], 1),
    );
    assert_eq!(&s.error[..2], &[0, 0]);
    assert_eq!(&s.position[..2], &[1950, open_count()]);
    assert_eq!(w.finger(0).position, 1950);
    // A goal past the control table is refused and moves nothing.
    let (s, _) = serve_rig_bus(&mut w, &mut r, [1, 2], &bus(&[id], &[5000], 1));
    assert_eq!((s.error[0], s.position[0]), (ERR_RANGE, open_count()));
    let (s, _) = serve_rig_bus(&mut w, &mut r, [1, 2], &bus(&[id], &[300], 4));
    assert_eq!((s.error[0], s.position[0]), (ERR_INSTRUCTION, open_count()));
    assert_eq!(r.servo(), (open_count(), 0));
}

#[test]
fn a_held_cube_rides_with_the_tool_in_the_world_state() {
    let (mut w, mut r) = rig();
    present(&w, &mut r, ObjectKind::Cube.to_wire());
    let g = super::fixtures::cube_grasp(&r);
    let (s, m) = serve_tool(&mut w, &mut r, &tool(3, &g.tool, S0Step::Reach, 0));
    assert_eq!((s.header.seq, s.holding), (3, 0));
    assert_eq!(m.duration, Duration::from_millis(500));
    assert_eq!(pose_from_wire(s.tool_pose), Some(g.tool));
    let id = cyton::GRIPPER_SERVO_ID;
    let (s, _) = serve_rig_bus(&mut w, &mut r, [1, 2], &bus(&[id], &[closed_count()], 1));
    // Trial seed 42 on this pair lifts (a trial's physics is a function of its seed).
    assert_eq!(
        s.load[0],
        RigConfig::default().holding_load,
        "the cube is held"
    );
    let up = Translation3::new(0.0, 0.0, 0.1) * g.tool;
    let (s, _) = serve_tool(&mut w, &mut r, &tool(4, &up, S0Step::Lift, 0));
    assert_eq!(s.holding, 1);
    let state = world_state(&w, &r);
    assert_eq!(state.object, ObjectKind::Cube.to_wire());
    assert!(state.pose[2] > 0.09, "in the air: {:?}", state.pose);
    assert_eq!(state.sim_time_ns, w.sim_time_ns());
    // Open: back on the table.
    serve_rig_bus(&mut w, &mut r, [1, 2], &bus(&[id], &[open_count()], 1));
    assert!(world_state(&w, &r).pose[2].abs() < 1e-9);
}

#[test]
fn malformed_tool_commands_keep_the_tool_and_the_clock() {
    let (mut w, mut r) = rig();
    present(&w, &mut r, ObjectKind::Pin.to_wire());
    let home = r.home();
    // Each command would move the tool away, but for one malformed field.
    let there = Translation3::new(0.0, 0.1, 0.0) * home;
    let mut bad = tool(5, &there, S0Step::Reach, 0);
    bad.tool_pose[6] = 2.0;
    let mut nan = tool(6, &there, S0Step::Lift, 0);
    nan.tool_pose[0] = f64::NAN;
    let mut slow = tool(7, &there, S0Step::Home, 0);
    slow.duration_s = -1.0;
    let mut step = tool(8, &there, S0Step::Home, 0);
    step.step = 9;
    let approach = tool(9, &there, S0Step::Reach, 3);
    for req in [bad, nan, slow, step, approach] {
        assert!(tool_move(&req).is_err(), "{req:?}");
        let (s, m) = serve_tool(&mut w, &mut r, &req);
        assert_eq!(pose_from_wire(s.tool_pose), Some(home), "{req:?}");
        assert_eq!((m.duration, s.sim_time_ns), (Duration::ZERO, 0));
        assert_eq!(s.header.seq, req.header.seq);
    }
    assert_eq!(
        tool_move(&approach).unwrap_err().to_string(),
        "approach 3 of a Reach is neither 0 (top-down) nor 1 (side)"
    );
    // A Lift's approach field means nothing: any value is fine.
    assert!(tool_move(&tool(10, &home, S0Step::Lift, 7)).is_ok());
}

#[test]
fn an_unknown_object_clears_the_table() {
    let (w, mut r) = rig();
    present(&w, &mut r, ObjectKind::Ball.to_wire());
    assert_eq!(world_state(&w, &r).object, ObjectKind::Ball.to_wire());
    present(&w, &mut r, 99);
    let s = world_state(&w, &r);
    assert_eq!((s.object, s.pose), (0, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]));
}
