//! The control loop's targets, checked against one run's rows: each met or not, and by how much.
//! Nothing here is timed; it reads the report (a quick run's verdicts mean little).

use std::fmt::Write as _;

use crate::measure::Summary;
use crate::path::{DEPTH_FRAME_BYTES, Group, SMALL_BYTES, Transport, WaitMode};
use crate::report::{Report, micros};
use crate::throughput::{Through, Work};

/// One target's check.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// The target, as the issue states it (for this row's mode or statistic).
    pub target: String,
    /// What was measured, in words and numbers.
    pub measured: String,
    /// Met, not met, or not measured in this run (`None`).
    pub met: Option<bool>,
}

/// The summary of the row of `group`, `t`, `mode` and `size`, if the run has it.
pub(crate) fn find(
    r: &Report,
    group: Group,
    t: Transport,
    mode: WaitMode,
    size: usize,
) -> Option<Summary> {
    r.rows
        .iter()
        .find(|row| {
            row.spec.group == group
                && row.spec.transport == t
                && row.spec.size == size
                && (t == Transport::InProcess || row.spec.mode == mode)
        })
        .map(|row| row.summary)
}

fn ratio(a: u64, b: u64) -> f64 {
    a as f64 / (b.max(1)) as f64
}

/// The S1 step's modes, in table order.
fn modes(report: &Report) -> Vec<WaitMode> {
    let mut m: Vec<WaitMode> = report
        .rows
        .iter()
        .filter(|r| r.spec.transport == Transport::TemperS1)
        .map(|r| r.spec.mode)
        .collect();
    m.dedup();
    m
}

fn missing(target: String) -> Check {
    Check {
        target,
        measured: "not measured in this run".into(),
        met: None,
    }
}

/// Checks every target the report has the rows for.
pub fn check(report: &Report) -> Vec<Check> {
    let mut out = Vec::new();
    let s1_size = size_of::<temper_protocol::gripper::GripperCommand>();
    // 1. The S1 step within 1.5× of the floor, per mode, at p50 and p99.
    for mode in modes(report) {
        let target = format!("S1 step ≤ 1.5× the iceoryx2 floor ({})", mode.label());
        let s1 = find(report, Group::TemperHop, Transport::TemperS1, mode, s1_size);
        let floor = find(report, Group::Floor, Transport::Iceoryx2, mode, SMALL_BYTES);
        let (Some(s1), Some(floor)) = (s1, floor) else {
            out.push(missing(target));
            continue;
        };
        let (r50, r99) = (ratio(s1.p50, floor.p50), ratio(s1.p99, floor.p99));
        out.push(Check {
            target,
            measured: format!(
                "p50 {} vs {} µs ({r50:.1}×), p99 {} vs {} µs ({r99:.1}×)",
                micros(s1.p50),
                micros(floor.p50),
                micros(s1.p99),
                micros(floor.p99)
            ),
            met: Some(r50 <= 1.5 && r99 <= 1.5),
        });
    }
    // 2. Spin-then-block beats the (blocking) socket baselines at p50 and p99.
    let spin = modes(report)
        .into_iter()
        .find(|m| matches!(m, WaitMode::SpinThenBlock(_)));
    for t in [Transport::Udp, Transport::UnixSocket] {
        let target = format!("S1 step, spin-then-block, beats {} (blocking)", t.name());
        let s1 = spin.and_then(|m| find(report, Group::TemperHop, Transport::TemperS1, m, s1_size));
        let base = find(report, Group::Baseline, t, WaitMode::Blocking, SMALL_BYTES);
        let (Some(s1), Some(base)) = (s1, base) else {
            out.push(missing(target));
            continue;
        };
        out.push(Check {
            target,
            measured: format!(
                "p50 {} vs {} µs ({:.1}×), p99 {} vs {} µs ({:.1}×)",
                micros(s1.p50),
                micros(base.p50),
                ratio(s1.p50, base.p50),
                micros(s1.p99),
                micros(base.p99),
                ratio(s1.p99, base.p99)
            ),
            met: Some(s1.p50 < base.p50 && s1.p99 < base.p99),
        });
    }
    // 3. The depth-frame hand-off against a 64 B message and against the socket copy; in
    // the blocking mode the comparisons are drawn, and polled too, to show the wake-up's part.
    let large = |t, mode, size| find(report, Group::LargePayload, t, mode, size);
    let (b, p) = (WaitMode::Blocking, WaitMode::BusyPoll);
    let copy = large(Transport::UnixSocket, b, DEPTH_FRAME_BYTES);
    let pairs = [
        (b, "blocking", large(Transport::Iceoryx2, b, SMALL_BYTES)),
        (
            p,
            "busy-poll",
            large(Transport::Iceoryx2Handoff, p, SMALL_BYTES),
        ),
    ];
    for (mode, how, small) in pairs {
        let handoff = large(Transport::Iceoryx2Handoff, mode, DEPTH_FRAME_BYTES);
        let target = format!("3.7 MB hand-off ≤ 2× a 64 B message (iceoryx2, {how})");
        match (handoff, small) {
            (Some(h), Some(s)) => {
                let (r50, r99) = (ratio(h.p50, s.p50), ratio(h.p99, s.p99));
                out.push(Check {
                    target,
                    measured: format!(
                        "p50 {} vs {} µs ({r50:.2}×), p99 {} vs {} µs ({r99:.2}×)",
                        micros(h.p50),
                        micros(s.p50),
                        micros(h.p99),
                        micros(s.p99)
                    ),
                    met: Some(r50 <= 2.0 && r99 <= 2.0),
                });
            }
            _ => out.push(missing(target)),
        }
        let target =
            format!("3.7 MB hand-off ({how}) ≥ 50× cheaper than the Unix-socket copy (blocking)");
        match (handoff, copy) {
            (Some(h), Some(c)) => {
                let (r50, r99) = (ratio(c.p50, h.p50), ratio(c.p99, h.p99));
                out.push(Check {
                    target,
                    measured: format!(
                        "p50 {} vs {} µs ({r50:.0}× cheaper), p99 {} vs {} µs ({r99:.0}×)",
                        micros(h.p50),
                        micros(c.p50),
                        micros(h.p99),
                        micros(c.p99)
                    ),
                    met: Some(r50 >= 50.0 && r99 >= 50.0),
                });
            }
            _ => out.push(missing(target)),
        }
    }
    // 4. S1 epochs through the processes ≥ 50 % of one process.
    let rate = |work, through| {
        report
            .throughput
            .iter()
            .find(|t| t.spec.work == work && t.spec.through == through)
            .map(|t| t.per_second())
    };
    let one = rate(Work::S1Epochs, Through::OneProcess);
    for t in report
        .throughput
        .iter()
        .filter(|t| t.spec.work == Work::S1Epochs)
    {
        let Through::Processes(mode) = t.spec.through else {
            continue;
        };
        let target = format!(
            "S1 epochs/s through processes ≥ 50 % of one process ({})",
            mode.label()
        );
        match one {
            Some(one) => {
                let share = t.per_second() / one;
                out.push(Check {
                    target,
                    measured: format!(
                        "{:.0} vs {:.0} epochs/s ({:.2} %)",
                        t.per_second(),
                        one,
                        share * 100.0
                    ),
                    met: Some(share >= 0.5),
                });
            }
            None => out.push(missing(target)),
        }
    }
    out
}

/// The checks as a markdown section.
pub fn markdown(report: &Report) -> String {
    let mut md = String::from("## Control-loop targets\n\n");
    if report.quick {
        md.push_str("A quick run: these verdicts come from a handful of samples.\n\n");
    }
    md.push_str("| target | measured | verdict |\n|---|---|---|\n");
    for c in check(report) {
        let verdict = match c.met {
            Some(true) => "met",
            Some(false) => "**not met**",
            None => "-",
        };
        let _ = writeln!(md, "| {} | {} | {verdict} |", c.target, c.measured);
    }
    md.push('\n');
    md
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::machine::Machine;
    use crate::path::PathSpec;
    use crate::report::Row;
    use std::time::Duration;

    /// A blocking row of `group` and `transport` with the given percentiles (ns).
    pub(crate) fn row(group: Group, transport: Transport, size: usize, p50: u64, p99: u64) -> Row {
        Row {
            spec: PathSpec {
                group,
                transport,
                mode: WaitMode::Blocking,
                size,
                samples: 10,
            },
            summary: Summary {
                samples: 10,
                p50,
                p90: p99,
                p99,
                p999: p99,
                max: p99,
            },
        }
    }

    /// A report of `rows` on a 2-core machine.
    pub(crate) fn report(rows: Vec<Row>) -> Report {
        Report {
            machine: Machine {
                cpu: "cpu".into(),
                cores: 2,
                usable_cores: 2,
                kernel: "6".into(),
                load: String::new(),
                pinned: None,
            },
            date: String::new(),
            quick: false,
            warmup: 0,
            rows,
            throughput: Vec::new(),
            wall: Duration::ZERO,
        }
    }

    #[test]
    fn a_target_is_met_only_within_its_bound_at_p50_and_p99() {
        let s1 = size_of::<temper_protocol::gripper::GripperCommand>();
        let r = report(vec![
            row(
                Group::Floor,
                Transport::Iceoryx2,
                SMALL_BYTES,
                10_000,
                20_000,
            ),
            row(Group::TemperHop, Transport::TemperS1, s1, 14_000, 40_000),
            row(
                Group::LargePayload,
                Transport::Iceoryx2,
                SMALL_BYTES,
                20_000,
                25_000,
            ),
            row(
                Group::LargePayload,
                Transport::Iceoryx2Handoff,
                DEPTH_FRAME_BYTES,
                30_000,
                45_000,
            ),
        ]);
        let checks = check(&r);
        let floor = &checks[0];
        assert!(floor.target.contains("blocking"));
        // p50 1.4× is within, p99 2.0× is not: not met.
        assert_eq!(floor.met, Some(false), "{}", floor.measured);
        assert!(floor.measured.contains("(2.0×)"), "{}", floor.measured);
        let handoff = checks
            .iter()
            .find(|c| c.target == "3.7 MB hand-off ≤ 2× a 64 B message (iceoryx2, blocking)")
            .unwrap();
        assert_eq!(handoff.met, Some(true), "{}", handoff.measured);
        // No socket copy was measured: that check says so instead of guessing.
        let copy = checks
            .iter()
            .find(|c| c.target.starts_with("3.7 MB hand-off (blocking) ≥ 50×"))
            .unwrap();
        assert_eq!(copy.met, None);
        assert!(markdown(&r).contains("| **not met** |"));
    }
}
