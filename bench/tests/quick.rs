//! The `--quick` run as a smoke check: every path of the default plan produces samples, and
//! the run leaves no shared memory behind. No timing is asserted.
//!
//! `harness = false`: this binary is also the peer of every path (it re-executes itself).

use std::process::ExitCode;

use temper_bench::{Options, run, write};

fn main() -> ExitCode {
    if let Some(code) = temper_bench::serve_if_peer() {
        return code;
    }
    match check() {
        Ok(()) => {
            println!("quick: ok");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("quick: FAILED: {e}");
            ExitCode::FAILURE
        }
    }
}

fn check() -> Result<(), String> {
    let out = std::env::temp_dir().join(format!("temper-bench-quick-{}", std::process::id()));
    let options = Options::parse(["--quick".to_string()], |_| None, out.clone(), None)
        .map_err(|e| e.to_string())?;
    let report = run(&options).map_err(|e| e.to_string())?;
    let expected: Vec<_> = temper_bench::run::selected(&options)
        .iter()
        .flat_map(|p| p.rows())
        .collect();
    if report.rows.len() != expected.len() {
        return Err(format!(
            "{} paths measured, {} planned",
            report.rows.len(),
            expected.len()
        ));
    }
    for row in &report.rows {
        if row.summary.samples != row.spec.samples as u64 || row.summary.samples == 0 {
            return Err(format!(
                "`{}` produced {} samples, {} asked",
                row.spec.name(),
                row.summary.samples,
                row.spec.samples
            ));
        }
    }
    let throughput = temper_bench::run::selected_throughput(&options);
    if report.throughput.len() != throughput.len() {
        return Err(format!(
            "{} throughputs measured, {} planned",
            report.throughput.len(),
            throughput.len()
        ));
    }
    if let Some(t) = report.throughput.iter().find(|t| t.wall.is_zero()) {
        return Err(format!("throughput {:?} took no time", t.spec));
    }
    let prefix = format!("temper_{}_bench_", std::process::id());
    let left: Vec<String> = std::fs::read_dir("/dev/shm")
        .map_err(|e| e.to_string())?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|f| f.starts_with(&prefix))
        .collect();
    if !left.is_empty() {
        return Err(format!("shared memory left behind: {left:?}"));
    }
    let written = write(&report, &out).map_err(|e| e.to_string())?;
    let csv = std::fs::read_to_string(&written.csv).map_err(|e| e.to_string())?;
    if csv.lines().count() != report.rows.len() + 1 {
        return Err(format!("the CSV has {} lines", csv.lines().count()));
    }
    let svg = std::fs::read_to_string(&written.plot).map_err(|e| e.to_string())?;
    if !svg.starts_with("<svg") {
        return Err("the plot is not an SVG".into());
    }
    let _ = std::fs::remove_dir_all(&out);
    Ok(())
}
