//! The outputs of an experiment, from its journal alone: each paper's tables and figures, then
//! `report.md` with both, the leases and the faults.
//!
//! - [`stats`]: the statistics both papers' summaries use (mean, quantiles, OLS trend, Wilson).
//! - [`graspability`]: S0's `summary.csv`, `trials.csv`, Fig 4–7, the Γ sweep and its section.
//! - [`coin`]: S1's `coin_summary.csv`, Fig 9 and 10 and its section.
//! - [`leases`] and [`faults`]: the sections on scheduling and on what went wrong.
//! - [`hosts`]: in a lab of several hosts, where each run's records were made and every host
//!   fault.
//!
//! Every figure takes its font and palette from temper-plot, as the bench's do.

pub mod coin;
pub mod faults;
pub mod graspability;
pub mod hosts;
pub mod leases;
pub mod recordings;
pub mod stats;

use std::path::Path;

use crate::experiment::{Experiment, ExperimentKind};
use crate::record::journal::{self, JOURNAL_FILE};

/// What [`write_outputs`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    /// The tables to print in the terminal.
    pub tables: String,
    /// The files written, in the order a reader wants them.
    pub files: Vec<String>,
}

/// Reads the journal in `dir` and writes the outputs of each kind the experiment runs: for S0
/// `summary.csv`, `trials.csv`, `fig4_cube.svg` … `fig7_trials.svg`; for S1 `coin_summary.csv`,
/// `fig10_returns.svg`, `fig9_greedy.svg`; and `report.md` with both.
pub fn write_outputs(dir: &Path, exp: &Experiment) -> anyhow::Result<Outputs> {
    let events = journal::read(&dir.join(JOURNAL_FILE))?;
    let mut md = format!("# temper report: {}\n\n", exp.name);
    let mut out = Outputs {
        tables: String::new(),
        files: vec![JOURNAL_FILE.into(), "report.md".into()],
    };
    for kind in exp.kinds() {
        let paper = match kind {
            ExperimentKind::Graspability => graspability::write(dir, exp, &events)?,
            ExperimentKind::Coin => coin::write(dir, exp, &events)?,
        };
        out.files.extend(paper.files);
        out.tables.push_str(&paper.tables);
        md.push_str(&paper.section);
        out.tables.push('\n');
    }
    md.push_str(&leases::section(exp, &events));
    md.push_str(&faults::section(&events));
    md.push_str(&hosts::section(&events));
    md.push_str(&recordings::section(dir, &events));
    std::fs::write(dir.join("report.md"), md)?;
    Ok(out)
}

/// What one paper's part of [`write_outputs`] wrote.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PaperOutputs {
    /// Its tables for the terminal.
    pub tables: String,
    /// Its files, in the order a reader wants them.
    pub files: Vec<String>,
    /// Its section of `report.md`.
    pub section: String,
}
