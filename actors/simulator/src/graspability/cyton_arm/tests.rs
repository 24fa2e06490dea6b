//! The Cyton's joints on the emulated bus, driven over a pseudo-terminal by the host client the
//! arm driver uses, against a twin rig moved by the tool link's commands.

use std::time::Duration;

use nalgebra::Vector3;
use temper_kinematics::cyton::{GRIPPER_SERVO_ID, JOINT_COUNT, Joints, READY};
use temper_protocol::Header;
use temper_protocol::s0_scene::pose_to_wire;
use temper_protocol::s0_trial::{S0Step, SimToolCommand};
use temper_protocol::s0_world::ObjectKind;
use temper_servo_bus::{BusClient, BusConfig, BusFault};

use temper_sim_world::graspability::closed_count;

use super::*;
use crate::graspability::{serve_object_reset, serve_tool};
use crate::{Config, EmulatedBuses, SharedRig};

const IDS: [u8; JOINT_COUNT] = [0, 1, 2, 3, 4, 5, 6];

fn cfg(faults: &str) -> Config {
    let json = format!(r#"{{"cyton_gripper":true,"cyton_arm":{{}},"faults":{faults}}}"#);
    Config {
        servo_bus: Some(serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}"))),
        ..Config::default()
    }
}

fn twin(cfg: &Config) -> (World, RigState) {
    let rig = RigState::new(&cfg.s0_rig, &cfg.present).unwrap_or_else(|e| panic!("{e}"));
    (World::new(&cfg.world()), rig)
}

/// The rig of `cfg` with its buses, and clients on the arm's and the gripper's ports.
fn emulated(cfg: &Config) -> (SharedRig, EmulatedBuses, BusClient, BusClient) {
    let (w, r) = twin(cfg);
    let shared = SharedRig::new(w, r);
    let bus_cfg = cfg.servo_bus.clone().unwrap_or_default();
    let buses = EmulatedBuses::spawn(&bus_cfg, cfg.gripper.servo_ids, &shared)
        .unwrap_or_else(|e| panic!("{e}"));
    let client = |port: Option<&str>| {
        let bus = BusConfig {
            port: port.unwrap_or_else(|| panic!("a port")).to_string(),
            baud: 1_000_000,
            addresses: bus_cfg.addresses(),
            reply_timeout_ms: 50,
            ..BusConfig::default()
        };
        BusClient::open(&bus).unwrap_or_else(|e| panic!("{e}"))
    };
    let arm = client(buses.cyton_arm_path());
    let gripper = client(buses.cyton_path());
    (shared, buses, arm, gripper)
}

fn arm() -> CytonArmBus {
    CytonArmBus::default()
}

fn counts(q: &Joints) -> [u16; JOINT_COUNT] {
    q.map(|r| {
        arm()
            .count(r)
            .unwrap_or_else(|| panic!("{r} rad has a count"))
    })
}

fn positions(client: &mut BusClient) -> Vec<u16> {
    let states = client.read_states(&IDS).unwrap_or_else(|e| panic!("{e}"));
    states.iter().map(|s| s.position).collect()
}

/// The tool-link command the arm driver's sim backend sends for the same joints.
fn tool_command(seq: u64, q: &Joints, step: S0Step, approach: u32) -> SimToolCommand {
    SimToolCommand {
        header: Header::new(seq, 9),
        tool_pose: pose_to_wire(&temper_kinematics::cyton::fk(q)),
        joints: *q,
        duration_s: 0.0,
        step: step as u32,
        approach,
    }
}

#[test]
fn a_sync_write_of_joint_counts_moves_the_tool_to_their_forward_kinematics() {
    let cfg = cfg("[]");
    let (shared, _buses, mut host, _) = emulated(&cfg);
    let home = counts(&cfg.s0_rig.home_joints);
    assert_eq!(positions(&mut host), home, "the arm starts at home");
    let goal = counts(&READY);
    let at = host.move_and_settle(&IDS, &goal, Duration::ZERO);
    let got: Vec<u16> = at.unwrap_or_default().iter().map(|s| s.position).collect();
    assert_eq!(got, goal);
    assert_eq!(positions(&mut host), goal, "reads give the counts back");
    let q = goal.map(|c| arm().rad(c));
    let g = shared.lock().unwrap_or_else(|e| panic!("{e}"));
    // Bit for bit: the tool is the forward kinematics of the counts' angles.
    assert_eq!(g.s0.tool(), temper_kinematics::cyton::fk(&q));
    assert_eq!(g.s0.joints(), q);
    // The move took the largest joint travel at the joint speed.
    let travel = q
        .iter()
        .zip(&cfg.s0_rig.home_joints)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let want_ns = (travel / arm().joint_speed_rad_s * 1e9).round() as u64;
    assert!(g.world.sim_time_ns().abs_diff(want_ns) <= 1, "{want_ns}");
    drop(g);
    assert_eq!(
        host.device_time_ns(0).ok(),
        Some(shared.lock_anyway().world.sim_time_ns())
    );
}

#[test]
fn a_joint_write_does_to_the_rig_what_the_tool_link_does() {
    let cfg = cfg("[]");
    let (shared, _buses, mut host, mut gripper) = emulated(&cfg);
    let (mut w, mut r) = twin(&cfg);
    let reset = temper_protocol::s0_scene::ObjectReset {
        header: Header::new(1, 9),
        trial_seed: 9,
        object: ObjectKind::Cube.to_wire(),
    };
    serve_object_reset(&w, &mut r, &reset);
    {
        let mut g = shared.lock_anyway();
        let g = &mut g;
        serve_object_reset(&g.world, &mut g.s0, &reset);
    }
    // Exactly representable joints: what both backends of the arm driver command.
    let q = counts(&READY).map(|c| arm().rad(c));
    let reach = tool_command(2, &q, S0Step::Reach, approach_wire(&q));
    serve_tool(&mut w, &mut r, &reach);
    assert!(
        host.move_and_settle(&IDS, &counts(&q), Duration::ZERO)
            .is_ok()
    );
    // The gripper closes on the same bus, through its own port.
    r.gripper_written(closed_count());
    let g7 = gripper.move_and_settle(&[GRIPPER_SERVO_ID], &[closed_count()], Duration::ZERO);
    assert!(g7.is_ok(), "{g7:?}");
    let g = shared.lock_anyway();
    assert_eq!(g.s0.tool(), r.tool());
    assert_eq!(g.s0.joints(), r.joints());
    assert_eq!(g.s0.world(), r.world());
    assert_eq!(g.s0.holding(), r.holding());
}

/// The approach a planned Reach to `q` names (what [`approach_of`] reads off the tool).
fn approach_wire(q: &Joints) -> u32 {
    match approach_of(&temper_kinematics::cyton::fk(q)) {
        Approach::TopDown => 0,
        Approach::Side => 1,
    }
}

#[test]
fn the_approach_is_read_off_the_tools_axis() {
    let down = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let tool = nalgebra::Isometry3::from_parts(Vector3::new(0.3, 0.0, 0.1).into(), down);
    assert_eq!(approach_of(&tool), Approach::TopDown);
    let side = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 1.5);
    let tool = nalgebra::Isometry3::from_parts(Vector3::new(0.3, 0.0, 0.1).into(), side);
    assert_eq!(approach_of(&tool), Approach::Side);
}

#[test]
fn a_stuck_joint_keeps_its_count_and_a_stuck_arm_keeps_the_tool_still() {
    let cfg = cfg(r#"[{"id":3,"kind":"stuck"}]"#);
    let (shared, buses, mut host, _) = emulated(&cfg);
    let home = counts(&cfg.s0_rig.home_joints);
    let goal = counts(&READY);
    let got = host.move_and_settle(&IDS, &goal, Duration::ZERO);
    assert!(
        matches!(got, Err(BusFault::Stuck { id: 3, position, .. }) if position == home[3]),
        "{got:?}"
    );
    let mut want = goal;
    want[3] = home[3];
    assert_eq!(positions(&mut host), want, "the others moved");
    let mut q = goal.map(|c| arm().rad(c));
    q[3] = cfg.s0_rig.home_joints[3];
    assert_eq!(
        shared.lock_anyway().s0.joints(),
        q,
        "joint 3 stayed at home"
    );
    assert_eq!(
        shared.lock_anyway().s0.tool(),
        temper_kinematics::cyton::fk(&q),
        "the tool stands where the joints are"
    );
    // Every joint stuck: nothing moves, and no simulated time passes.
    if let Some(mut d) = buses.cyton().and_then(|b| b.device()) {
        for id in IDS {
            d.faults_mut().inject(temper_servo_bus::Injection::on(
                id,
                temper_servo_bus::FaultKind::Stuck,
            ));
        }
    }
    let (tool, clock) = {
        let g = shared.lock_anyway();
        (g.s0.tool(), g.world.sim_time_ns())
    };
    let got = host.move_and_settle(&IDS, &home, Duration::ZERO);
    assert!(matches!(got, Err(BusFault::Stuck { .. })), "{got:?}");
    let g = shared.lock_anyway();
    assert_eq!((g.s0.tool(), g.world.sim_time_ns()), (tool, clock));
    assert_eq!(g.s0.joints(), q);
}

#[test]
fn each_driver_has_its_port_onto_the_one_cyton_bus() {
    let dir = std::env::temp_dir().join(format!("temper-sim-arm-pty-{}", std::process::id()));
    let (grip, arm_link) = (dir.join("gripper.pty"), dir.join("arm.pty"));
    let mut cfg = cfg("[]");
    if let Some(b) = cfg.servo_bus.as_mut() {
        b.cyton_pty_link = Some(grip.clone());
        if let Some(a) = b.cyton_arm.as_mut() {
            a.pty_link = Some(arm_link.clone());
        }
    }
    assert_eq!(cfg.validate(), Ok(()));
    let (shared, buses, mut host, mut gripper) = emulated(&cfg);
    let read = |p: &std::path::Path| std::fs::read_to_string(p).unwrap_or_default();
    assert_eq!(Some(read(&grip).trim_end()), buses.cyton_path());
    assert_eq!(Some(read(&arm_link).trim_end()), buses.cyton_arm_path());
    assert_ne!(buses.cyton_path(), buses.cyton_arm_path());
    // One bus, ids 0–7, on either port; the fingers' ids 1 and 2 are joints here.
    for id in IDS.iter().chain(&[GRIPPER_SERVO_ID]) {
        assert_eq!(host.ping(*id), Ok(()), "servo {id} on the arm's port");
        assert_eq!(
            gripper.ping(*id),
            Ok(()),
            "servo {id} on the gripper's port"
        );
    }
    assert_eq!(
        gripper.read_state(1).map(|s| s.position),
        host.read_state(1).map(|s| s.position)
    );
    // The fingers' bus keeps ids 1 and 2 for S1's fingers.
    let mut fingers = BusClient::open(&BusConfig {
        port: buses.fingers_path().to_string(),
        addresses: cfg.servo_bus.clone().unwrap_or_default().addresses(),
        reply_timeout_ms: 50,
        ..BusConfig::default()
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let before = shared.lock_anyway().s0.joints();
    assert!(fingers.write_goal(1, 1950).is_ok());
    let g = shared.lock_anyway();
    assert_eq!((g.world.finger(0).position, g.s0.joints()), (1950, before));
    drop(g);
    drop(buses);
    assert!(!grip.exists() && !arm_link.exists(), "removed with the bus");
    let _ = std::fs::remove_dir_all(&dir);
}
