//! The S0 arm driver itself on the emulated Cyton bus (its Dynamixel backend) against the same
//! driver on the tool link of a twin rig (what its `sim` backend sends): one trial's statuses
//! and the rigs' states must agree exactly (the unit-level form of the S0 parity test).

use nalgebra::{Point3, Vector3};
use temper_arm_driver::graspability::approach_wire;
use temper_arm_driver::{
    ArmDynamixel, BackendFault, DynamixelJoints, MotionConfig, S0Driver, ToolBackend, ToolMove,
    ToolState,
};
use temper_protocol::Header;
use temper_protocol::arm::ArmOutcome;
use temper_protocol::s0_scene::ObjectReset;
use temper_protocol::s0_trial::{S0ArmGoal, S0ArmStatus, S0Step, SimToolCommand};
use temper_protocol::s0_world::ObjectKind;

use temper_sim_world::coin::World;
use temper_sim_world::graspability::{RigState, closed_count};
use temper_simulator::graspability::{serve_object_reset, serve_tool};
use temper_simulator::{Config, EmulatedBuses, SharedRig};

/// The arm driver's `sim` backend without iceoryx2: each motion is the tool-link command it
/// would send, served on a twin rig.
struct TwinTool {
    world: World,
    rig: RigState,
    seq: u64,
}

impl ToolBackend for TwinTool {
    fn move_tool(&mut self, m: &ToolMove) -> Result<ToolState, BackendFault> {
        self.seq += 1;
        let req = SimToolCommand {
            header: Header::new(self.seq, 0),
            tool_pose: m.tool_pose,
            joints: m.joints,
            duration_s: m.duration_s,
            step: m.step as u32,
            approach: approach_wire(m.approach),
        };
        let (s, _) = serve_tool(&mut self.world, &mut self.rig, &req);
        Ok(ToolState {
            tool_pose: s.tool_pose,
            holding: s.holding != 0,
            device_time_ns: s.sim_time_ns,
        })
    }
}

fn driver<B: ToolBackend>(backend: B) -> S0Driver<B> {
    S0Driver::new(MotionConfig::default(), backend, 0.005, 1f64.to_radians())
        .with_joint_grid(ArmDynamixel::default().grid())
}

fn goal(seq: u64, step: S0Step, action: u32, pair: [f64; 6]) -> S0ArmGoal {
    S0ArmGoal {
        header: Header::new(seq, 5),
        step: step as u32,
        action,
        pair,
    }
}

/// What the two statuses must share (the device clocks differ: the tool link takes the
/// planned duration, the joint servos their own speed).
fn seen(s: &S0ArmStatus) -> (u32, [f64; 7], [f64; 7], f64) {
    (s.outcome, s.tool_pose, s.joints, s.duration_s)
}

/// A rig with the Cyton's bus (faults `faults` in force), and the arm driver on its
/// Dynamixel backend on the arm's port.
fn emulated(faults: &str) -> (Config, SharedRig, EmulatedBuses, S0Driver<DynamixelJoints>) {
    let json = format!(r#"{{"cyton_gripper":true,"cyton_arm":{{}},"faults":{faults}}}"#);
    let cfg = Config {
        servo_bus: Some(serde_json::from_str(&json).unwrap_or_else(|e| panic!("{json}: {e}"))),
        ..Config::default()
    };
    let rig = RigState::new(&cfg.s0_rig, &cfg.present).unwrap_or_else(|e| panic!("{e}"));
    let shared = SharedRig::new(World::new(&cfg.world()), rig);
    let bus_cfg = cfg
        .servo_bus
        .clone()
        .unwrap_or_else(|| panic!("a servo bus"));
    let buses = EmulatedBuses::spawn(&bus_cfg, cfg.gripper.servo_ids, &shared)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut bus = ArmDynamixel::default();
    bus.bus.port = buses
        .cyton_arm_path()
        .unwrap_or_else(|| panic!("the arm's port"))
        .to_string();
    bus.bus.addresses = temper_servo_bus::Addresses::MX28_V1.with_clock();
    let joints = DynamixelJoints::open(&bus).unwrap_or_else(|e| panic!("{e}"));
    (cfg, shared, buses, driver(joints))
}

/// A pair across the presented cube at half its height.
fn cube_pair(rig: &RigState) -> [f64; 6] {
    let (_, cube) = rig.world().unwrap_or_else(|| panic!("the cube"));
    let c = cube * Point3::new(0.0, 0.0, 0.025);
    let x = cube.rotation * Vector3::x() * 0.025;
    let (p1, p2) = (c - x, c + x);
    [p1.x, p1.y, p1.z, p2.x, p2.y, p2.z]
}

/// Presents the cube of trial `trial` on the shared rig; returns the reset.
fn present_cube(shared: &SharedRig, trial: u64) -> ObjectReset {
    let reset = ObjectReset {
        header: Header::new(1, trial),
        trial_seed: trial,
        object: ObjectKind::Cube.to_wire(),
    };
    let mut g = shared.lock_anyway();
    let g = &mut g;
    serve_object_reset(&g.world, &mut g.s0, &reset);
    reset
}

#[test]
fn a_stuck_joint_is_the_arm_drivers_named_fault_and_its_torque_goes_off() {
    let (_, shared, buses, mut dxl) = emulated(r#"[{"id":2,"kind":"stuck"}]"#);
    present_cube(&shared, 5);
    let pair = cube_pair(&shared.lock_anyway().s0);
    let s = dxl.handle(&goal(2, S0Step::Reach, 0, pair));
    assert_eq!(ArmOutcome::from_wire(s.outcome), Some(ArmOutcome::Fault));
    let reason = s.reason.as_str().to_string();
    assert!(
        reason.contains("servo 2") && reason.contains("stuck"),
        "{reason}"
    );
    // The torque-off SYNC_WRITE has no reply: wait for the emulator to have served it.
    let torque = || buses.cyton().and_then(|b| b.device().map(|d| d.torque(2)));
    for _ in 0..200 {
        if torque() == Some(Some(false)) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert_eq!(torque(), Some(Some(false)), "torque off after the fault");
}

#[test]
fn a_trial_on_the_emulated_joints_matches_the_tool_link_exactly() {
    let (cfg, shared, _buses, mut dxl) = emulated("[]");
    let rig = || RigState::new(&cfg.s0_rig, &cfg.present).unwrap_or_else(|e| panic!("{e}"));
    let twin = TwinTool {
        world: World::new(&cfg.world()),
        rig: rig(),
        seq: 0,
    };
    let mut sim = driver(twin);
    // Action 0: top-down, no slide; action 3: side, 1 cm slide. The gripper closes between
    // Reach and Lift.
    for (trial, action) in [(5u64, 0u32), (6, 3)] {
        let reset = present_cube(&shared, trial);
        let t = sim.backend_mut();
        serve_object_reset(&t.world, &mut t.rig, &reset);
        let pair = cube_pair(&sim.backend().rig);
        for (seq, step) in [(2, S0Step::Reach), (3, S0Step::Lift), (4, S0Step::Home)] {
            let a = sim.handle(&goal(seq, step, action, pair));
            let b = dxl.handle(&goal(seq, step, action, pair));
            let ok = ArmOutcome::from_wire(a.outcome);
            assert_eq!(ok, Some(ArmOutcome::Reached), "{:?}", a.reason);
            assert_eq!(seen(&a), seen(&b), "{step:?}: {:?}", b.reason);
            let g = shared.lock_anyway();
            assert_eq!(g.s0.tool(), sim.backend().rig.tool(), "{step:?}");
            assert_eq!(g.s0.joints(), sim.backend().rig.joints(), "{step:?}");
            drop(g);
            if step == S0Step::Reach {
                let outcome = shared.lock_anyway().s0.gripper_written(closed_count());
                let twin = sim.backend_mut().rig.gripper_written(closed_count());
                assert_eq!(outcome, twin, "action {action}");
            }
        }
        assert_eq!(shared.lock_anyway().s0.world(), sim.backend().rig.world());
    }
}
