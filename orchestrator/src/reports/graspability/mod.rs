//! S0's outputs (science §3): the per-run results and cells, `summary.csv` and `trials.csv`, Fig 4
//! to Fig 7 and the Γ sweep, and the report's S0 section.

pub mod plots;
pub mod report;
pub mod summary;

use std::path::Path;

use temper_protocol::s0_world::ObjectKind;

use crate::experiment::Experiment;
use crate::experiment::graspability::{GraspabilitySettings, PairSourceSetting};
use crate::record::journal::Event;
use crate::record::runs;
use crate::reports::PaperOutputs;

/// Writes S0's outputs into `dir` from the journal's `events`: `summary.csv`, `trials.csv`,
/// `fig4_cube.svg` … `fig6_ball.svg`, `fig7_trials.svg` and, for a Γ sweep, `gamma_sweep.svg`.
pub fn write(dir: &Path, exp: &Experiment, events: &[Event]) -> anyhow::Result<PaperOutputs> {
    let g = exp.graspability_settings();
    let results = summary::results(&runs::plan_s0(exp), events);
    let cells = summary::cells(&results, &g);
    std::fs::write(dir.join("summary.csv"), summary::summary_csv(&cells))?;
    std::fs::write(dir.join("trials.csv"), summary::trials_csv(&results))?;
    let mut files: Vec<String> = vec!["summary.csv".into(), "trials.csv".into()];
    let mut pairs = Vec::new();
    for &object in &g.objects {
        let n = pair_count(dir, &g, object);
        pairs.push((object, n));
        let name = format!("fig{}_{}.svg", plots::figure_number(object), object.name());
        plots::frustration_figure(&dir.join(&name), object, &results, n)?;
        files.push(name);
    }
    plots::fig7_trials(&dir.join("fig7_trials.svg"), &cells)?;
    files.push("fig7_trials.svg".into());
    if plots::gamma_sweep(&dir.join("gamma_sweep.svg"), &cells)? {
        files.push("gamma_sweep.svg".into());
    }
    Ok(PaperOutputs {
        tables: summary::terminal_table(&cells),
        files,
        section: report::section(exp, &results, &cells, &pairs),
    })
}

/// The number of pairs the runs on `object` used: the fixture's size (None for live pairs or an
/// unreadable fixture).
fn pair_count(dir: &Path, g: &GraspabilitySettings, object: ObjectKind) -> Option<usize> {
    if g.pair_source != PairSourceSetting::Fixture {
        return None;
    }
    let folder = g
        .fixtures_dir
        .clone()
        .unwrap_or_else(|| dir.join("fixtures"));
    let path = folder.join(format!("{}.pairs.json", object.name()));
    temper_grasp_planning::PairFixture::load(&path)
        .map(|f| f.pairs.len())
        .ok()
}
