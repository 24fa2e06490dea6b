//! The EGM loop's timing (`cargo bench --bench egm [-- --quick]`): the arm driver's EGM backend
//! streaming motions to the emulated IRB 140 controller, paced at its 4 ms cycle in wall time
//! as a real controller paces it, over UDP on loopback.
//!
//! 1. **Setpoint period**: the time between consecutive setpoints arriving at the controller,
//!    against the 4 ms target (p50/p99/p99.9/max, and the jitter |period − 4 ms|).
//! 2. **Feedback → setpoint**: from the controller sending a cycle's feedback to the setpoint
//!    that answers it arriving (both UDP hops and the driver's work), against the baseline of
//!    the same run: a bare UDP echo on loopback, paced at the same cycle.
//!
//! The motions: axis 1 swinging ±20° and the wrist following, back and forth, so the stream
//! spends most of its time moving. Results go to stdout and `target/bench/egm.md`.

use std::error::Error;
use std::fmt::Write as _;
use std::net::UdpSocket;
use std::path::Path;
use std::time::{Duration, Instant};

use temper_arm_driver::{EgmArm, EgmArmConfig};
use temper_bench::Summary;
use temper_bench::measure::histogram;
use temper_egm::{ControllerConfig, EmulatedController, EmulatorLink, StreamConfig};

mod common;

type Res<T> = Result<T, Box<dyn Error>>;

const CYCLE: Duration = Duration::from_millis(4);

fn quick() -> bool {
    std::env::args().any(|a| a == "--quick")
        || std::env::var("TEMPER_BENCH_QUICK").is_ok_and(|v| v == "1")
}

fn summary(samples: &[u64]) -> Res<Summary> {
    let mut h = histogram()?;
    for &s in samples {
        h.record(s.max(1))?;
    }
    Ok(Summary::of(&h, samples.iter().copied().max().unwrap_or(0)))
}

fn row(md: &mut String, what: &str, s: &Summary, extra: &str) {
    let us = |ns: u64| format!("{:.1}", ns as f64 / 1e3);
    let _ = writeln!(
        md,
        "| {what} | {} | {} | {} | {} | {} | {extra} |",
        s.samples,
        us(s.p50),
        us(s.p99),
        us(s.p999),
        us(s.max)
    );
}

/// The baseline: a datagram to a bare UDP echo peer every cycle; its round trips, ns.
fn udp_echo(cycles: usize) -> Res<Vec<u64>> {
    let echo = UdpSocket::bind("127.0.0.1:0")?;
    let addr = echo.local_addr()?;
    echo.set_read_timeout(Some(Duration::from_millis(200)))?;
    let peer = std::thread::spawn(move || {
        let mut buf = [0u8; 256];
        while let Ok((n, from)) = echo.recv_from(&mut buf) {
            if echo.send_to(&buf[..n], from).is_err() {
                break;
            }
        }
    });
    let me = UdpSocket::bind("127.0.0.1:0")?;
    me.set_read_timeout(Some(CYCLE))?;
    let payload = [7u8; 200];
    let mut buf = [0u8; 256];
    let mut out = Vec::with_capacity(cycles);
    let mut next = Instant::now();
    for _ in 0..cycles {
        let sent = Instant::now();
        me.send_to(&payload, addr)?;
        if me.recv_from(&mut buf).is_ok() {
            out.push(sent.elapsed().as_nanos() as u64);
        }
        next += CYCLE;
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
    drop(me);
    let _ = peer.join();
    Ok(out)
}

/// The EGM stream for `seconds`: setpoint periods and feedback → setpoint times, ns.
fn egm(seconds: f64) -> Res<(Vec<u64>, Vec<u64>, u32)> {
    let sensor = UdpSocket::bind("127.0.0.1:0")?.local_addr()?;
    let controller = EmulatedController::spawn(
        ControllerConfig::default(),
        EmulatorLink {
            bind: "127.0.0.1:0".parse()?,
            sensor,
            lockstep: false,
            timing: true,
        },
        |_| {},
    )?;
    let cfg = EgmArmConfig {
        bind: sensor.to_string(),
        controller: "127.0.0.1".into(),
        stream: StreamConfig::default(),
    };
    let mut arm = EgmArm::open(
        &cfg,
        [0.0, 0.0, 0.15],
        Duration::from_secs(20),
        Box::new(|| false),
    )?;
    let first = arm
        .wait_for_feedback(Duration::from_secs(5))
        .ok_or("no feedback from the emulated controller")?;
    controller.take_timings();
    let start = Instant::now();
    let mut swing = 1.0;
    while start.elapsed().as_secs_f64() < seconds {
        let mut goal = first.joints_deg;
        goal[0] += 20.0 * swing;
        goal[4] -= 10.0 * swing;
        arm.move_joints(goal)?;
        swing = -swing;
    }
    let timings = controller.take_timings();
    let motions = controller.counts().motions;
    let periods = timings
        .windows(2)
        .map(|w| w[1].at_ns - w[0].at_ns)
        .collect();
    let answers = timings.iter().filter_map(|t| t.answer_ns).collect();
    Ok((periods, answers, motions))
}

fn main() -> Res<()> {
    let machine = common::machine();
    let seconds = if quick() { 4.0 } else { 30.0 };
    let cycles = (seconds / CYCLE.as_secs_f64()) as usize;
    let echo = summary(&udp_echo(cycles)?)?;
    let (periods, answers, motions) = egm(seconds)?;
    let period = summary(&periods)?;
    let target = CYCLE.as_nanos() as i64;
    let jitter: Vec<u64> = periods
        .iter()
        .map(|&p| (p as i64 - target).unsigned_abs())
        .collect();
    let jitter = summary(&jitter)?;
    let answer = summary(&answers)?;
    let mut md = String::new();
    let _ = writeln!(md, "## EGM loop\n\nMachine: {machine}\n");
    let _ = writeln!(
        md,
        "The arm driver's EGM backend streaming {motions} motions over {seconds:.0} s to the \
         emulated IRB 140 controller, paced at its 4 ms cycle, UDP on loopback.\n"
    );
    let _ = writeln!(
        md,
        "| measure (µs) | samples | p50 | p99 | p99.9 | max | against |\n|---|---:|---:|---:|---:|---:|---|"
    );
    row(&mut md, "setpoint period", &period, "target 4000");
    row(&mut md, "jitter \\|period − 4 ms\\|", &jitter, "");
    row(
        &mut md,
        "feedback → setpoint",
        &answer,
        &format!(
            "UDP echo p50 ×{:.2}, p99 ×{:.2}",
            answer.p50 as f64 / echo.p50.max(1) as f64,
            answer.p99 as f64 / echo.p99.max(1) as f64
        ),
    );
    row(
        &mut md,
        "baseline: UDP echo",
        &echo,
        "same run, same pacing",
    );
    print!("\n{md}");
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&out)?;
    std::fs::write(out.join("egm.md"), &md)?;
    Ok(())
}
