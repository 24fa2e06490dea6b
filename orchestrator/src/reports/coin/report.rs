//! The S1 section of `report.md`: the runs' table, Fig 10's trend test and Fig 9's greedy
//! policies against the force-monitoring baseline, and which parameters are the paper's.

use std::fmt::Write as _;

use crate::experiment::Experiment;
use crate::reports::coin::summary::{BASELINE_GRASP_TIME_S, BASELINE_MOVEMENTS, RunSummary};
use crate::reports::stats;

/// The S1 section of `report.md` for the summaries `runs` of `exp`.
pub fn section(exp: &Experiment, runs: &[RunSummary]) -> String {
    let c = exp.coin_settings();
    let mut md = String::new();
    let _ = writeln!(md, "## S1: coin grasping\n");
    let _ = writeln!(
        md,
        "S1 coin grasping (docs/science.md §4). Experiment seed {}, {} run(s) on {} rig(s). Table V: \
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
         Table V ({} epochs, {} episodes, α {}, γ {}, ε {}), Eq. 1 and Eq. 2.  \n\
         [I] our readings (docs/science.md §4): every action −1 and −10 per finger pushed past its limit; terminal −30 / +20 / +25 / −30; \
         the OR→AND fix of the episode loop; the coin physics P(extract) = 0.9·exp(−max|i₁−i₂|/4) with contact, \
         blocking and occlusion; the greedy evaluation episodes; 0.21 s per 50-count action as simulated time.",
        temper_coin::table_v::EPOCHS,
        temper_coin::table_v::EPISODES,
        temper_coin::table_v::ALPHA,
        temper_coin::table_v::GAMMA,
        temper_coin::table_v::EPSILON,
    );
    md
}
