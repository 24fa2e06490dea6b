use temper_protocol::Header;
use temper_protocol::gripper::{GripperCommand, GripperOp, GripperOutcome};
use temper_servo_bus::{
    Addresses, BusConfig, Device, ERR_OVERLOAD, EmulatedBus, FaultKind, IdealServos, Injection, Op,
    Protocol,
};

use super::*;
use crate::{CytonGripper, Fingers, GripperService};

/// An emulated MX-28 bus with `ids` at `position`, and its config for a driver.
fn emulated(ids: &[u8], position: u16) -> (EmulatedBus<IdealServos>, BusConfig) {
    let addr = Addresses::MX28_V1.with_clock();
    let device = Device::new(Protocol::V1, addr, IdealServos::new(ids, position))
        .unwrap_or_else(|e| panic!("{e}"));
    let bus = EmulatedBus::spawn(device).unwrap_or_else(|e| panic!("{e}"));
    let cfg = BusConfig {
        port: bus.path().to_string(),
        addresses: addr,
        reply_timeout_ms: 30,
        ..BusConfig::default()
    };
    (bus, cfg)
}

fn fingers(cfg: &BusConfig) -> DynamixelFingers {
    let cal = [FingerCalibration::FINGER1, FingerCalibration::FINGER2];
    DynamixelFingers::open(cfg, [1, 2], &cal).unwrap_or_else(|e| panic!("{e}"))
}

fn heard(bus: &EmulatedBus<IdealServos>) -> u64 {
    bus.device().map_or(0, |d| d.heard().packets)
}

fn torque(bus: &EmulatedBus<IdealServos>, id: u8) -> Option<bool> {
    bus.device().and_then(|d| d.torque(id))
}

/// Waits (bounded) for the emulator to serve a sync-write, which has no reply to wait for.
fn eventually(f: impl Fn() -> bool) -> bool {
    (0..500).any(|_| {
        let ok = f();
        if !ok {
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        ok
    })
}

fn cmd(seq: u64, op: GripperOp, action: u32) -> GripperCommand {
    GripperCommand {
        header: Header::new(seq, 9),
        op: op as u32,
        action,
    }
}

#[test]
fn s1_steps_drive_the_emulated_fingers() {
    let (bus, cfg) = emulated(&[1, 2], 1700);
    let mut service = GripperService::new(Fingers::default(), fingers(&cfg));
    let st = service.handle(&cmd(1, GripperOp::Open, 0));
    assert_eq!(
        GripperOutcome::from_wire(st.outcome),
        Some(GripperOutcome::Done)
    );
    assert_eq!(st.position, [2000, 1850]);
    assert_eq!(torque(&bus, 1), Some(true));
    let st = service.handle(&cmd(2, GripperOp::Step, 2));
    assert_eq!((st.position, st.step), ([1950, 1800], [1, 1]));
    // The emulator's clock: one ideal move per write, 1 ms each.
    assert_eq!(st.device_time_ns, 2_000_000);
    drop(service);
    assert!(heard(&bus) > 0);
    assert!(
        eventually(|| torque(&bus, 1) == Some(false) && torque(&bus, 2) == Some(false)),
        "torque off on shutdown"
    );
    // Left safe: the fingers were opened before the torque went off.
    assert_eq!((position(&bus, 1), position(&bus, 2)), (2000, 1850));
}

/// Where servo `id` of the emulator stands.
fn position(bus: &EmulatedBus<IdealServos>, id: u8) -> u16 {
    use temper_servo_bus::ServoModel;
    bus.device()
        .map_or(0, |mut d| d.model_mut().present(id).position)
}

#[test]
fn a_goal_outside_the_limits_is_refused_before_the_bus() {
    let (bus, cfg) = emulated(&[1, 2], 1700);
    let mut f = fingers(&cfg);
    let before = heard(&bus);
    let e = f.write_goals([2100, 1000]);
    assert_eq!(
        e,
        Err(BackendFault::Bus(BusFault::OutsideLimits {
            id: 1,
            goal: 2100,
            min: 800,
            max: 2000
        }))
    );
    assert!(matches!(
        f.write_goals([1000, 600]),
        Err(BackendFault::Bus(BusFault::OutsideLimits { id: 2, .. }))
    ));
    assert_eq!(heard(&bus), before, "the emulator saw no packet");
    let (bus7, cfg7) = emulated(&[7], 707);
    let before = heard(&bus7);
    let mut cyton = DynamixelCyton::open(&cfg7).unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(
        cyton.write_goal(900),
        Err(BackendFault::Bus(BusFault::OutsideLimits {
            id: 7,
            min: 317,
            max: 707,
            ..
        }))
    ));
    assert_eq!(heard(&bus7), before, "the emulator saw no packet");
}

#[test]
fn a_fault_names_its_cause_and_switches_the_torque_off() {
    let (bus, cfg) = emulated(&[1, 2], 1700);
    let mut f = fingers(&cfg);
    assert!(f.write_goals([1900, 1800]).is_ok());
    assert_eq!(torque(&bus, 2), Some(true));
    if let Some(mut d) = bus.device() {
        d.faults_mut()
            .inject(Injection::times(1, FaultKind::ErrorBits(ERR_OVERLOAD), 1));
    }
    let e = f.read().err().map(|e| e.to_string());
    assert_eq!(
        e.as_deref(),
        Some("servo 1 reports overload (error bits 0x20)")
    );
    assert!(
        f.read().is_ok(),
        "the read serialises behind the torque-off sync-write"
    );
    assert_eq!(
        (torque(&bus, 1), torque(&bus, 2)),
        (Some(false), Some(false))
    );
    if let Some(mut d) = bus.device() {
        d.faults_mut()
            .inject(Injection::on(2, FaultKind::DropReply));
    }
    assert!(matches!(
        f.read(),
        Err(BackendFault::Bus(BusFault::Timeout {
            id: 2,
            op: Op::Read,
            ..
        }))
    ));
    if let Some(mut d) = bus.device() {
        d.faults_mut().clear();
        d.faults_mut().inject(Injection::on(1, FaultKind::Stuck));
    }
    let e = f.write_goals([1500, 1500]).err().map(|e| e.to_string());
    assert_eq!(
        e.as_deref(),
        Some("servo 1 is stuck: it stayed at 1900 counts (load 0) with its goal at 1500")
    );
}

#[test]
fn the_cyton_gripper_closes_and_opens_on_servo_7() {
    let (bus, cfg) = emulated(&[7], 707);
    let backend = DynamixelCyton::open(&cfg).unwrap_or_else(|e| panic!("{e}"));
    let mut g = CytonGripper::new(backend);
    let st = g.handle(&cmd(1, GripperOp::Close, 0));
    assert_eq!(
        GripperOutcome::from_wire(st.outcome),
        Some(GripperOutcome::Done)
    );
    assert_eq!((st.position[0], st.closed[0]), (317, 1));
    let st = g.handle(&cmd(2, GripperOp::Open, 0));
    assert_eq!((st.position[0], st.closed[0]), (707, 0));
    if let Some(mut d) = bus.device() {
        d.faults_mut()
            .inject(Injection::on(7, FaultKind::CorruptChecksum));
    }
    let st = g.handle(&cmd(3, GripperOp::Query, 0));
    assert_eq!(
        GripperOutcome::from_wire(st.outcome),
        Some(GripperOutcome::Fault)
    );
    assert_eq!(
        st.reason.as_str(),
        "servo 7's reply to the read failed its checksum"
    );
}
