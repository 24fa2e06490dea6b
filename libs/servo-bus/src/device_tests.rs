use super::*;
use crate::decoder::Decoder;
use crate::faults::{ERR_OVERLOAD, Injection};
use crate::packet::encode;
use crate::protocol::{PING, READ, SYNC_WRITE, WRITE};

fn device(p: Protocol) -> Device<IdealServos> {
    let addr = match p {
        Protocol::V1 => Addresses::MX28_V1.with_clock(),
        Protocol::V2 => Addresses::X_SERIES_V2.with_clock(),
    };
    match Device::new(p, addr, IdealServos::new(&[1, 2], 2048)) {
        Ok(d) => d,
        Err(e) => panic!("{e}"),
    }
}

/// Sends one instruction; returns the status packets, decoded.
fn ask(d: &mut Device<IdealServos>, id: u8, code: u8, params: &[u8]) -> Vec<crate::Status> {
    let p = d.protocol();
    let Ok(bytes) = encode(p, id, code, params) else {
        panic!("encodes");
    };
    let mut dec = Decoder::new(p);
    dec.push(&bytes);
    let Some(Ok(frame)) = dec.next_frame() else {
        panic!("frames");
    };
    let mut out = Decoder::new(p);
    for r in d.handle(&frame) {
        out.push(&r);
    }
    std::iter::from_fn(|| out.next_frame())
        .map(|f| {
            let frame = f.expect("the device answers with whole frames");
            frame
                .status()
                .expect("the device answers with status packets")
        })
        .collect()
}

#[test]
fn ping_read_write_sync_write_v1() {
    let mut d = device(Protocol::V1);
    let s = ask(&mut d, 1, PING, &[]);
    assert_eq!((s.len(), s[0].id, s[0].error), (1, 1, 0));
    assert!(
        ask(&mut d, 9, PING, &[]).is_empty(),
        "nobody answers for id 9"
    );
    assert_eq!(ask(&mut d, 1, READ, &[36, 2])[0].params, vec![0x00, 0x08]);
    assert_eq!(d.torque(1), Some(false));
    assert_eq!(ask(&mut d, 1, WRITE, &[30, 0xD0, 0x07])[0].error, 0);
    assert_eq!(d.torque(1), Some(true), "a goal switches the torque on");
    assert_eq!(ask(&mut d, 1, READ, &[36, 2])[0].params, vec![0xD0, 0x07]);
    // Sync-write: no reply, both move.
    let sw = [30, 2, 1, 0x20, 0x03, 2, 0x8A, 0x02];
    assert!(ask(&mut d, BROADCAST_ID, SYNC_WRITE, &sw).is_empty());
    assert_eq!(ask(&mut d, 2, READ, &[36, 2])[0].params, vec![0x8A, 0x02]);
    assert_eq!(ask(&mut d, 1, READ, &[36, 2])[0].params, vec![0x20, 0x03]);
    // The clock register: two moves of the ideal servos, 1 ms each.
    let clock = ask(&mut d, 1, READ, &[248, 8]);
    assert_eq!(le_value(&clock[0].params), 2_000_000);
    // A goal beyond 4095 is refused with the range bit and does not move.
    assert_eq!(ask(&mut d, 1, WRITE, &[30, 0x00, 0x10])[0].error, ERR_RANGE);
    assert_eq!(ask(&mut d, 1, READ, &[36, 2])[0].params, vec![0x20, 0x03]);
    assert_eq!(ask(&mut d, 1, READ, &[250, 8])[0].error, ERR_RANGE);
    assert_eq!(ask(&mut d, 1, 0x44, &[])[0].error, ERR_INSTRUCTION);
    assert_eq!(d.heard().goal_writes, 3);
}

#[test]
fn v2_addresses_are_16_bit_and_alerts_name_the_condition() {
    let mut d = device(Protocol::V2);
    let s = ask(&mut d, 2, PING, &[]);
    assert_eq!(s[0].params, vec![29, 0, 1]);
    let goal = 3000u32.to_le_bytes();
    let mut w = vec![116, 0];
    w.extend(goal);
    assert_eq!(ask(&mut d, 2, WRITE, &w)[0].error, 0);
    assert_eq!(
        ask(&mut d, 2, READ, &[132, 0, 4, 0])[0].params,
        goal.to_vec()
    );
    d.faults_mut()
        .inject(Injection::times(2, FaultKind::ErrorBits(ERR_OVERLOAD), 1));
    assert_eq!(ask(&mut d, 2, PING, &[])[0].error, ALERT_V2);
    assert_eq!(
        ask(&mut d, 2, READ, &[70, 0, 1, 0])[0].params,
        vec![ERR_OVERLOAD]
    );
    // The 2.0 sync read: each servo answers in turn.
    let s = ask(&mut d, BROADCAST_ID, 0x82, &[132, 0, 4, 0, 1, 2]);
    assert_eq!(s.iter().map(|s| s.id).collect::<Vec<_>>(), vec![1, 2]);
}

#[test]
fn faults_corrupt_drop_flag_and_stick() {
    let mut d = device(Protocol::V1);
    d.faults_mut()
        .inject(Injection::times(1, FaultKind::CorruptChecksum, 1));
    let Ok(bytes) = encode(Protocol::V1, 1, PING, &[]) else {
        panic!("encodes");
    };
    let mut dec = Decoder::new(Protocol::V1);
    dec.push(&bytes);
    let Some(Ok(frame)) = dec.next_frame() else {
        panic!("frames");
    };
    let mut out = Decoder::new(Protocol::V1);
    for r in d.handle(&frame) {
        out.push(&r);
    }
    assert!(matches!(out.next_frame(), Some(Err(_))));
    assert_eq!(ask(&mut d, 1, PING, &[]).len(), 1, "lapsed after one reply");

    d.faults_mut()
        .inject(Injection::on(1, FaultKind::DropReply));
    assert!(ask(&mut d, 1, PING, &[]).is_empty());
    d.faults_mut().clear();

    d.faults_mut()
        .inject(Injection::on(1, FaultKind::ErrorBits(ERR_OVERLOAD)));
    assert_eq!(ask(&mut d, 1, PING, &[])[0].error, ERR_OVERLOAD);
    d.faults_mut().clear();

    d.faults_mut().inject(Injection::on(2, FaultKind::Stuck));
    let sw = [30, 2, 1, 0x20, 0x03, 2, 0x8A, 0x02];
    ask(&mut d, BROADCAST_ID, SYNC_WRITE, &sw);
    assert_eq!(ask(&mut d, 1, READ, &[36, 2])[0].params, vec![0x20, 0x03]);
    assert_eq!(ask(&mut d, 2, READ, &[36, 2])[0].params, vec![0x00, 0x08]);
}
