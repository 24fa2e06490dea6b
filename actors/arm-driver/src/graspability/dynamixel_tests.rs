use std::f64::consts::PI;

use temper_kinematics::cyton::READY;
use temper_protocol::grasp::Approach;
use temper_protocol::s0_trial::S0Step;
use temper_servo_bus::{
    Addresses, Device, ERR_OVERHEATING, EmulatedBus, FaultKind, IdealServos, Injection, Protocol,
};

use super::*;

fn emulated() -> (EmulatedBus<IdealServos>, ArmDynamixel) {
    let addr = Addresses::MX28_V1.with_clock();
    let ids = [0, 1, 2, 3, 4, 5, 6];
    let device = Device::new(Protocol::V1, addr, IdealServos::new(&ids, 2048))
        .unwrap_or_else(|e| panic!("{e}"));
    let bus = EmulatedBus::spawn(device).unwrap_or_else(|e| panic!("{e}"));
    let mut cfg = ArmDynamixel::default();
    cfg.bus.port = bus.path().to_string();
    cfg.bus.addresses = addr;
    cfg.bus.reply_timeout_ms = 30;
    (bus, cfg)
}

fn motion(joints: Joints) -> ToolMove {
    ToolMove {
        tool_pose: pose_to_wire(&cyton::fk(&joints)),
        joints,
        duration_s: 1.5,
        step: S0Step::Reach,
        approach: Approach::TopDown,
    }
}

fn heard(bus: &EmulatedBus<IdealServos>) -> u64 {
    bus.device().map_or(0, |d| d.heard().packets)
}

#[test]
fn the_mapping_holds_spec_limits() {
    let c = ArmDynamixel::default();
    assert_eq!(c.problem(), None);
    assert_eq!(
        (c.count(0.0), c.count(PI / 2.0), c.count(-2.7)),
        (Some(2048), Some(3072), Some(288))
    );
    assert_eq!(c.count(f64::NAN), None);
    assert!((c.rad(3072) - PI / 2.0).abs() < 1e-12);
    let mut bad = c.clone();
    bad.joint_ids[3] = 1;
    assert!(bad.problem().is_some_and(|p| p.contains("distinct")));
    bad = c.clone();
    bad.counts_per_rad = 1000.0;
    assert!(bad.problem().is_some_and(|p| p.contains("shoulder_roll")));
}

#[test]
fn a_motion_sync_writes_the_joints_and_reports_their_forward_kinematics() {
    let (bus, cfg) = emulated();
    let mut arm = DynamixelJoints::open(&cfg).unwrap_or_else(|e| panic!("{e}"));
    let st = arm
        .move_tool(&motion(READY))
        .unwrap_or_else(|e| panic!("{e}"));
    let back = arm.read_joints().unwrap_or_default();
    for (a, b) in back.iter().zip(READY) {
        assert!(
            (a - b).abs() <= 0.5 / cfg.counts_per_rad + 1e-12,
            "{back:?}"
        );
    }
    let want = pose_to_wire(&cyton::fk(&READY));
    let miss = (0..3)
        .map(|i| (st.tool_pose[i] - want[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(miss < 0.002, "{miss} m");
    assert_eq!(
        st.device_time_ns, 1_000_000,
        "one move on the emulator's clock"
    );
    assert_eq!(bus.device().map(|d| d.heard().goal_writes), Some(7));
}

#[test]
fn a_joint_outside_its_limits_is_refused_before_the_bus() {
    let (bus, cfg) = emulated();
    let mut arm = DynamixelJoints::open(&cfg).unwrap_or_else(|e| panic!("{e}"));
    let before = heard(&bus);
    let mut q = READY;
    q[3] = 1.6; // elbow_pitch: science §5.1 [−2, 1.5]
    let e = arm.move_tool(&motion(q)).err();
    assert!(
        matches!(
            e,
            Some(BackendFault::Bus(BusFault::OutsideLimits { id: 3, .. }))
        ),
        "{e:?}"
    );
    q[3] = f64::NAN;
    assert!(arm.move_tool(&motion(q)).is_err());
    assert_eq!(heard(&bus), before, "the emulator saw no packet");
}

#[test]
fn a_servo_fault_aborts_the_motion_with_its_reason() {
    let (bus, cfg) = emulated();
    let mut arm = DynamixelJoints::open(&cfg).unwrap_or_else(|e| panic!("{e}"));
    if let Some(mut d) = bus.device() {
        d.faults_mut().inject(Injection::times(
            5,
            FaultKind::ErrorBits(ERR_OVERHEATING),
            1,
        ));
    }
    let e = arm.move_tool(&motion(READY)).err().map(|e| e.to_string());
    assert_eq!(
        e.as_deref(),
        Some("servo 5 reports overheating (error bits 0x04)")
    );
    if let Some(mut d) = bus.device() {
        d.faults_mut().inject(Injection::on(2, FaultKind::Stuck));
    }
    let mut q = READY;
    q[2] = 0.5;
    let e = arm.move_tool(&motion(q)).err();
    assert!(
        matches!(e, Some(BackendFault::Bus(BusFault::Stuck { id: 2, .. }))),
        "{e:?}"
    );
}
