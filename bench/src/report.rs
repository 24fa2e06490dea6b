//! The run's results as a CSV (one row per path, ns) and a markdown table (µs), each with the
//! machine and the date.

use std::fmt::Write as _;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use crate::machine::Machine;
use crate::measure::{STAT_NAMES, Summary};
use crate::path::{Group, PathSpec};
use crate::throughput::Throughput;

/// One measured path and its distribution.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Row {
    /// What was measured.
    pub spec: PathSpec,
    /// The round-trip distribution.
    pub summary: Summary,
}

/// Everything one run measured.
#[derive(Debug, Clone)]
pub struct Report {
    /// The machine and placement.
    pub machine: Machine,
    /// When the run started, `YYYY-MM-DD HH:MM UTC`.
    pub date: String,
    /// A `--quick` smoke run (too few samples for a tail).
    pub quick: bool,
    /// Untimed round trips before each path's samples.
    pub warmup: usize,
    /// One row per path (per stage, for an S0 trial), in measuring order.
    pub rows: Vec<Row>,
    /// The throughput measurements, in measuring order.
    pub throughput: Vec<Throughput>,
    /// Wall time of the whole run.
    pub wall: Duration,
}

/// The throughput CSV's header line.
pub const THROUGHPUT_CSV_HEADER: &str =
    "work,through,count,wall_s,per_second,date,cpu,cores,kernel,pinned";

/// The CSV's header line.
pub const CSV_HEADER: &str = "group,path,transport,mode,spin_us,payload_bytes,samples,\
p50_ns,p90_ns,p99_ns,p99_9_ns,max_ns,date,cpu,cores,kernel,pinned";

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// µs with three significant digits where that needs decimals: `1.84`, `24.6`, `1054`.
pub fn micros(ns: u64) -> String {
    let us = ns as f64 / 1000.0;
    if us < 10.0 {
        format!("{us:.2}")
    } else if us < 100.0 {
        format!("{us:.1}")
    } else {
        format!("{us:.0}")
    }
}

impl Report {
    /// The columns every CSV line ends with: date, cpu, cores, kernel, pinned.
    fn machine_columns(&self) -> String {
        let m = &self.machine;
        let pinned = m
            .pinned
            .map_or("no".to_string(), |(a, b)| format!("{a}+{b}"));
        format!(
            "{},{},{},{},{pinned}",
            quote(&self.date),
            quote(&m.cpu),
            m.cores,
            quote(&m.kernel)
        )
    }

    /// One line per path after [`CSV_HEADER`], latencies in ns.
    pub fn csv(&self) -> String {
        let machine = self.machine_columns();
        let mut out = format!("{CSV_HEADER}\n");
        for r in &self.rows {
            let s = &r.summary;
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{},{},{},{machine}",
                quote(r.spec.group.name()),
                quote(&r.spec.name()),
                quote(r.spec.transport.name()),
                quote(&r.spec.mode_label()),
                r.spec.mode.spin_us(),
                r.spec.size,
                s.samples,
                s.p50,
                s.p90,
                s.p99,
                s.p999,
                s.max,
            );
        }
        out
    }

    /// One line per throughput measurement after [`THROUGHPUT_CSV_HEADER`].
    pub fn throughput_csv(&self) -> String {
        let machine = self.machine_columns();
        let mut out = format!("{THROUGHPUT_CSV_HEADER}\n");
        for t in &self.throughput {
            let _ = writeln!(
                out,
                "{},{},{},{:.6},{:.1},{machine}",
                quote(t.spec.work.name()),
                quote(&t.spec.through.label()),
                t.spec.count,
                t.wall.as_secs_f64(),
                t.per_second(),
            );
        }
        out
    }

    fn throughput_markdown(&self, md: &mut String) {
        if self.throughput.is_empty() {
            return;
        }
        md.push_str(
            "## Throughput\n\nBack to back, the clock over the whole loop (an S1 episode's \
             `Open` resets and the learner's work between requests included). S1 in one \
             process: the gripper driver's `GripperService` over the simulator's world \
             (`serve_gripper_bus` on a `World`) as plain calls, the same bus messages, no \
             transport. S0 in one process is not built yet.\n\n\
             | work | through | count | wall s | per second |\n|---|---|---:|---:|---:|\n",
        );
        for t in &self.throughput {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.3} | {:.1} |",
                t.spec.work.name(),
                t.spec.through.label(),
                t.spec.count,
                t.wall.as_secs_f64(),
                t.per_second()
            );
        }
        md.push('\n');
    }

    /// The markdown report: machine, method, one table per group (µs), throughput, and the
    /// issue's targets checked.
    pub fn markdown(&self) -> String {
        let mut md = String::from("# Control-loop latency\n\n");
        let _ = writeln!(md, "Run {}: {}.\n", self.date, self.machine);
        if self.quick {
            md.push_str("**Quick run** (`--quick`): a smoke check with too few samples for a tail; not for comparison.\n\n");
        }
        let _ = writeln!(
            md,
            "Every figure is a round trip between two processes (one, for the in-process call): \
             the request's payload is written by the sender and read in full by the receiver, \
             which replies with 64 B written and read the same way. Each path ran a tenth of \
             its sample count (at most {}) as untimed round trips first; then every round trip was timed and recorded (HdrHistogram, 3 \
             significant digits; max exact), with no outlier trimming. µs. Whole run: {:.1} s.\n",
            self.warmup,
            self.wall.as_secs_f64()
        );
        if self.rows.iter().any(|r| r.spec.group == Group::TemperHop) {
            md.push_str(
                "temper's S1 step: one `Step` (a 32 B `GripperCommand`) from this process, as \
                 the learner, to a `temper actor gripper-driver` process, which makes one \
                 exchange with the servo bus of a `temper actor simulator` process (a write \
                 conditional on the servo state it last saw) before its `GripperStatus` reply. \
                 The wait mode is the learner's and the driver's (`--spin-us`); the simulator, \
                 standing in for the servos, blocks. When pinned, the driver and the simulator \
                 share the peer core. A spinning wait yields its core after 10 µs, so a peer \
                 waiting for that core runs at once. An untimed `Open` resets the fingers when one reaches its \
                 limit.\n\n",
            );
        }
        if self
            .rows
            .iter()
            .any(|r| r.spec.transport == crate::Transport::Iceoryx2Handoff)
        {
            md.push_str(
                "iceoryx2 hand-off: the large payload loaned as above, but the sender writes \
                 only the header and the first byte of each 4 KiB page, and the receiver reads \
                 the header and those bytes: the cost of handing a buffer over, next to the \
                 full write and read.\n\n",
            );
        }
        if self.rows.iter().any(|r| r.spec.group == Group::S0Trial) {
            md.push_str(
                "temper S0 trial: one trial (present, before frame, reach, close, lift, \
                 after-lift frame, open, home, and an after-release frame when lifted) from this \
                 process as the learner (temper-learner's `ProcessTrialRig` and `run_trial`) \
                 through `temper actor` simulator, camera (640×480), perception, arm-driver, \
                 gripper-driver (Cyton) and grasp-planning processes; the rig's actors block, \
                 the wait mode is the learner's. Stages are per-trial sums from the headers' \
                 stamps: a device's from request sent to reply stamped, the camera's to the \
                 depth frame's stamp, perception's from there to the percept's, the learner's \
                 the rest (replies back and its own work). Far fewer samples than the other \
                 paths (a trial takes tens of ms): no p99.9 claim.\n\n",
            );
        }
        for group in [
            Group::Floor,
            Group::TemperHop,
            Group::S0Trial,
            Group::Baseline,
            Group::LargePayload,
        ] {
            let rows: Vec<&Row> = self.rows.iter().filter(|r| r.spec.group == group).collect();
            if rows.is_empty() {
                continue;
            }
            let _ = writeln!(md, "## {}\n", capitalised(group.name()));
            let _ = writeln!(
                md,
                "| transport | wait mode | payload | samples | {} |",
                STAT_NAMES.join(" | ")
            );
            let _ = writeln!(md, "|---|---|---:|---:|---:|---:|---:|---:|---:|");
            for r in rows {
                let v = r.summary.values().map(micros);
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} | {} |",
                    r.spec.transport.name(),
                    r.spec.mode_label(),
                    r.spec.size_label(),
                    r.summary.samples,
                    v.join(" | ")
                );
            }
            md.push('\n');
        }
        self.throughput_markdown(&mut md);
        md.push_str(&crate::breakdown::markdown(self));
        md.push_str(&crate::targets::markdown(self));
        md
    }
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// `YYYY-MM-DD HH:MM UTC` of a time.
pub fn utc_date(t: SystemTime) -> String {
    let secs = t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (year, month, day, hour, minute, _) = temper_runtime::clock::utc_civil(secs);
    format!("{year:04}-{month:02}-{day:02} {hour:02}:{minute:02} UTC")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::{Transport, WaitMode};

    fn report() -> Report {
        let spec = PathSpec {
            group: Group::Floor,
            transport: Transport::Iceoryx2,
            mode: WaitMode::SpinThenBlock(Duration::from_micros(50)),
            size: 64,
            samples: 3,
        };
        let summary = Summary {
            samples: 3,
            p50: 1840,
            p90: 2100,
            p99: 26_000,
            p999: 150_000,
            max: 1_143_000,
        };
        Report {
            machine: Machine {
                cpu: "Test CPU, 2 GHz".into(),
                cores: 2,
                usable_cores: 2,
                kernel: "6.1".into(),
                load: "0.1 0.2 0.3".into(),
                pinned: Some((0, 1)),
            },
            date: "2025-01-02 03:04 UTC".into(),
            quick: false,
            warmup: 10,
            rows: vec![Row { spec, summary }],
            throughput: vec![crate::Throughput {
                spec: crate::ThroughputSpec {
                    work: crate::Work::S1Epochs,
                    through: crate::Through::OneProcess,
                    count: 1000,
                },
                wall: Duration::from_millis(500),
            }],
            wall: Duration::from_secs(1),
        }
    }

    #[test]
    fn the_csv_has_one_row_per_path_with_every_column() {
        let csv = report().csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 2);
        assert_eq!(lines[0], CSV_HEADER);
        assert!(lines[1].starts_with("floor,\"iceoryx2, spin 50 µs, then block, 64 B\",iceoryx2,"));
        assert!(lines[1].contains(",50,64,3,1840,2100,26000,150000,1143000,"));
        assert!(lines[1].contains("\"Test CPU, 2 GHz\",2,6.1,0+1"));
    }

    #[test]
    fn the_table_shows_microseconds_and_the_machine() {
        let md = report().markdown();
        assert!(md.contains("Test CPU, 2 GHz, 2 logical cores"));
        assert!(md.contains("pinned"));
        assert!(md.contains(
            "| iceoryx2 | spin 50 µs, then block | 64 B | 3 | 1.84 | 2.10 | 26.0 | 150 | 1143 |"
        ));
    }

    #[test]
    fn throughput_has_its_own_csv_and_table_and_the_targets_follow() {
        let r = report();
        let csv = r.throughput_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], THROUGHPUT_CSV_HEADER);
        assert!(
            lines[1].starts_with("S1 epochs,one process,1000,0.500000,2000.0,"),
            "{csv}"
        );
        let md = r.markdown();
        assert!(md.contains("| S1 epochs | one process | 1000 | 0.500 | 2000.0 |"));
        assert!(md.contains("## Control-loop targets"));
    }

    #[test]
    fn formats_utc_dates() {
        let t = UNIX_EPOCH + Duration::from_secs(1_709_210_096); // 2024-02-29 12:34:56 UTC
        assert_eq!(utc_date(t), "2024-02-29 12:34 UTC");
        assert_eq!(utc_date(UNIX_EPOCH), "1970-01-01 00:00 UTC");
    }
}
