//! The rig check against emulated Dynamixel buses on pseudo-terminals (no iceoryx2): S1's two
//! MX-28 fingers (ids 1, 2) and the Cyton's eight servos (ids 0–7), healthy and with each
//! injected fault; the torque registers are read back from the emulated devices afterwards.

use std::collections::BTreeMap;

use temper_arm_driver::ArmDynamixel;
use temper_gripper_driver::{Config as GripperConfig, GripperModel};
use temper_kinematics::cyton;
use temper_protocol::Seconds;
use temper_servo_bus::{
    Addresses, BusClient, Device, ERR_OVERHEATING, ERR_OVERLOAD, EmulatedBus, FaultKind, Injection,
    Present, ServoModel,
};

use super::*;

/// Counts an emulated servo travels per status read: a move of 50 counts takes a few polls,
/// as on a real MX-28, and the same ones on every run (no wall clock in the model).
const COUNTS_PER_READ: u16 = 16;

/// MX-28-like servos: each goes towards its goal a little at every read, with no load.
struct Mx28Servos {
    /// id → (present position, goal).
    servos: BTreeMap<u8, (u16, u16)>,
    /// A servo that reports overload once it is below this count (something pushes on it).
    overload_below: Option<(u8, u16)>,
}

impl Mx28Servos {
    fn new(at: &[(u8, u16)]) -> Self {
        Self {
            servos: at.iter().map(|(id, p)| (*id, (*p, *p))).collect(),
            overload_below: None,
        }
    }
}

impl ServoModel for Mx28Servos {
    fn has(&self, id: u8) -> bool {
        self.servos.contains_key(&id)
    }
    fn move_to(&mut self, goals: &[(u8, u16)]) {
        for (id, g) in goals {
            if let Some(s) = self.servos.get_mut(id) {
                s.1 = *g;
            }
        }
    }
    fn present(&mut self, id: u8) -> Present {
        let Some((pos, goal)) = self.servos.get_mut(&id) else {
            return Present::default();
        };
        let step = pos.abs_diff(*goal).min(COUNTS_PER_READ);
        *pos = if *goal > *pos {
            *pos + step
        } else {
            *pos - step
        };
        let overloaded = self
            .overload_below
            .is_some_and(|(at, below)| at == id && *pos < below);
        Present {
            position: *pos,
            load: 0,
            error: if overloaded { ERR_OVERLOAD } else { 0 },
        }
    }
}

/// One emulated bus and the check configured for it.
struct Rig {
    bus: EmulatedBus<Mx28Servos>,
    cfg: BusCheckConfig,
    /// The servos the emulator has.
    present: Vec<u8>,
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    S1Fingers,
    Cyton,
}

const KINDS: [Kind; 2] = [Kind::S1Fingers, Kind::Cyton];

/// The rig's check, its bus with every configured servo but `missing`, at its start position
/// (S1: the fingers open, Table II; the Cyton: 0 rad).
fn rig(kind: Kind, missing: Option<u8>) -> Rig {
    let at: Vec<(u8, u16)> = match kind {
        Kind::S1Fingers => vec![(1, 2000), (2, 1850)],
        Kind::Cyton => (0..7)
            .map(|id| (id, 2048))
            .chain([(7, cyton::gripper_counts(0.0))])
            .collect(),
    };
    let at: Vec<(u8, u16)> = at
        .into_iter()
        .filter(|(id, _)| Some(*id) != missing)
        .collect();
    let device = Device::new(Protocol::V1, Addresses::MX28_V1, Mx28Servos::new(&at))
        .unwrap_or_else(|e| panic!("{e}"));
    let bus = EmulatedBus::spawn(device).unwrap_or_else(|e| panic!("{e}"));
    let mut cfg = match kind {
        Kind::S1Fingers => BusCheckConfig::gripper(&GripperConfig::default()),
        Kind::Cyton => {
            BusCheckConfig::cyton(&ArmDynamixel::default()).unwrap_or_else(|e| panic!("{e}"))
        }
    };
    cfg.bus.port = bus.path().to_string();
    cfg.bus.reply_timeout_ms = 30;
    cfg.move_timeout_s = Seconds::lit(0.3);
    let present = at.iter().map(|(id, _)| *id).collect();
    Rig { bus, cfg, present }
}

impl Rig {
    /// Switches the torque of every servo there on, as a driver may have left it.
    fn energise(&self) {
        let mut c = BusClient::open(&self.cfg.bus).unwrap_or_else(|e| panic!("{e}"));
        c.set_torque(&self.present, true)
            .unwrap_or_else(|e| panic!("{e}"));
        for id in &self.present {
            assert_eq!(c.read_torque(*id), Ok(true), "servo {id} energised");
        }
    }

    fn inject(&self, i: Injection) {
        if let Some(mut d) = self.bus.device() {
            d.faults_mut().inject(i);
        }
    }

    fn goal_writes(&self) -> u64 {
        self.bus
            .device()
            .map_or(u64::MAX, |d| d.heard().goal_writes)
    }

    /// Whether every servo there reads torque off in its emulated table (the torque-off
    /// SYNC_WRITE has no reply, so wait for the emulator to serve it, bounded).
    fn torque_is_off(&self) -> bool {
        (0..300).any(|_| {
            let off = self.present.iter().all(|id| {
                self.bus
                    .device()
                    .is_some_and(|d| d.torque(*id) == Some(false))
            });
            if !off {
                std::thread::sleep(Duration::from_millis(10));
            }
            off
        })
    }
}

/// The failed line naming servo `id`.
fn failed_line(report: &CheckReport, id: u8) -> String {
    report
        .failures()
        .find(|s| s.servo == Some(id))
        .map(|s| format!("{}: {}", s.what, s.detail))
        .unwrap_or_else(|| panic!("no failed check names servo {id}:\n{report}"))
}

#[test]
fn a_healthy_bus_passes_and_is_left_with_its_torque_off() {
    for kind in KINDS {
        let r = rig(kind, None);
        r.energise();
        let report = check(&r.cfg);
        let n = r.cfg.servos.len();
        assert!(report.passed(), "{kind:?}:\n{report}");
        // A ping, a read and a move per servo; torque on; torque off.
        assert_eq!(report.steps.len(), 3 * n + 2, "{kind:?}:\n{report}");
        assert!(
            report
                .render()
                .ends_with(&format!("PASS: {} checks ok\n", 3 * n + 2))
        );
        // Per servo: the hold, out, back.
        assert_eq!(r.goal_writes(), 3 * n as u64, "{kind:?}");
        assert!(r.torque_is_off(), "{kind:?}");
    }
}

#[test]
fn the_s1_report_reads_line_by_line() {
    let r = rig(Kind::S1Fingers, None);
    let text = check(&r.cfg).render().replace(r.bus.path(), "PORT");
    let expected = "\
rig check of PORT (Protocol 1.0, 57600 baud, servos 1, 2)
  ok    ping servo 1 (finger 1)
  ok    ping servo 2 (finger 2)
  ok    read servo 1 (finger 1): at 2000 counts, load 0
  ok    read servo 2 (finger 2): at 1850 counts, load 0
  ok    torque on (servos 1, 2): holding 2000, 1850
  ok    move servo 1 (finger 1): 2000 → 1950 → 2000 within 10 counts
  ok    move servo 2 (finger 2): 1850 → 1800 → 1850 within 10 counts
  ok    torque off (servos 1, 2): read back off from servos 1, 2
PASS: 8 checks ok
";
    assert_eq!(text, expected);
}

#[test]
fn a_stuck_servo_fails_naming_it_and_the_check_stops_there() {
    // Finger 2 is open, at the top of its range, so it moves down; the elbow moves up.
    for (kind, id, start, out) in [
        (Kind::S1Fingers, 2, 1850, 1800),
        (Kind::Cyton, 3, 2048, 2098),
    ] {
        let r = rig(kind, None);
        r.inject(Injection::on(id, FaultKind::Stuck));
        let report = check(&r.cfg);
        assert!(!report.passed(), "{kind:?}:\n{report}");
        assert_eq!(report.failed_servos(), vec![id], "{kind:?}:\n{report}");
        let line = failed_line(&report, id);
        let want =
            format!("servo {id} did not reach {out} within 0.3 s: stuck at {start} (load 0)");
        assert!(line.contains(&want), "{kind:?}: {line}");
        assert!(report.render().contains("FAIL: 1 of "), "{report}");
        // Holds for every servo, out and back for those before it, one try for it; no more.
        let n = r.cfg.servos.len() as u64;
        let before = r.cfg.servos.iter().position(|s| s.id == id).unwrap_or(0) as u64;
        assert_eq!(r.goal_writes(), n + 2 * before + 1, "{kind:?}");
        assert!(
            report
                .steps
                .last()
                .is_some_and(|s| s.what.starts_with("torque off") && s.passed)
        );
        assert!(r.torque_is_off(), "{kind:?}");
    }
}

#[test]
fn a_missing_servo_fails_naming_it_and_nothing_moves() {
    for (kind, id, name) in [
        (Kind::S1Fingers, 2, "finger 2"),
        (Kind::Cyton, 5, "wrist_pitch"),
    ] {
        let r = rig(kind, Some(id));
        r.energise();
        let report = check(&r.cfg);
        assert_eq!(report.failed_servos(), vec![id], "{kind:?}:\n{report}");
        let line = failed_line(&report, id);
        assert!(
            line.starts_with(&format!(
                "ping servo {id} ({name}): servo {id} did not answer"
            )),
            "{kind:?}: {line}"
        );
        assert_eq!(r.goal_writes(), 0, "{kind:?}: no goal was sent");
        assert!(r.torque_is_off(), "{kind:?}");
        let off = report
            .steps
            .last()
            .map(|s| s.detail.clone())
            .unwrap_or_default();
        assert!(off.contains(&format!("not from {id}")), "{off}");
    }
}

#[test]
fn an_error_bit_or_a_bad_checksum_fails_naming_the_servo_and_the_fault() {
    for (kind, id) in [(Kind::S1Fingers, 1), (Kind::Cyton, 6)] {
        let r = rig(kind, None);
        r.energise();
        r.inject(Injection::on(id, FaultKind::ErrorBits(ERR_OVERHEATING)));
        let report = check(&r.cfg);
        assert_eq!(report.failed_servos(), vec![id], "{kind:?}:\n{report}");
        let line = failed_line(&report, id);
        assert!(
            line.contains(&format!("servo {id} reports overheating")),
            "{line}"
        );
        assert_eq!(r.goal_writes(), 0, "{kind:?}: nothing moved");
        assert!(r.torque_is_off(), "{kind:?}");
    }
    let r = rig(Kind::S1Fingers, None);
    r.energise();
    r.inject(Injection::on(2, FaultKind::CorruptChecksum));
    let report = check(&r.cfg);
    assert_eq!(report.failed_servos(), vec![2], "{report}");
    assert!(failed_line(&report, 2).contains("servo 2's reply to the ping failed its checksum"));
    assert!(r.torque_is_off());
}

#[test]
fn an_error_bit_while_moving_stops_the_check_with_the_torque_off() {
    let r = rig(Kind::S1Fingers, None);
    // Finger 1 goes down from 2000 on its excursion: pushed on below 1970, it reports overload.
    if let Some(mut d) = r.bus.device() {
        d.model_mut().overload_below = Some((1, 1970));
    }
    let report = check(&r.cfg);
    assert_eq!(report.failed_servos(), vec![1], "{report}");
    let first = report
        .failures()
        .next()
        .map(|s| format!("{}: {}", s.what, s.detail));
    assert_eq!(
        first.as_deref(),
        Some("move servo 1 (finger 1): servo 1 reports overload (error bits 0x20)"),
        "{report}"
    );
    assert!(
        !report
            .steps
            .iter()
            .any(|s| s.what.starts_with("move servo 2")),
        "the check stopped at the first failure:\n{report}"
    );
    assert!(r.torque_is_off());
}

#[test]
fn an_unopenable_port_or_a_bad_config_fails_without_a_panic() {
    let mut cfg = BusCheckConfig::gripper(&GripperConfig::default());
    cfg.bus.port = "/dev/temper-no-such-port".into();
    let report = check(&cfg);
    assert!(!report.passed());
    let text = report.render();
    assert!(
        text.contains("FAIL  open /dev/temper-no-such-port: serial port"),
        "{text}"
    );
    assert!(text.ends_with("FAIL: 1 of 1 checks failed\n"), "{text}");
    cfg.tolerance_counts = 50;
    let text = check(&cfg).render();
    assert!(
        text.contains("FAIL  configuration: rig check `tolerance_counts`"),
        "{text}"
    );
}

#[test]
fn configs_come_from_the_drivers_and_bad_ones_are_named() {
    let s1 = BusCheckConfig::gripper(&GripperConfig::default());
    assert_eq!(s1.validate(), Ok(()));
    let limits: Vec<(u8, [u16; 2])> = s1.servos.iter().map(|s| (s.id, s.limits)).collect();
    assert_eq!(limits, vec![(1, [800, 2000]), (2, [650, 1850])]);
    assert_eq!(s1.bus.baud, 57_600);
    let cyton_gripper = GripperConfig {
        model: GripperModel::Cyton,
        ..GripperConfig::default()
    };
    let g = BusCheckConfig::gripper(&cyton_gripper);
    assert_eq!(
        g.servos
            .iter()
            .map(|s| (s.id, s.limits))
            .collect::<Vec<_>>(),
        vec![(7, [317, 707])]
    );
    let arm = BusCheckConfig::cyton(&ArmDynamixel::default()).unwrap_or_default();
    assert_eq!(arm.validate(), Ok(()));
    assert_eq!(arm.ids(), (0..8).collect::<Vec<u8>>());
    assert_eq!(arm.bus.baud, 1_000_000);
    // science §5.1 shoulder_roll ±2.7 rad at 4096 / 2π counts per rad around 2048 (§5.4).
    assert_eq!(arm.servos.first().map(|s| s.limits), Some([288, 3808]));
    assert_eq!(arm.servos.last().map(|s| s.name.as_str()), Some("gripper"));
    let narrow = ArmDynamixel {
        counts_per_rad: 2000.0,
        ..ArmDynamixel::default()
    };
    assert!(BusCheckConfig::cyton(&narrow).is_err_and(|e| e.to_string().contains("shoulder_roll")));

    let bad = |f: &dyn Fn(&mut BusCheckConfig)| {
        let mut c = s1.clone();
        f(&mut c);
        c.validate().map_err(|e| e.field)
    };
    assert_eq!(bad(&|c| c.servos.clear()), Err("servos"));
    assert_eq!(bad(&|c| c.servos[1].id = 1), Err("servos"));
    assert_eq!(bad(&|c| c.servos[0].id = 254), Err("servos"));
    assert_eq!(bad(&|c| c.servos[0].limits = [2000, 800]), Err("servos"));
    assert_eq!(bad(&|c| c.servos[0].limits = [800, 5000]), Err("servos"));
    assert_eq!(bad(&|c| c.move_counts = 700), Err("move_counts"));
    assert_eq!(bad(&|c| c.move_counts = 0), Err("tolerance_counts"));
    assert_eq!(bad(&|c| c.tolerance_counts = 50), Err("tolerance_counts"));
    assert_eq!(
        bad(&|c| c.move_timeout_s = Seconds::lit(61.0)),
        Err("move_timeout_s")
    );
    assert_eq!(bad(&|c| c.poll_ms = 0), Err("poll_ms"));
    assert_eq!(bad(&|c| c.bus.retries = 3), Err("bus"));

    let json = r#"{"bus":{"port":"/dev/ttyUSB1","baud":1000000},"servos":[{"id":3,"limits":[1000,3000]}],"move_counts":40}"#;
    let c: BusCheckConfig = serde_json::from_str(json).unwrap();
    assert_eq!(
        (c.bus.port.as_str(), c.move_counts, c.tolerance_counts),
        ("/dev/ttyUSB1", 40, 10)
    );
    assert_eq!(c.validate(), Ok(()));
    assert!(serde_json::from_str::<BusCheckConfig>(r#"{"move":40}"#).is_err());
}
