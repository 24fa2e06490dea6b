//! Packet-level tests of the host client against the emulated bus on a pseudo-terminal:
//! ping, read, write, sync-write, and each injected fault giving its named `BusFault`.

use std::time::Duration;

use temper_servo_bus::{
    Addresses, BusClient, BusConfig, BusFault, Device, ERR_ANGLE_LIMIT, ERR_OVERHEATING,
    ERR_OVERLOAD, EmulatedBus, FaultKind, IdealServos, Injection, Op, Protocol, ServoState,
};

fn addresses(p: Protocol) -> Addresses {
    match p {
        Protocol::V1 => Addresses::MX28_V1.with_clock(),
        Protocol::V2 => Addresses::X_SERIES_V2.with_clock(),
    }
}

/// An emulated bus with ideal servos 1 and 2 at 2048, and a client that opened its pty by
/// path, as a driver would.
fn rig(p: Protocol, retries: u8) -> (EmulatedBus<IdealServos>, BusClient) {
    let device = Device::new(p, addresses(p), IdealServos::new(&[1, 2], 2048))
        .unwrap_or_else(|e| panic!("{e}"));
    let bus = EmulatedBus::spawn(device).unwrap_or_else(|e| panic!("{e}"));
    let cfg = BusConfig {
        port: bus.path().to_string(),
        baud: 57_600,
        protocol: p,
        addresses: addresses(p),
        reply_timeout_ms: 30,
        retries,
        ..BusConfig::default()
    };
    let client = BusClient::open(&cfg).unwrap_or_else(|e| panic!("{e}"));
    (bus, client)
}

fn inject(bus: &EmulatedBus<IdealServos>, i: Injection) {
    if let Some(mut d) = bus.device() {
        d.faults_mut().inject(i);
    }
}

fn packets(bus: &EmulatedBus<IdealServos>) -> u64 {
    bus.device().map_or(0, |d| d.heard().packets)
}

#[test]
fn ping_read_write_and_sync_write_on_both_protocols() {
    for p in [Protocol::V1, Protocol::V2] {
        let (bus, mut c) = rig(p, 0);
        assert_eq!(c.ping(1), Ok(()), "{p:?}");
        assert_eq!(c.ping(2), Ok(()), "{p:?}");
        assert!(
            matches!(
                c.ping(9),
                Err(BusFault::Timeout {
                    id: 9,
                    op: Op::Ping,
                    ..
                })
            ),
            "{p:?}: nobody answers for id 9"
        );
        if let Some(mut d) = bus.device() {
            d.model_mut().set_load(2, 1100);
        }
        assert_eq!(
            c.read_state(2),
            Ok(ServoState {
                position: 2048,
                load: 1100
            })
        );
        c.write_goal(1, 2000)
            .unwrap_or_else(|e| panic!("{p:?}: {e}"));
        assert_eq!(c.read_state(1).map(|s| s.position), Ok(2000));
        assert_eq!(bus.device().and_then(|d| d.torque(1)), Some(true));
        c.sync_write_goals(&[1, 2], &[1500, 1350])
            .unwrap_or_else(|e| panic!("{p:?}: {e}"));
        let states = c.read_states(&[1, 2]).unwrap_or_default();
        assert_eq!(
            states.iter().map(|s| s.position).collect::<Vec<_>>(),
            vec![1500, 1350]
        );
        c.set_torque(&[1, 2], false)
            .unwrap_or_else(|e| panic!("{p:?}: {e}"));
        // Wait for the sync-write (no reply) to be served: the next read is behind it.
        assert!(c.read_state(1).is_ok());
        assert_eq!(bus.device().and_then(|d| d.torque(2)), Some(false));
        assert_eq!(c.read_torque(2), Ok(false), "{p:?}");
        assert_eq!(c.read_torque(1), Ok(false), "{p:?}");
        c.write_goal(1, 2000)
            .unwrap_or_else(|e| panic!("{p:?}: {e}"));
        assert_eq!(
            c.read_torque(1),
            Ok(true),
            "{p:?}: a goal switches the torque on"
        );
        // The emulator's clock: the ideal servos count 1 ms per move (three so far).
        assert_eq!(c.device_time_ns(1), Ok(3_000_000));
        let settled = c
            .move_and_settle(&[1, 2], &[1800, 1700], Duration::ZERO)
            .unwrap_or_default();
        assert_eq!(
            settled.iter().map(|s| s.position).collect::<Vec<_>>(),
            vec![1800, 1700]
        );
    }
}

#[test]
fn each_injected_fault_gives_its_named_fault() {
    for p in [Protocol::V1, Protocol::V2] {
        let (bus, mut c) = rig(p, 0);
        inject(&bus, Injection::on(1, FaultKind::CorruptChecksum));
        assert_eq!(
            c.read_state(1),
            Err(BusFault::Checksum {
                id: 1,
                op: Op::Read
            })
        );
        assert_eq!(
            c.ping(1),
            Err(BusFault::Checksum {
                id: 1,
                op: Op::Ping
            })
        );
        assert_eq!(
            c.write_goal(1, 100),
            Err(BusFault::Checksum {
                id: 1,
                op: Op::Write
            })
        );
        if let Some(mut d) = bus.device() {
            d.faults_mut().clear();
        }

        inject(&bus, Injection::on(2, FaultKind::DropReply));
        assert!(matches!(
            c.read_state(2),
            Err(BusFault::Timeout {
                id: 2,
                op: Op::Read,
                ..
            })
        ));
        assert!(matches!(
            c.ping(2),
            Err(BusFault::Timeout {
                id: 2,
                op: Op::Ping,
                ..
            })
        ));
        assert!(c.read_state(1).is_ok(), "servo 1 still answers");
        if let Some(mut d) = bus.device() {
            d.faults_mut().clear();
        }

        for bits in [ERR_OVERLOAD, ERR_OVERHEATING, ERR_ANGLE_LIMIT] {
            inject(&bus, Injection::times(1, FaultKind::ErrorBits(bits), 1));
            let f = c.read_state(1);
            assert_eq!(f, Err(BusFault::ServoError { id: 1, bits }), "{p:?}");
        }
        let reason = BusFault::ServoError {
            id: 1,
            bits: ERR_OVERLOAD,
        }
        .to_string();
        assert!(reason.contains("overload"), "{reason}");

        inject(&bus, Injection::on(2, FaultKind::Stuck));
        let r = c.move_and_settle(&[1, 2], &[1000, 1100], Duration::ZERO);
        assert_eq!(
            r,
            Err(BusFault::Stuck {
                id: 2,
                goal: 1100,
                position: 2048,
                load: 0
            }),
            "{p:?}"
        );
    }
}

#[test]
fn one_retry_recovers_a_lost_reply_and_never_more() {
    let (bus, mut c) = rig(Protocol::V1, 1);
    inject(&bus, Injection::times(1, FaultKind::CorruptChecksum, 1));
    let before = packets(&bus);
    assert!(c.read_state(1).is_ok());
    assert_eq!(packets(&bus) - before, 2, "the read and its one retry");
    inject(&bus, Injection::times(1, FaultKind::DropReply, 5));
    let before = packets(&bus);
    assert!(matches!(c.read_state(1), Err(BusFault::Timeout { .. })));
    assert_eq!(packets(&bus) - before, 2, "one retry, no storm");
    if let Some(mut d) = bus.device() {
        d.faults_mut().clear();
    }
    // A servo's own error is not retried.
    inject(&bus, Injection::on(1, FaultKind::ErrorBits(ERR_OVERLOAD)));
    let before = packets(&bus);
    assert!(matches!(c.ping(1), Err(BusFault::ServoError { .. })));
    assert_eq!(packets(&bus) - before, 1);
}

#[test]
fn goals_outside_the_limits_send_nothing() {
    let (bus, mut c) = rig(Protocol::V1, 1);
    c.set_limits(1, 800, 2000);
    c.set_limits(2, 650, 1850);
    let before = packets(&bus);
    assert_eq!(
        c.write_goal(1, 2100),
        Err(BusFault::OutsideLimits {
            id: 1,
            goal: 2100,
            min: 800,
            max: 2000
        })
    );
    assert!(matches!(
        c.sync_write_goals(&[1, 2], &[1000, 600]),
        Err(BusFault::OutsideLimits { id: 2, .. })
    ));
    assert!(matches!(
        c.move_and_settle(&[1, 2], &[700, 1000], Duration::ZERO),
        Err(BusFault::OutsideLimits { id: 1, .. })
    ));
    assert!(matches!(
        c.sync_write_goals(&[], &[]),
        Err(BusFault::Request(_))
    ));
    assert_eq!(packets(&bus), before, "the emulator saw no packet");
    assert!(c.write_goal(1, 1200).is_ok());
    assert_eq!(packets(&bus), before + 1);
}

#[test]
fn an_in_process_client_can_take_the_pty_end() {
    let device = Device::new(
        Protocol::V1,
        Addresses::MX28_V1,
        IdealServos::new(&[7], 707),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut bus = EmulatedBus::spawn(device).unwrap_or_else(|e| panic!("{e}"));
    let port = bus.take_port().unwrap_or_else(|| panic!("a port"));
    let mut c = BusClient::with_port(port, &BusConfig::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(c.read_state(7).map(|s| s.position), Ok(707));
    bus.stop();
    assert!(!bus.is_running());
}

#[test]
fn a_second_port_reaches_the_same_servos() {
    let (mut bus, mut first) = rig(Protocol::V1, 0);
    let path = bus.add_port().unwrap_or_else(|e| panic!("{e}"));
    assert_ne!(path, bus.path());
    assert_eq!(bus.port_path(1), Some(path.as_str()));
    assert_eq!(bus.port_path(2), None);
    let cfg = BusConfig {
        port: path,
        addresses: addresses(Protocol::V1),
        reply_timeout_ms: 30,
        ..BusConfig::default()
    };
    let mut second = BusClient::open(&cfg).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(second.write_goal(2, 1500), Ok(()));
    assert_eq!(first.read_state(2).map(|s| s.position), Ok(1500));
    assert_eq!(first.sync_write_goals(&[1, 2], &[1000, 3000]), Ok(()));
    // A SYNC_WRITE has no reply: a read on its own port orders the other port after it (the
    // ports' packets have no order but the hosts' own).
    assert_eq!(first.read_state(1).map(|s| s.position), Ok(1000));
    let both = second
        .read_states(&[1, 2])
        .map(|s| [s[0].position, s[1].position]);
    assert_eq!(both, Ok([1000, 3000]));
    assert!(bus.is_running());
    bus.stop();
    assert!(!bus.is_running());
}
