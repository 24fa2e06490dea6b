//! S1's outputs (science §4): the per-run summaries and `coin_summary.csv`, Fig 9 and Fig 10, and
//! the report's S1 section.

pub mod plots;
pub mod report;
pub mod summary;

use std::path::Path;

use crate::experiment::Experiment;
use crate::record::journal::Event;
use crate::record::runs;
use crate::reports::PaperOutputs;

/// Writes S1's outputs into `dir` from the journal's `events`: `coin_summary.csv`,
/// `fig10_returns.svg` and `fig9_greedy.svg`.
pub fn write(dir: &Path, exp: &Experiment, events: &[Event]) -> anyhow::Result<PaperOutputs> {
    let summaries = summary::summarise(&runs::plan(exp), events);
    std::fs::write(
        dir.join("coin_summary.csv"),
        summary::summary_csv(&summaries),
    )?;
    plots::fig10_returns(&dir.join("fig10_returns.svg"), &summaries)?;
    plots::fig9_greedy(&dir.join("fig9_greedy.svg"), &summaries)?;
    Ok(PaperOutputs {
        tables: summary::terminal_table(&summaries),
        files: vec![
            "coin_summary.csv".into(),
            "fig10_returns.svg".into(),
            "fig9_greedy.svg".into(),
        ],
        section: report::section(exp, &summaries),
    })
}
