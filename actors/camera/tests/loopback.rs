//! The smart-camera link on real loopback UDP sockets (127.0.0.1 only): a garbage flood while
//! an on-request camera answers.

use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use temper_camera::{NoAnswer, SmartCameraLink, UdpConfig};
use temper_protocol::Seconds;
use temper_protocol::smart_camera::{self, Reading, TRIGGER};

const GARBAGE: [&[u8]; 5] = [
    b"hello",
    b"1,2\n",
    b"1,x,3\n",
    &[0xff, 0xfe, 0x00],
    b"1,2,NaN\n",
];

const COIN: Reading = Reading::Coin {
    x_mm: 12.5,
    y_mm: -3.0,
    diameter_mm: 28.4,
};

fn wait_until(what: &str, mut ok: impl FnMut() -> bool) {
    let t = Instant::now();
    while !ok() {
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// A fake on-request smart camera: answers the first `answers` triggers with [`COIN`], then
/// goes quiet. Each answer is repeated a few times, because UDP may drop a datagram when the
/// flood fills the socket buffer; the link takes the first that arrives.
fn fake_camera(answers: usize) -> (SocketAddr, std::thread::JoinHandle<usize>) {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = sock.local_addr().unwrap();
    let t = std::thread::spawn(move || {
        let mut buf = [0u8; 64];
        let mut triggers = 0;
        while triggers < answers {
            let (n, from) = sock.recv_from(&mut buf).unwrap();
            if &buf[..n] == TRIGGER {
                triggers += 1;
                for _ in 0..5 {
                    sock.send_to(smart_camera::format(&COIN).as_bytes(), from)
                        .unwrap();
                    std::thread::sleep(Duration::from_millis(5));
                }
            }
        }
        triggers
    });
    (addr, t)
}

#[test]
fn a_garbage_flood_neither_crashes_nor_starves_a_valid_answer() {
    let (camera, camera_thread) = fake_camera(1);
    let settings = UdpConfig {
        trigger: Some(camera.to_string()),
        answer_timeout_s: Seconds::lit(1.0),
        ..UdpConfig::default()
    }
    .validate()
    .unwrap();
    let link = SmartCameraLink::open(&settings).unwrap();
    let target = link.local_addr();
    assert_eq!(target.ip().to_string(), "127.0.0.1");
    assert_ne!(target.port(), 0);

    // Exactly 100 bad datagrams, paced to fit the socket buffer, are counted exactly.
    let flooder = UdpSocket::bind("127.0.0.1:0").unwrap();
    for i in 0..100 {
        flooder.send_to(GARBAGE[i % GARBAGE.len()], target).unwrap();
        if i % 20 == 19 {
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    wait_until("100 malformed datagrams", || link.malformed() == 100);

    // Now an unpaced-ish flood runs while the camera is triggered.
    let stop = Arc::new(AtomicBool::new(false));
    let sent = Arc::new(AtomicU64::new(0));
    let flood = {
        let (stop, sent) = (Arc::clone(&stop), Arc::clone(&sent));
        std::thread::spawn(move || {
            let mut i = 0usize;
            while !stop.load(Ordering::Relaxed) {
                for _ in 0..64 {
                    if flooder.send_to(GARBAGE[i % GARBAGE.len()], target).is_ok() {
                        sent.fetch_add(1, Ordering::Relaxed);
                    }
                    i += 1;
                }
                std::thread::sleep(Duration::from_micros(500));
            }
        })
    };
    wait_until("the flood to reach the link", || link.malformed() > 1000);
    let t = Instant::now();
    let answer = link.read(|| true);
    let took = t.elapsed();
    assert_eq!(answer, Ok(COIN), "after {took:?}");
    assert!(took < Duration::from_secs(1), "{took:?}");
    assert_eq!(camera_thread.join().unwrap(), 1);
    // Let the repeats still queued behind the flood drain, so they cannot answer the next read.
    std::thread::sleep(Duration::from_millis(100));

    // The camera is quiet now: the next read times out with a reason, the flood still running.
    let answer = link.read(|| true);
    assert_eq!(
        answer,
        Err(NoAnswer::TriggerTimeout {
            waited: Duration::from_secs(1),
            trigger: camera
        })
    );
    stop.store(true, Ordering::Relaxed);
    flood.join().unwrap();

    // Every garbage datagram that arrived was counted, none crashed the link, and only what the
    // kernel may have dropped under the flood is missing.
    let sent = 100 + sent.load(Ordering::Relaxed);
    std::thread::sleep(Duration::from_millis(200));
    let counted = link.malformed();
    assert!(counted > 1000 && counted <= sent, "{counted} of {sent}");
}
