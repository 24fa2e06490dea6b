//! `temper bench --quick` as CI's smoke check of the latency benchmark: every path of
//! the default plan, temper's own hops through real `temper actor` processes included, produces
//! samples, and the run ends with its shared memory removed (the bench checks that itself and
//! fails otherwise). Pinned when the machine has the two cores `--pin` needs, as the README's
//! run is, so the drivers' spinning waits and the placement are exercised too.

mod common;

use std::time::Duration;

use common::*;

#[test]
fn a_quick_bench_measures_every_path_through_real_processes() {
    let dir = scratch("bench-quick");
    let mut cmd = temper();
    cmd.args(["bench", "--quick", "--out"]).arg(&dir);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if cores >= 2 {
        cmd.arg("--pin");
    }
    let (status, stdout, stderr) = run(cmd, Duration::from_secs(300));
    assert!(status.success(), "{stdout}\n{stderr}");
    let csv = std::fs::read_to_string(dir.join("latency.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    // A row's samples: the 11th column from the end (path and mode may hold quoted commas;
    // samples, five percentiles, date, cpu, cores, kernel and pinned do not).
    let count = |r: &str| -> u64 {
        r.rsplit(',')
            .nth(10)
            .and_then(|s| s.parse().ok())
            .unwrap_or(0)
    };
    let samples = |needle: &str| -> Vec<u64> {
        rows.iter()
            .filter(|r| r.contains(needle))
            .map(|r| count(r))
            .collect()
    };
    let s1 = samples("\"temper S1 step, ");
    assert_eq!(s1.len(), 3, "one S1 row per wait mode:\n{csv}");
    assert!(s1.iter().all(|&n| n == 200), "{s1:?}");
    let s0 = samples("\"temper S0 trial, ");
    assert_eq!(s0.len(), 3, "{csv}");
    assert!(s0.iter().all(|&n| n > 0), "{s0:?}");
    assert!(rows.len() > 40, "{csv}");
    assert!(
        rows.iter().all(|r| count(r) > 0),
        "every row has samples:\n{csv}"
    );
    for file in ["latency.md", "latency.svg", "throughput.csv"] {
        assert!(dir.join(file).is_file(), "{file}");
    }
    let md = std::fs::read_to_string(dir.join("latency.md")).unwrap();
    assert!(md.contains("## Where the time goes"), "{md}");
}
