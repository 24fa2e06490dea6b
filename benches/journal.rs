//! Journal throughput (`cargo bench --bench journal`): S0 trial records appended through the
//! orchestrator's `Journal` (one JSON line each, fsync every `SYNC_EVERY` records), against
//! two baselines measured in the same run: serialising the same records into memory (no I/O),
//! and an fsync after every record (what a per-trial durability guarantee costs).
//!
//! Method: every append is timed on its own with `Instant`; percentiles are nearest-rank over all
//! samples (no trimming), µs. Records/s is records over the wall time of the whole loop,
//! including the batch fsyncs. Target: ≥ 10,000 records/s with fsync batching.
//! Results go to stdout and `target/bench/journal.md`.

use std::error::Error;
use std::fmt::Write as _;
use std::time::{Duration, Instant};

use temper_orchestrator::record::journal::{Event, Journal, SYNC_EVERY};
use temper_protocol::grasp::Approach;
use temper_protocol::s0_record::{Decision, TrialRecord};

mod common;

use common::nearest_rank;

const RECORDS: usize = 100_000;
const SYNCED_EACH: usize = 2_000;
const TARGET_PER_S: f64 = 10_000.0;

fn event(i: usize) -> Event {
    Event::Trial {
        rig: format!("rig{}", i % 4),
        run_id: format!("{:016x}", i / 100),
        record: TrialRecord {
            trial: (i % 100) as u32 + 1,
            seed: 0x9e37_79b9_7f4a_7c15 ^ i as u64,
            pair: i % 92,
            slide_cm: (i % 3) as u8,
            approach: if i.is_multiple_of(2) {
                Approach::TopDown
            } else {
                Approach::Side
            },
            success: i.is_multiple_of(7),
            ov_cm: 0.1 * (i % 150) as f64,
            f: 0.63212 + 1e-6 * i as f64,
            leak: 1.0,
            tau: Some(1.234_567),
            expectancy: 0.5,
            tolerance: 0.367_879,
            decision: Decision::None,
        },
    }
}

struct Row {
    name: &'static str,
    records: usize,
    per_s: f64,
    p50: f64,
    p99: f64,
    p999: f64,
    max: f64,
}

fn row(name: &'static str, samples: &mut [Duration], wall: Duration) -> Row {
    samples.sort();
    Row {
        name,
        records: samples.len(),
        per_s: samples.len() as f64 / wall.as_secs_f64(),
        p50: nearest_rank(samples, 0.5),
        p99: nearest_rank(samples, 0.99),
        p999: nearest_rank(samples, 0.999),
        max: nearest_rank(samples, 1.0),
    }
}

fn journal_loop(
    dir: &std::path::Path,
    n: usize,
    sync_each: bool,
) -> Result<(Vec<Duration>, Duration), Box<dyn Error>> {
    std::fs::create_dir_all(dir)?;
    let mut j = Journal::open(dir)?;
    let events: Vec<Event> = (0..n).map(event).collect();
    let mut samples = Vec::with_capacity(n);
    let start = Instant::now();
    for e in &events {
        let t = Instant::now();
        j.append(e)?;
        if sync_each {
            j.sync()?;
        }
        samples.push(t.elapsed());
    }
    j.sync()?;
    Ok((samples, start.elapsed()))
}

fn main() -> Result<(), Box<dyn Error>> {
    let machine = common::machine();
    let scratch = std::env::temp_dir().join(format!("temper-bench-journal-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);

    // Baseline 1: the same records serialised into memory.
    let events: Vec<Event> = (0..RECORDS).map(event).collect();
    let mut buf = Vec::with_capacity(RECORDS * 300);
    let mut mem = Vec::with_capacity(RECORDS);
    let start = Instant::now();
    for e in &events {
        let t = Instant::now();
        serde_json::to_writer(&mut buf, e)?;
        buf.push(b'\n');
        mem.push(t.elapsed());
    }
    let mem_wall = start.elapsed();
    let line_bytes = buf.len() / RECORDS;

    let (mut batched, batched_wall) = journal_loop(&scratch.join("batched"), RECORDS, false)?;
    let (mut each, each_wall) = journal_loop(&scratch.join("each"), SYNCED_EACH, true)?;
    std::fs::remove_dir_all(&scratch)?;

    let rows = [
        row("serialise only (baseline, no I/O)", &mut mem, mem_wall),
        row(
            "journal, fsync every SYNC_EVERY",
            &mut batched,
            batched_wall,
        ),
        row("journal, fsync every record", &mut each, each_wall),
    ];
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Journal throughput\n\nMachine: {} ({} logical cores, {} usable), Linux {}, load average {} at the start. \
         SYNC_EVERY = {SYNC_EVERY}; {line_bytes} bytes per record line; temp dir {}.\n",
        machine.cpu,
        machine.cores,
        machine.usable_cores,
        machine.kernel,
        machine.load,
        std::env::temp_dir().display()
    );
    let _ = writeln!(
        md,
        "| mode | records | records/s | p50 µs | p99 µs | p99.9 µs | max µs | vs baseline |"
    );
    let _ = writeln!(md, "|---|---:|---:|---:|---:|---:|---:|---:|");
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {:.0} | {:.2} | {:.2} | {:.2} | {:.0} | {:.2}× the time per record |",
            r.name,
            r.records,
            r.per_s,
            r.p50,
            r.p99,
            r.p999,
            r.max,
            rows[0].per_s / r.per_s
        );
    }
    let verdict = if rows[1].per_s >= TARGET_PER_S {
        "met"
    } else {
        "NOT met"
    };
    let _ = writeln!(
        md,
        "\nTarget ≥ {TARGET_PER_S:.0} records/s with fsync batching: {verdict} ({:.0} records/s).",
        rows[1].per_s
    );
    print!("{md}");
    let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&out)?;
    std::fs::write(out.join("journal.md"), md)?;
    println!("\nwritten: {}", out.join("journal.md").display());
    Ok(())
}
