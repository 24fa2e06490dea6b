//! The EGM backend against temper-egm's emulated controller over real UDP sockets on
//! loopback (no iceoryx2): motions, each injected fault by name with no setpoint after it,
//! a silent controller, a refused goal that sends no motion, and stopping mid-motion.

use std::net::UdpSocket;
use std::sync::{Arc, Mutex};

use temper_egm::{ControllerConfig, EmulatedController, EmulatorLink, FaultKind, InjectedFault};
use temper_protocol::Header;
use temper_protocol::arm::{ArmGoal, ArmMotion, ArmOutcome};

use super::*;
use crate::coin::driver::Driver;
use crate::coin::planner::Planner;

/// A free loopback UDP port.
fn free_port() -> SocketAddr {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
}

struct Rig {
    controller: EmulatedController,
    arrivals: Arc<Mutex<Vec<JointsDeg>>>,
    cfg: EgmArmConfig,
}

fn rig(faults: Vec<InjectedFault>, lockstep: bool) -> Rig {
    let sensor = free_port();
    let arrivals = Arc::new(Mutex::new(Vec::new()));
    let controller = EmulatedController::spawn(
        ControllerConfig {
            faults,
            ..ControllerConfig::default()
        },
        EmulatorLink {
            bind: "127.0.0.1:0".parse().unwrap(),
            sensor,
            lockstep,
            timing: false,
        },
        {
            let arrivals = Arc::clone(&arrivals);
            move |q| arrivals.lock().unwrap().push(*q)
        },
    )
    .unwrap();
    let cfg = EgmArmConfig {
        bind: sensor.to_string(),
        controller: controller.local_addr().to_string(),
        stream: StreamConfig::default(),
    };
    Rig {
        controller,
        arrivals,
        cfg,
    }
}

fn arm(cfg: &EgmArmConfig) -> EgmArm<'static> {
    let arm = EgmArm::open(
        cfg,
        [0.0, 0.0, 0.15],
        Duration::from_secs(20),
        Box::new(|| false),
    )
    .unwrap();
    assert!(arm.wait_for_feedback(Duration::from_secs(5)).is_some());
    arm
}

fn goal(motion: ArmMotion, target_mm: [f32; 2]) -> ArmGoal {
    ArmGoal {
        header: Header::new(1, 1),
        motion: motion as u32,
        target_mm,
    }
}

#[test]
fn the_arm_goes_to_each_goal_and_the_controller_arrives_there_first() {
    let r = rig(Vec::new(), true);
    let planner = Planner::default();
    let mut d = Driver::new(planner, arm(&r.cfg), 0.005);
    for (motion, target) in [
        (ArmMotion::Home, [0.0, 0.0]),
        (ArmMotion::OverTarget, [40.0, -60.0]),
        (ArmMotion::Away, [0.0, 0.0]),
    ] {
        let expected = planner.plan_wire(motion as u32, target).unwrap();
        let s = d.handle(&goal(motion, target));
        assert_eq!(
            ArmOutcome::from_wire(s.outcome),
            Some(ArmOutcome::Reached),
            "{:?}",
            s.reason
        );
        // Done on the feedback after the controller came into position: exactly the goal.
        assert_eq!(s.position_m, expected.position_m);
        assert_eq!(
            r.arrivals.lock().unwrap().last(),
            Some(&expected.joints_deg)
        );
    }
    assert_eq!(r.controller.counts().motions, 3);
    assert_eq!(r.arrivals.lock().unwrap().len(), 3);
}

#[test]
fn paced_at_the_controllers_cycle_a_motion_gets_there_too() {
    let r = rig(Vec::new(), false);
    let mut a = arm(&r.cfg);
    let to = [5.0, 0.0, 0.0, 0.0, 85.0, 0.0];
    let before = r.controller.counts().feedbacks;
    assert_eq!(a.move_joints(to).unwrap(), to);
    // Counted on the controller's clock, not the wall's: a 5° motion at 50 °/s peak lasts
    // π/2 · 5/50 s = 0.157 s, at least 39 cycles of 4 ms, each one feedback.
    let cycles = r.controller.counts().feedbacks - before;
    assert!(cycles >= 39, "{cycles} cycles");
}

#[test]
fn each_injected_fault_aborts_the_motion_by_name_and_no_setpoint_follows() {
    for (kind, name) in [
        (FaultKind::MotorsOff, "the controller's motors are off"),
        (FaultKind::EStop, "emergency stop"),
        (FaultKind::Collision, "collision stop"),
        (
            FaultKind::RapidStop,
            "the controller's RAPID program has stopped",
        ),
        (FaultKind::EgmStop, "EGM is not running"),
        (
            FaultKind::Lost,
            "no feedback from the controller for 25 cycles",
        ),
    ] {
        let r = rig(
            vec![InjectedFault {
                kind,
                motion: 1,
                after_cycles: 20,
                cycles: 200,
            }],
            true,
        );
        let mut a = arm(&r.cfg);
        let to = [30.0, 10.0, -10.0, 0.0, 80.0, 0.0];
        let e = a.move_joints(to).unwrap_err().to_string();
        assert!(e.starts_with(name), "{kind:?}: {e}");
        let after = r.controller.counts().setpoints;
        std::thread::sleep(Duration::from_millis(150));
        assert_eq!(
            r.controller.counts().setpoints,
            after,
            "{kind:?}: a setpoint after the fault"
        );
        // Cleared (the fault lasts 200 cycles, 0.8 s at rest): the rerun of the motion gets
        // there.
        std::thread::sleep(Duration::from_millis(800));
        assert_eq!(a.move_joints(to).unwrap(), to, "{kind:?}");
        assert!(r.arrivals.lock().unwrap().contains(&to));
    }
}

#[test]
fn a_short_loss_of_feedback_or_late_feedback_only_slows_a_motion() {
    for kind in [FaultKind::Lost, FaultKind::Late] {
        let r = rig(
            vec![InjectedFault {
                kind,
                motion: 1,
                after_cycles: 20,
                cycles: 5,
            }],
            true,
        );
        let mut a = arm(&r.cfg);
        let to = [10.0, 5.0, 0.0, 0.0, 85.0, 0.0];
        assert_eq!(a.move_joints(to).unwrap(), to, "{kind:?}");
    }
}

#[test]
fn a_controller_that_never_answers_is_named() {
    let r = rig(
        vec![InjectedFault {
            kind: FaultKind::Silent,
            motion: 0,
            after_cycles: 0,
            cycles: 1,
        }],
        true,
    );
    let mut a = EgmArm::open(
        &r.cfg,
        [0.0; 3],
        Duration::from_secs(20),
        Box::new(|| false),
    )
    .unwrap();
    assert_eq!(a.wait_for_feedback(Duration::from_millis(200)), None);
    let e = a.move_joints([0.0, 0.0, 0.0, 0.0, 80.0, 0.0]).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("no feedback from the controller for 25 cycles"),
        "{e}"
    );
    assert_eq!((a.sent(), r.controller.counts().setpoints), (0, 0));
}

#[test]
fn a_goal_outside_the_limits_is_refused_before_any_motion_setpoint() {
    let r = rig(Vec::new(), true);
    let mut d = Driver::new(Planner::default(), arm(&r.cfg), 0.005);
    std::thread::sleep(Duration::from_millis(50));
    let s = d.handle(&goal(ArmMotion::OverTarget, [412.0, 100.0]));
    assert_eq!(ArmOutcome::from_wire(s.outcome), Some(ArmOutcome::Refused));
    std::thread::sleep(Duration::from_millis(50));
    let c = r.controller.counts();
    // The stream held the arm where it was: setpoints flowed, none of them a motion.
    assert!(c.setpoints > 0);
    assert_eq!((c.motions, r.arrivals.lock().unwrap().len()), (0, 0));
    assert_eq!(
        c.last_setpoint,
        Some(ControllerConfig::default().initial_joints_deg)
    );
    // The backend checks the ranges too, before anything of the goal leaves.
    let a = d.backend_mut();
    let e = a
        .move_joints([190.0, 0.0, 0.0, 0.0, 90.0, 0.0])
        .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("refused before any setpoint: axis 1"),
        "{e}"
    );
    assert_eq!(a.motions(), 0);
    std::thread::sleep(Duration::from_millis(30));
    assert_eq!(r.controller.counts().motions, 0);
}

#[test]
fn a_datagram_from_elsewhere_or_garbage_is_refused_and_counted() {
    let r = rig(Vec::new(), true);
    let a = arm(&r.cfg);
    let intruder = UdpSocket::bind("127.0.0.1:0").unwrap();
    for bytes in [&b"x,y,d"[..], &[0xff; 40][..]] {
        intruder.send_to(bytes, &r.cfg.bind).unwrap();
    }
    let start = Instant::now();
    while a.malformed() < 2 {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "{}",
            a.malformed()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn stopping_mid_motion_sends_one_hold_and_ends_the_stream() {
    let r = rig(Vec::new(), false);
    let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let mut a = EgmArm::open(&r.cfg, [0.0; 3], Duration::from_secs(20), {
        let stop = Arc::clone(&stop);
        Box::new(move || stop.load(Ordering::Relaxed))
    })
    .unwrap();
    assert!(a.wait_for_feedback(Duration::from_secs(5)).is_some());
    let to = [60.0, 0.0, 0.0, 0.0, 90.0, 0.0];
    std::thread::spawn({
        let stop = Arc::clone(&stop);
        move || {
            std::thread::sleep(Duration::from_millis(300));
            stop.store(true, Ordering::Relaxed);
        }
    });
    assert!(matches!(a.move_joints(to), Err(BackendFault::Shutdown)));
    drop(a);
    std::thread::sleep(Duration::from_millis(20));
    let c = r.controller.counts();
    let last = c.last_setpoint.unwrap();
    // The last setpoint holds the axes partway, where the feedback had them: not a motion.
    assert!(last[0] > 0.0 && last[0] < 60.0, "{last:?}");
    assert!(c.last_was_hold, "{last:?} is no feedback's position");
    std::thread::sleep(Duration::from_millis(50));
    assert_eq!(
        r.controller.counts().setpoints,
        c.setpoints,
        "the stream has stopped"
    );
}
