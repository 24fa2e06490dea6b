//! Where the S1 step's time goes, from the run's own rows: the wake-up cost (the iceoryx2
//! floor blocking against busy-poll), iceoryx2's share of it (against the Unix socket's
//! blocking round trip), the step against those, and temper's own work (the same epoch in one
//! process).

use std::fmt::Write as _;

use crate::path::{Group, SMALL_BYTES, Transport, WaitMode};
use crate::report::Report;
use crate::targets::find;
use crate::throughput::{Through, Work};

fn us(ns: f64) -> String {
    format!("{:.1} µs", ns / 1000.0)
}

/// The section, or nothing when the run lacks the floor or the S1 step.
pub fn markdown(r: &Report) -> String {
    let floor = |mode| find(r, Group::Floor, Transport::Iceoryx2, mode, SMALL_BYTES);
    let (Some(busy), Some(block)) = (floor(WaitMode::BusyPoll), floor(WaitMode::Blocking)) else {
        return String::new();
    };
    let s1 = size_of::<temper_protocol::gripper::GripperCommand>();
    let step = |mode| find(r, Group::TemperHop, Transport::TemperS1, mode, s1);
    let (Some(step_busy), Some(step_block)) = (step(WaitMode::BusyPoll), step(WaitMode::Blocking))
    else {
        return String::new();
    };
    // One wake-up of a blocked process: half the difference of the blocking and busy floors.
    let wake = (block.p50 as f64 - busy.p50 as f64) / 2.0;
    let mut md = String::from("## Where the time goes\n\n");
    let _ = write!(
        md,
        "- **A wake-up costs {}** here: half the iceoryx2 floor's blocking round trip ({}) \
         less its busy-poll one ({}), per direction.",
        us(wake),
        us(block.p50 as f64),
        us(busy.p50 as f64)
    );
    if let Some(uds) = find(
        r,
        Group::Baseline,
        Transport::UnixSocket,
        WaitMode::Blocking,
        64,
    ) {
        let _ = write!(
            md,
            " A Unix socket's blocking round trip wakes its peer the same way in {}: \
             iceoryx2's event (a Unix-datagram `sendto` per notify, `epoll_wait` and a \
             `recvfrom` to drain) adds {} to the round trip; the rest is the kernel and the \
             hypervisor waking a sleeping vCPU.",
            us(uds.p50 as f64),
            us(block.p50 as f64 - uds.p50 as f64)
        );
    }
    md.push('\n');
    let _ = writeln!(
        md,
        "- **The S1 step is four hops through three processes** on {} usable cores: two \
         processes can spin, the third (the simulator, standing in for the servos) blocks, so \
         each step pays one wake-up even when the learner and the driver busy-poll: {} \
         busy-poll against one wake-up's {} ({:.1}×). The floor pays none.",
        r.machine.usable_cores,
        us(step_busy.p50 as f64),
        us(wake),
        step_busy.p50 as f64 / wake.max(1.0)
    );
    let _ = writeln!(
        md,
        "- **Blocking, every hop is a wake-up**: four, against the floor's two, {} against {} \
         ({:.2}×).",
        us(step_block.p50 as f64),
        us(block.p50 as f64),
        step_block.p50 as f64 / (block.p50 as f64).max(1.0)
    );
    let one = r
        .throughput
        .iter()
        .find(|t| t.spec.work == Work::S1Epochs && t.spec.through == Through::OneProcess);
    if let Some(one) = one {
        let _ = writeln!(
            md,
            "- **temper's own work is small**: the same epoch in one process (decode, plan, the \
             simulated bus, the status) takes {:.0} ns, so process throughput is bounded by the \
             hops, not by the work.",
            1e9 / one.per_second().max(1e-9)
        );
    }
    md.push('\n');
    md
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::targets::tests::{report, row};

    #[test]
    fn the_wake_up_and_the_steps_come_from_the_rows() {
        let s1 = size_of::<temper_protocol::gripper::GripperCommand>();
        let mut busy = row(Group::Floor, Transport::Iceoryx2, SMALL_BYTES, 1_000, 2_000);
        busy.spec.mode = WaitMode::BusyPoll;
        let mut step_busy = row(Group::TemperHop, Transport::TemperS1, s1, 22_000, 30_000);
        step_busy.spec.mode = WaitMode::BusyPoll;
        let r = report(vec![
            busy,
            row(
                Group::Floor,
                Transport::Iceoryx2,
                SMALL_BYTES,
                51_000,
                80_000,
            ),
            row(Group::Baseline, Transport::UnixSocket, 64, 42_000, 60_000),
            step_busy,
            row(Group::TemperHop, Transport::TemperS1, s1, 78_000, 99_000),
        ]);
        let md = markdown(&r);
        assert!(md.contains("A wake-up costs 25.0 µs"), "{md}");
        assert!(md.contains("adds 9.0 µs"), "{md}");
        assert!(
            md.contains("22.0 µs busy-poll against one wake-up's 25.0 µs (0.9×)"),
            "{md}"
        );
        assert!(md.contains("78.0 µs against 51.0 µs (1.53×)"), "{md}");
        // Without the floor there is nothing to explain the step by.
        assert_eq!(markdown(&report(Vec::new())), "");
    }
}
