//! The emulated rig driven over a pseudo-terminal by the host client the drivers use, against
//! a twin world driven with the gripper bus's messages.

use std::time::Duration;

use temper_kinematics::cyton::GRIPPER_SERVO_ID;
use temper_protocol::s0_scene::ObjectReset;
use temper_protocol::s0_trial::S0Step;
use temper_protocol::s0_world::ObjectKind;
use temper_protocol::servo::{ServoBusState, ServoBusWrite};
use temper_servo_bus::{BusClient, BusConfig, BusFault, Op, ServoState};

use temper_sim_world::coin::World;
use temper_sim_world::graspability::{RigConfig, RigState, closed_count, open_count};

use super::*;
use crate::Config;
use crate::coin::serve_gripper_bus;
use crate::graspability::fixtures::{cube_grasp, tool};
use crate::graspability::{serve_object_reset, serve_tool};

fn twin(cfg: &Config) -> (World, RigState) {
    let rig = RigState::new(&cfg.s0_rig, &cfg.present).unwrap_or_else(|e| panic!("{e}"));
    (World::new(&cfg.world()), rig)
}

/// The rig of `cfg`, its twin, and its buses started from `cfg.servo_bus`.
fn emulated(cfg: &Config) -> (SharedRig, EmulatedBuses) {
    let (w, r) = twin(cfg);
    let shared = SharedRig::new(w, r);
    let bus_cfg = cfg.servo_bus.clone().unwrap_or_default();
    let buses = EmulatedBuses::spawn(&bus_cfg, cfg.gripper.servo_ids, &shared)
        .unwrap_or_else(|e| panic!("{e}"));
    (shared, buses)
}

/// The client a driver's Dynamixel backend opens on `port`.
fn client(cfg: &ServoBusConfig, port: &str) -> BusClient {
    let bus = BusConfig {
        port: port.to_string(),
        protocol: cfg.protocol,
        baud: cfg.baud,
        addresses: cfg.addresses(),
        reply_timeout_ms: 50,
        ..BusConfig::default()
    };
    BusClient::open(&bus).unwrap_or_else(|e| panic!("{e}"))
}

fn message(ids: &[u8], goals: &[u16], write: u8) -> ServoBusWrite {
    // `write` beyond 1 is a bad instruction, on purpose in some tests.
    let mut m = ServoBusWrite::new(Header::new(1, 0), ids, Some(goals));
    m.write = write;
    m
}

/// What a gripper-bus reply says of its first `n` servos, as the client reports them.
fn states(s: &ServoBusState, n: usize) -> Vec<ServoState> {
    (0..n)
        .map(|i| ServoState {
            position: s.position[i],
            load: s.load[i],
        })
        .collect()
}

fn with_bus(protocol: u8, faults: &str) -> Config {
    let json = format!(r#"{{"protocol":{protocol},"cyton_gripper":true,"faults":{faults}}}"#);
    Config {
        servo_bus: Some(serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}"))),
        ..Config::default()
    }
}

/// The over-the-coin pose of the tool, base frame, m.
fn over_coin(w: &World, cfg: &Config) -> [f64; 3] {
    let (o, c) = (cfg.arm.camera_origin_m, w.coin());
    [o[0] + c.x_mm / 1000.0, o[1] + c.y_mm / 1000.0, o[2] + 0.05]
}

/// S1 steps as the driver plans them: finger 1 alone until it is stopped (blocked by the coin
/// or closed), then both together until closed. The goals come from the twin's replies, so
/// the same goals go to both sides.
#[test]
fn s1_steps_over_the_bus_match_the_gripper_bus_messages() {
    for protocol in [1, 2] {
        let cfg = with_bus(protocol, "[]");
        let (shared, buses) = emulated(&cfg);
        let mut host = client(
            cfg.servo_bus.as_ref().unwrap_or(&ServoBusConfig::default()),
            buses.fingers_path(),
        );
        let (mut a, _) = twin(&cfg);
        let seed = 7;
        a.reset(seed);
        let target = over_coin(&a, &cfg);
        assert!(a.move_tool(target).is_ok());
        {
            // What a scene reset and an arm move over iceoryx2 do to the shared world.
            let mut g = shared.lock().unwrap_or_else(|e| panic!("{e}"));
            g.world.reset(seed);
            assert!(g.world.move_tool(target).is_ok());
        }
        let ids = cfg.gripper.servo_ids;
        let limits = cfg.gripper.fingers;
        let mut goals = [limits[0].open, limits[1].open];
        let mut saw_block = false;
        for n in 0..60 {
            let (want, _) = serve_gripper_bus(&mut a, ids, &message(&ids, &goals, 1));
            let got = host.move_and_settle(&ids, &goals, Duration::ZERO);
            assert_eq!(
                got,
                Ok(states(&want, 2)),
                "protocol {protocol}, write {n}: {goals:?}"
            );
            let clock = host.device_time_ns(ids[0]);
            assert_eq!(
                clock,
                Ok(want.sim_time_ns),
                "protocol {protocol}, write {n}"
            );
            let (read, _) = serve_gripper_bus(&mut a, ids, &message(&ids, &[], 0));
            assert_eq!(host.read_states(&ids), Ok(states(&read, 2)));
            saw_block |= want.load[0] > limits[0].close_load;
            let stopped = |k: usize| {
                want.position[k] <= limits[k].closed || want.load[k] >= limits[k].close_load
            };
            if stopped(0) && stopped(1) {
                break;
            }
            let moving = [true, stopped(0)];
            for k in 0..2 {
                if moving[k] && !stopped(k) {
                    goals[k] = want.position[k].saturating_sub(50).max(limits[k].closed);
                }
            }
        }
        let b = shared.lock().unwrap_or_else(|e| panic!("{e}"));
        assert!(saw_block, "finger 1 ran ahead and pressed the coin");
        assert!(a.extraction().is_some(), "the episode made its attempt");
        assert_eq!(b.world.extraction(), a.extraction());
        assert_eq!(b.world.coin(), a.coin());
        assert_eq!(b.world.sim_time_ns(), a.sim_time_ns());
        assert!(a.sim_time_ns() > 0);
    }
}

#[test]
fn a_stuck_servo_from_the_config_is_the_clients_stuck_fault() {
    let cfg = with_bus(1, r#"[{"id":2,"kind":"stuck"}]"#);
    let (shared, buses) = emulated(&cfg);
    let bus_cfg = cfg.servo_bus.clone().unwrap_or_default();
    let mut host = client(&bus_cfg, buses.fingers_path());
    let got = host.move_and_settle(&[1, 2], &[1950, 1800], Duration::ZERO);
    assert_eq!(
        got,
        Err(BusFault::Stuck {
            id: 2,
            goal: 1800,
            position: 1850,
            load: 0
        })
    );
    let g = shared.lock().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (g.world.finger(0).position, g.world.finger(1).position),
        (1950, 1850),
        "finger 1 moved, finger 2 stuck"
    );
}

#[test]
fn injected_reply_faults_reach_the_client_by_name() {
    let faults = r#"[{"id":1,"kind":"corrupt_checksum","times":2},
        {"id":2,"kind":"error_bits","bits":32,"times":1},{"id":7,"kind":"drop_reply","times":2}]"#;
    let cfg = with_bus(1, faults);
    let (_shared, buses) = emulated(&cfg);
    let bus_cfg = cfg.servo_bus.clone().unwrap_or_default();
    let mut host = client(&bus_cfg, buses.fingers_path());
    // Two corrupted replies: the client's one retry meets the second.
    assert_eq!(
        host.read_state(1),
        Err(BusFault::Checksum {
            id: 1,
            op: Op::Read
        })
    );
    assert_eq!(host.read_state(1).map(|s| s.position), Ok(2000));
    assert_eq!(
        host.read_state(2).map_err(|e| e.to_string()),
        Err("servo 2 reports overload (error bits 0x20)".into())
    );
    let cyton = buses
        .cyton_path()
        .unwrap_or_else(|| panic!("the Cyton bus"));
    let mut host7 = client(&bus_cfg, cyton);
    assert!(matches!(
        host7.ping(GRIPPER_SERVO_ID),
        Err(BusFault::Timeout {
            id: 7,
            op: Op::Ping,
            ..
        })
    ));
    assert_eq!(host7.ping(GRIPPER_SERVO_ID), Ok(()));
    // Each bus answers for its own servos only.
    assert!(matches!(
        host7.ping(1),
        Err(BusFault::Timeout { id: 1, .. })
    ));
    assert!(matches!(host.ping(7), Err(BusFault::Timeout { id: 7, .. })));
}

/// S0 steps 3–7 on the Cyton gripper: reach (over iceoryx2, on the shared state), close and
/// open over the bus; the twin gets the same through the gripper-bus messages.
#[test]
fn the_cyton_gripper_over_the_bus_matches_the_rig_bus_messages() {
    let cfg = with_bus(1, "[]");
    let (shared, buses) = emulated(&cfg);
    let bus_cfg = cfg.servo_bus.clone().unwrap_or_default();
    let mut host = client(&bus_cfg, buses.cyton_path().unwrap_or_default());
    let (mut w, mut r) = twin(&cfg);
    let reset = ObjectReset {
        header: Header::new(1, 42),
        trial_seed: 42,
        object: ObjectKind::Cube.to_wire(),
    };
    serve_object_reset(&w, &mut r, &reset);
    let reach = tool(Header::new(2, 42), &cube_grasp(&r).tool, S0Step::Reach, 0);
    serve_tool(&mut w, &mut r, &reach);
    {
        let mut g = shared.lock().unwrap_or_else(|e| panic!("{e}"));
        serve_object_reset(&g.world, &mut g.s0, &reset);
        serve_tool(&mut g.world, &mut g.s0, &reach);
    }
    let id = GRIPPER_SERVO_ID;
    let mut loads = Vec::new();
    for goal in [closed_count(), open_count()] {
        let (want, _) = serve_rig_bus(&mut w, &mut r, [1, 2], &message(&[id], &[goal], 1));
        let got = host.move_and_settle(&[id], &[goal], Duration::ZERO);
        assert_eq!(got, Ok(states(&want, 1)), "goal {goal}");
        assert_eq!(host.device_time_ns(id), Ok(want.sim_time_ns));
        loads.push(want.load[0]);
    }
    assert_eq!(
        loads,
        [RigConfig::default().holding_load, 0],
        "held, then let go"
    );
    let g = shared.lock().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(g.s0.world(), r.world());
}

#[test]
fn the_pty_paths_are_written_to_their_link_files_and_removed_at_exit() {
    let dir = std::env::temp_dir().join(format!("temper-sim-pty-{}", std::process::id()));
    let (fingers, cyton) = (dir.join("a/fingers.pty"), dir.join("cyton.pty"));
    let mut cfg = with_bus(1, "[]");
    if let Some(b) = cfg.servo_bus.as_mut() {
        b.pty_link = Some(fingers.clone());
        b.cyton_pty_link = Some(cyton.clone());
    }
    assert_eq!(cfg.validate(), Ok(()));
    let (_shared, buses) = emulated(&cfg);
    let read = |p: &Path| std::fs::read_to_string(p).unwrap_or_default();
    assert_eq!(read(&fingers), format!("{}\n", buses.fingers_path()));
    assert!(buses.fingers_path().starts_with("/dev/"));
    assert_eq!(Some(read(&cyton).trim_end()), buses.cyton_path());
    assert_ne!(buses.cyton_path(), Some(buses.fingers_path()));
    assert!(buses.are_running());
    drop(buses);
    assert!(
        !fingers.exists() && !cyton.exists(),
        "removed with the buses"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
