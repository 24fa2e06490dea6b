//! Writing the outputs: the summaries, the SVG figures and `report.md`.

use std::fmt::Write as _;
use std::path::Path;

use temper_protocol::s0_world::ObjectKind;

use crate::experiment::{Experiment, ExperimentKind, GraspabilitySettings};
use crate::graspability::PairSourceSetting;
use crate::journal::{self, JOURNAL_FILE};
use crate::runs;
use crate::stats;
use crate::summary::{self, BASELINE_GRASP_TIME_S, BASELINE_MOVEMENTS, RunSummary};
use crate::{s0_plots, s0_summary};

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
        match kind {
            ExperimentKind::Graspability => {
                let g = exp.graspability_settings();
                let results = s0_summary::results(&runs::plan_s0(exp), &events);
                let cells = s0_summary::cells(&results, &g);
                std::fs::write(dir.join("summary.csv"), s0_summary::summary_csv(&cells))?;
                std::fs::write(dir.join("trials.csv"), s0_summary::trials_csv(&results))?;
                out.files
                    .extend(["summary.csv".into(), "trials.csv".into()]);
                let mut pairs = Vec::new();
                for &object in &g.objects {
                    let n = pair_count(dir, &g, object);
                    pairs.push((object, n));
                    let name = format!(
                        "fig{}_{}.svg",
                        s0_plots::figure_number(object),
                        object.name()
                    );
                    s0_plots::frustration_figure(&dir.join(&name), object, &results, n)?;
                    out.files.push(name);
                }
                s0_plots::fig7_trials(&dir.join("fig7_trials.svg"), &cells)?;
                out.files.push("fig7_trials.svg".into());
                if s0_plots::gamma_sweep(&dir.join("gamma_sweep.svg"), &cells)? {
                    out.files.push("gamma_sweep.svg".into());
                }
                out.tables.push_str(&s0_summary::terminal_table(&cells));
                md.push_str(&crate::s0_report::section(exp, &results, &cells, &pairs));
            }
            ExperimentKind::Coin => {
                let summaries = summary::summarise(&runs::plan(exp), &events);
                std::fs::write(
                    dir.join("coin_summary.csv"),
                    summary::summary_csv(&summaries),
                )?;
                crate::plots::fig10_returns(&dir.join("fig10_returns.svg"), &summaries)?;
                crate::plots::fig9_greedy(&dir.join("fig9_greedy.svg"), &summaries)?;
                out.files.extend([
                    "coin_summary.csv".into(),
                    "fig10_returns.svg".into(),
                    "fig9_greedy.svg".into(),
                ]);
                out.tables.push_str(&summary::terminal_table(&summaries));
                md.push_str(&report_md(exp, &summaries));
            }
        }
        out.tables.push('\n');
    }
    md.push_str(&crate::lease_report::section(exp, &events));
    md.push_str(&faults_md(&events));
    std::fs::write(dir.join("report.md"), md)?;
    Ok(out)
}

/// The faults section: aborted attempts, rig restarts and quarantines, resumes, each listed.
fn faults_md(events: &[journal::Event]) -> String {
    use journal::Event;
    let mut md = String::from("## Faults and restarts\n\n");
    let mut lines = Vec::new();
    for e in events {
        match e {
            Event::RunAborted {
                run_id,
                rig,
                reason,
                attempt,
            } => lines.push(format!(
                "- run `{run_id}` on {rig} aborted (attempt {attempt}): {reason}"
            )),
            Event::RigRestarted {
                rig,
                restarts,
                reason,
            } => lines.push(format!("- {rig} restarted ({restarts}): {reason}")),
            Event::RigQuarantined { rig, reason } => {
                lines.push(format!("- {rig} **quarantined**: {reason}"))
            }
            Event::ExperimentResumed { finished, runs, .. } => {
                lines.push(format!("- resumed with {finished} of {runs} runs finished"))
            }
            _ => {}
        }
    }
    if lines.is_empty() {
        md.push_str("None: no actor died, no run was aborted, no rig restarted.\n");
    } else {
        let count = |k: &str| lines.iter().filter(|l| l.contains(k)).count();
        let _ = writeln!(
            md,
            "{} aborted attempt(s), {} rig restart(s), {} quarantine(s), {} resume(s). Every \
             aborted attempt went on from its run's checkpoint (the trial in flight rerun with its own seed); \
             its records are the same.\n",
            count(" aborted (attempt"),
            count(" restarted ("),
            count("**quarantined**"),
            count("resumed with")
        );
        md.push_str(&lines.join("\n"));
        md.push('\n');
    }
    md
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

fn report_md(exp: &Experiment, runs: &[RunSummary]) -> String {
    let c = exp.coin_settings();
    let mut md = String::new();
    let _ = writeln!(md, "## S1: coin grasping\n");
    let _ = writeln!(
        md,
        "S1 coin grasping (SPEC §4). Experiment seed {}, {} run(s) on {} rig(s). Table V: \
         {} episodes, {} epochs, α = {}, γ = {}; ε ∈ {:?}; {} greedy episodes per run.\n",
        exp.seed,
        runs.len(),
        exp.rigs.len(),
        c.episodes,
        c.epochs,
        c.alpha,
        c.gamma,
        c.epsilon,
        c.greedy_episodes
    );
    let _ = writeln!(md, "### Runs\n");
    let _ = writeln!(
        md,
        "| run | ε | seed | episodes | mean return | last 100 | picked | slope / episode | p | greedy actions (max) | greedy closed | greedy time |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for s in runs {
        let (slope, p) = s.trend.map_or(("–".into(), "–".into()), |t| {
            (format!("{:+.4}", t.slope), format!("{:.3}", t.p_value))
        });
        let _ = writeln!(
            md,
            "| `{}` | {} | {} | {} | {:.2} | {:.2} | {:.1} % | {} | {} | {:.1} ({}) | {}/{} | {:.2} s |",
            s.spec.run_id,
            s.spec.epsilon,
            s.spec.seed_index,
            s.returns.len(),
            stats::mean(&s.returns).unwrap_or(f64::NAN),
            s.window_mean(100, true),
            100.0 * s.train_pick_rate,
            slope,
            p,
            s.greedy_mean_actions(),
            s.greedy_max_actions(),
            s.greedy_closed(),
            s.greedy.len(),
            s.greedy_mean_time_s()
        );
    }
    let _ = writeln!(
        md,
        "\n### Fig 10: return per episode\n\n![Fig 10](fig10_returns.svg)\n"
    );
    for s in runs.iter().filter(|s| s.spec.epsilon == 1.0) {
        match s.trend {
            Some(t) => {
                let _ = writeln!(
                    md,
                    "- ε = 1 (uniform random actions, the paper's runs), seed {}: OLS slope {:+.5} per episode \
                     (SE {:.5}, t = {:.3}, {} df, p = {:.3}): {} at 95 %. The paper: no trend.",
                    s.spec.seed_index,
                    t.slope,
                    t.slope_se,
                    t.t,
                    t.n - 2,
                    t.p_value,
                    if t.significant(0.05) {
                        "**significantly different from 0**"
                    } else {
                        "not significantly different from 0"
                    }
                );
            }
            None => {
                let _ = writeln!(
                    md,
                    "- ε = 1, seed {}: too few episodes for a trend.",
                    s.spec.seed_index
                );
            }
        }
    }
    let _ = writeln!(
        md,
        "\n### Fig 9: the greedy policy against the force-monitoring baseline\n\n![Fig 9](fig9_greedy.svg)\n"
    );
    let _ = writeln!(
        md,
        "The baseline closes with {BASELINE_MOVEMENTS} single-count movements in {BASELINE_GRASP_TIME_S} s. \
         The paper's greedy policy: 42 actions, 9 s. Target: 24–50 actions.\n"
    );
    for s in runs {
        let closed_all = s.greedy_closed() == s.greedy.len() && !s.greedy.is_empty();
        let in_range = s.greedy.iter().all(|r| (24..=50).contains(&r.actions));
        let _ = writeln!(
            md,
            "- ε = {} seed {}: {:.1} actions on average (max {}), {:.2} s simulated, {}/{} greedy episodes closed, {}/{} picked the coin: {}.",
            s.spec.epsilon,
            s.spec.seed_index,
            s.greedy_mean_actions(),
            s.greedy_max_actions(),
            s.greedy_mean_time_s(),
            s.greedy_closed(),
            s.greedy.len(),
            s.greedy_picked(),
            s.greedy.len(),
            if closed_all && in_range {
                "closes in 24–50 actions"
            } else {
                "**outside the 24–50-action target**"
            }
        );
    }
    let _ = writeln!(md, "\n### Which parameters are the paper's\n");
    let _ = writeln!(
        md,
        "[S] from S1: 625 states (25 positions per finger), 3 actions (Table I), 50-count steps, Table II counts, \
         Table V (50 epochs, 500 episodes, α 0.3, γ 0.7, ε 0.3), Eq. 1 and Eq. 2.  \n\
         [I] our readings (SPEC §4): every action −1 and −10 per finger pushed past its limit; terminal −30 / +20 / +25 / −30; \
         the OR→AND fix of the episode loop; the coin physics P(extract) = 0.9·exp(−max|i₁−i₂|/4) with contact, \
         blocking and occlusion; the greedy evaluation episodes; 0.21 s per 50-count action as simulated time."
    );
    md
}
