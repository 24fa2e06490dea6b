//! The gripper driver itself, configured as the report gives it, on the emulated bus against
//! the same driver on the gripper-bus messages of a twin world: the statuses must agree field
//! for field (the unit-level form of the sim-vs-Dynamixel parity test).

use temper_gripper_driver::{
    BackendFault, CytonGripper, DynamixelCyton, DynamixelFingers, FingerReadings, GripperBackend,
    GripperService, ServoBackend, ServoReading, reading_from, readings_from,
};
use temper_kinematics::cyton::GRIPPER_SERVO_ID;
use temper_protocol::Header;
use temper_protocol::gripper::{FingerAction, GripperCommand, GripperOp, GripperStatus};
use temper_protocol::servo::ServoBusWrite;

use temper_protocol::s0_scene::ObjectReset;
use temper_protocol::s0_trial::S0Step;
use temper_protocol::s0_world::ObjectKind;

use temper_sim_world::coin::World;
use temper_sim_world::graspability::RigState;
use temper_simulator::graspability::{serve_object_reset, serve_tool};
use temper_simulator::{Config, EmulatedBuses, SharedRig, serve_rig_bus};

use super::{cube_grasp, tool};

/// The simulator's `servo_bus` section of the report.
const SIM: &str = r#"{"protocol":1,"baud":57600,"cyton_gripper":true}"#;
/// The gripper drivers' configs of the report; `<pty>` is the link file's line.
const S1_DRIVER: &str = r#"{"model":"two-finger","backend":"dynamixel","servo_ids":[1,2],
    "dynamixel":{"port":"<pty>","baud":57600,"protocol":1,"addresses":{"clock":248},
    "reply_timeout_ms":50,"retries":1}}"#;
const S0_DRIVER: &str = r#"{"model":"cyton","backend":"dynamixel",
    "dynamixel":{"port":"<pty>","baud":1000000,"protocol":1,"addresses":{"clock":248},
    "reply_timeout_ms":50,"retries":1}}"#;

fn driver(json: &str, pty: &str) -> temper_gripper_driver::Config {
    let cfg: temper_gripper_driver::Config =
        serde_json::from_str(&json.replace("<pty>", pty)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(cfg.validate(), Ok(()));
    cfg
}

/// The twin's bus: each backend call is one gripper-bus message, as the `sim` backend sends.
struct Messages {
    world: World,
    s0: RigState,
    seq: u64,
}

impl Messages {
    fn exchange(
        &mut self,
        ids: &[u8],
        goals: Option<&[u16]>,
    ) -> temper_protocol::servo::ServoBusState {
        self.seq += 1;
        let m = ServoBusWrite::new(Header::new(self.seq, 0), ids, goals);
        serve_rig_bus(&mut self.world, &mut self.s0, [1, 2], &m).0
    }
}

impl GripperBackend for Messages {
    fn read(&mut self) -> Result<FingerReadings, BackendFault> {
        readings_from(&self.exchange(&[1, 2], None), [1, 2])
    }
    fn write_goals(&mut self, goals: [u16; 2]) -> Result<FingerReadings, BackendFault> {
        readings_from(&self.exchange(&[1, 2], Some(&goals)), [1, 2])
    }
}

impl ServoBackend for Messages {
    fn read(&mut self) -> Result<ServoReading, BackendFault> {
        reading_from(&self.exchange(&[GRIPPER_SERVO_ID], None), GRIPPER_SERVO_ID)
    }
    fn write_goal(&mut self, goal: u16) -> Result<ServoReading, BackendFault> {
        let reply = self.exchange(&[GRIPPER_SERVO_ID], Some(&[goal]));
        reading_from(&reply, GRIPPER_SERVO_ID)
    }
}

fn cmd(seq: u64, op: GripperOp, action: u32) -> GripperCommand {
    GripperCommand {
        header: Header::new(seq, 5),
        op: op as u32,
        action,
    }
}

/// Everything a status says but its send stamp.
type Fields = (
    u64,
    u32,
    [u16; 2],
    [u16; 2],
    [u8; 2],
    [u8; 2],
    [u8; 2],
    u64,
    String,
);

fn fields(s: &GripperStatus) -> Fields {
    let h = s.header;
    let r = s.reason.as_str().to_string();
    (
        h.seq,
        s.outcome,
        s.position,
        s.load,
        s.step,
        s.closed,
        s.clamped,
        s.device_time_ns,
        r,
    )
}

/// The rig of `SIM`, its twin behind the gripper-bus messages, and the emulated buses.
fn rig() -> (Config, Messages, SharedRig, EmulatedBuses) {
    let cfg = Config {
        servo_bus: Some(serde_json::from_str(SIM).unwrap_or_else(|e| panic!("{SIM}: {e}"))),
        ..Config::default()
    };
    assert_eq!(cfg.validate(), Ok(()));
    let s0 = RigState::new(&cfg.s0_rig, &cfg.present).unwrap_or_else(|e| panic!("{e}"));
    let world = World::new(&cfg.world());
    let twin = Messages {
        world: world.clone(),
        s0: s0.clone(),
        seq: 0,
    };
    let shared = SharedRig::new(world, s0);
    let bus_cfg = cfg
        .servo_bus
        .clone()
        .unwrap_or_else(|| panic!("a servo bus"));
    let buses = EmulatedBuses::spawn(&bus_cfg, cfg.gripper.servo_ids, &shared)
        .unwrap_or_else(|e| panic!("{e}"));
    (cfg, twin, shared, buses)
}

#[test]
fn the_s1_gripper_driver_on_the_emulated_bus_answers_as_on_the_sim_bus() {
    let (cfg, twin, shared, buses) = rig();
    let s1 = driver(S1_DRIVER, buses.fingers_path());
    let backend = DynamixelFingers::open(&s1.dynamixel, s1.servo_ids, &s1.fingers)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut over_bus = GripperService::new(s1.fingers(), backend);
    let mut over_msgs = GripperService::new(s1.fingers(), twin);
    // One episode with the tool over the coin on both sides.
    let (seed, o) = (11, cfg.arm.camera_origin_m);
    let mut g = shared.lock().unwrap_or_else(|e| panic!("{e}"));
    for w in [&mut over_msgs.backend_mut().world, &mut g.world] {
        w.reset(seed);
        let c = *w.coin();
        let over = [o[0] + c.x_mm / 1000.0, o[1] + c.y_mm / 1000.0, o[2] + 0.05];
        assert!(w.move_tool(over).is_ok());
    }
    drop(g);
    // Finger 1 runs ahead (and presses the coin), then both close.
    let steps = [FingerAction::CloseFinger1; 20]
        .into_iter()
        .chain([FingerAction::CloseBoth; 20]);
    let mut commands = vec![cmd(1, GripperOp::Open, 0)];
    commands.extend(
        steps
            .zip(2..)
            .map(|(a, seq)| cmd(seq, GripperOp::Step, a as u32)),
    );
    commands.push(cmd(99, GripperOp::Query, 0));
    let mut pressed = false;
    for c in &commands {
        let (a, b) = (over_bus.handle(c), over_msgs.handle(c));
        assert_eq!(fields(&a), fields(&b), "command {}", c.header.seq);
        pressed |= b.load[0] > cfg.gripper.fingers[0].close_load;
    }
    assert!(pressed, "finger 1 pressed the coin");
    let twin = over_msgs.backend_mut();
    let g = shared.lock().unwrap_or_else(|e| panic!("{e}"));
    assert!(
        twin.world.extraction().is_some(),
        "the episode made its attempt"
    );
    assert_eq!(g.world.extraction(), twin.world.extraction());
    assert_eq!(g.world.sim_time_ns(), twin.world.sim_time_ns());
}

#[test]
fn the_s0_gripper_driver_on_the_emulated_bus_answers_as_on_the_sim_bus() {
    let (_cfg, twin, shared, buses) = rig();
    let port = buses
        .cyton_path()
        .unwrap_or_else(|| panic!("the Cyton bus"));
    let s0 = driver(S0_DRIVER, port);
    let backend = DynamixelCyton::open(&s0.dynamixel).unwrap_or_else(|e| panic!("{e}"));
    let mut over_bus = CytonGripper::new(backend);
    let mut over_msgs = CytonGripper::new(twin);
    // The cube presented and the tool on a grasp of it (steps 1–3), on both sides.
    let reset = ObjectReset {
        header: Header::new(1, 5),
        trial_seed: 42,
        object: ObjectKind::Cube.to_wire(),
    };
    let mut g = shared.lock().unwrap_or_else(|e| panic!("{e}"));
    let t = over_msgs.backend_mut();
    for (w, r) in [(&mut t.world, &mut t.s0), (&mut g.world, &mut g.s0)] {
        serve_object_reset(w, r, &reset);
        let grasp = cube_grasp(r);
        serve_tool(
            w,
            r,
            &tool(Header::new(2, 5), &grasp.tool, S0Step::Reach, 0),
        );
    }
    drop(g);
    let commands = [
        cmd(3, GripperOp::Close, 0),
        cmd(4, GripperOp::Query, 0),
        cmd(5, GripperOp::Open, 0),
        cmd(6, GripperOp::Query, 0),
    ];
    let mut held = false;
    for c in &commands {
        let (a, b) = (over_bus.handle(c), over_msgs.handle(c));
        assert_eq!(fields(&a), fields(&b), "command {}", c.header.seq);
        held |= b.load[0] > 0;
    }
    assert!(held, "the close held the cube");
}
