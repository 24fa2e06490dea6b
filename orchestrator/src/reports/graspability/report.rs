//! The S0 section of `report.md`: the grid, the decisions table, Fig 4–7, and each
//! reproduction target of science §3.9 checked against what the runs gave.

use std::fmt::Write as _;

use temper_graspability::Method;
use temper_graspability::limit::frustration_limit;
use temper_protocol::s0_world::ObjectKind;

use crate::experiment::Experiment;
use crate::experiment::graspability::method_label;
use crate::reports::graspability::plots::figure_number;
use crate::reports::graspability::summary::{Cell, S0RunResult};
use crate::reports::stats;

fn median_of<'a>(cells: &'a [Cell], object: ObjectKind, method: &str) -> Option<(f64, &'a Cell)> {
    let c = cells
        .iter()
        .find(|c| c.object == object && c.method == method)?;
    Some((stats::median(&c.trials)?, c))
}

fn yes(ok: bool) -> &'static str {
    if ok { "met" } else { "**not met**" }
}

/// The highest f any M3 or M4 run on `object` reached.
fn max_f(results: &[S0RunResult], object: ObjectKind, pick: impl Fn(&Method) -> bool) -> f64 {
    results
        .iter()
        .filter(|r| r.spec.object == object && pick(&r.spec.method))
        .flat_map(|r| r.records.iter().map(|t| t.f))
        .fold(0.0, f64::max)
}

/// The Markdown section.
pub fn section(
    exp: &Experiment,
    results: &[S0RunResult],
    cells: &[Cell],
    pairs: &[(ObjectKind, Option<usize>)],
) -> String {
    let g = exp.graspability_settings();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## S0: graspability with frustration and impulsiveness\n"
    );
    let methods: Vec<String> = g.methods().iter().map(method_label).collect();
    let _ = writeln!(
        md,
        "Experiment seed {}, {} run(s): {} object(s) × {} method(s) × {} seed(s) on {} rig(s); \
         pairs from {:?}; camera {}×{}; methods {}.\n",
        exp.seed,
        results.len(),
        g.objects.len(),
        methods.len(),
        g.seeds,
        exp.rigs.len(),
        g.pair_source,
        g.resolution[0],
        g.resolution[1],
        methods.join(", ")
    );
    for (object, n) in pairs {
        match n {
            Some(n) => {
                let _ = writeln!(
                    md,
                    "- {}: n = {n} pairs, frustration limit F(n) = exp(1/√n) = {:.6}",
                    object.name(),
                    frustration_limit(*n)
                );
            }
            None => {
                let _ = writeln!(md, "- {}: pairs found live", object.name());
            }
        }
    }
    let _ = writeln!(md, "\n### Decisions\n");
    let _ = writeln!(
        md,
        "| object | method | runs | trials to a decision: median (IQR) | graspable | not graspable | exhausted | wrong decisions (95 % CI) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for c in cells {
        let trials = match (
            stats::median(&c.trials),
            stats::quantile(&c.trials, 0.25),
            stats::quantile(&c.trials, 0.75),
        ) {
            (Some(m), Some(a), Some(b)) => format!("{m:.1} ({a:.1}–{b:.1})"),
            _ => "–".into(),
        };
        let wrong = match (c.wrong_rate(), stats::wilson95(c.wrong, c.decided())) {
            (Some(w), Some((lo, hi))) => format!(
                "{}/{} = {:.0} % ({:.0}–{:.0} %)",
                c.wrong,
                c.decided(),
                100.0 * w,
                100.0 * lo,
                100.0 * hi
            ),
            _ => "–".into(),
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            c.object.name(),
            c.method,
            c.runs,
            trials,
            c.graspable,
            c.not_graspable,
            c.exhausted,
            wrong
        );
    }
    let _ = writeln!(
        md,
        "\nA wrong decision is a verdict against the object's truth (`graspable` in the experiment \
         file; science §3.9: cube and pin graspable, ball not). Exhausted (every pair dropped) counts as \
         not graspable.\n"
    );
    let _ = writeln!(md, "### Fig 4–6: frustration per trial\n");
    for &(object, n) in pairs {
        let _ = writeln!(
            md,
            "![Fig {}](fig{}_{}.svg)\n",
            figure_number(object),
            figure_number(object),
            object.name()
        );
        let frustration = |m: &Method| matches!(m, Method::M3 | Method::M4 { .. });
        let peak = max_f(results, object, frustration);
        if let Some(n) = n {
            let limit = frustration_limit(n);
            let below = peak < limit;
            let _ = writeln!(
                md,
                "- {}: the highest f of any M3/M4 run is {peak:.4}, F({n}) = {limit:.6}: f {} the limit.",
                object.name(),
                if below { "stays below" } else { "reaches" }
            );
            if object == ObjectKind::Cube {
                // science §3.9: "f stays below F(84) for M3 and M4 (both Γ); decision graspable
                // (≥ 90 % of seeds)": counted per run, met when ≥ 90 % of each method's runs stay
                // below.
                let mut all = true;
                for c in cells.iter().filter(|c| c.object == object) {
                    let runs: Vec<&S0RunResult> = results
                        .iter()
                        .filter(|r| {
                            r.spec.object == object && method_label(&r.spec.method) == c.method
                        })
                        .filter(|r| frustration(&r.spec.method))
                        .collect();
                    if runs.is_empty() {
                        continue;
                    }
                    let below = runs
                        .iter()
                        .filter(|r| r.records.iter().all(|t| t.f < limit))
                        .count();
                    all &= below * 10 >= runs.len() * 9;
                    let _ = writeln!(
                        md,
                        "  - {}: f stays below F({n}) in {below}/{} runs",
                        c.method,
                        runs.len()
                    );
                }
                let _ = writeln!(
                    md,
                    "  Target (Fig 4): f below F(84) for M3 and M4 in ≥ 90 % of seeds: {}.",
                    yes(all)
                );
            }
        }
        let m3 = max_f(results, object, |m| *m == Method::M3);
        let _ = writeln!(
            md,
            "- {}: M3's highest f is {m3:.4}. With L = 1, f < 1 < exp(1/√n) for every n: M3 cannot reach the limit (a property of the model as published).\n",
            object.name()
        );
    }
    let _ = writeln!(
        md,
        "\n### Fig 7: trials to a decision\n\n![Fig 7](fig7_trials.svg)\n"
    );
    let ball = |m: &str| median_of(cells, ObjectKind::Ball, m).map(|x| x.0);
    if let (Some(m4h), Some(m4l), Some(m3), Some(m1), Some(m2)) = (
        ball("M4 Γ=100"),
        ball("M4 Γ=0.01"),
        ball("M3"),
        ball("M1 ε=0.1"),
        ball("M2 τ=1"),
    ) {
        let ok = m4h <= m4l && m4l < m3 && m3 < m1.min(m2);
        let _ = writeln!(
            md,
            "- ball, medians: M4(Γ=100) {m4h} ≤ M4(Γ=0.01) {m4l} < M3 {m3} < M1 {m1}, M2 {m2}: {}.",
            yes(ok)
        );
    }
    for object in [ObjectKind::Cube, ObjectKind::Pin] {
        let Some((m2, _)) = median_of(cells, object, "M2 τ=1") else {
            continue;
        };
        let frustrated: Vec<(String, f64)> = cells
            .iter()
            .filter(|c| c.object == object && (c.method == "M3" || c.method.starts_with("M4")))
            .filter_map(|c| Some((c.method.clone(), stats::median(&c.trials)?)))
            .collect();
        let ok = frustrated.iter().all(|(_, m)| *m <= m2);
        let list: Vec<String> = frustrated.iter().map(|(l, m)| format!("{l} {m}")).collect();
        let _ = writeln!(
            md,
            "- {}: M3/M4 use no more trials than M2 ({m2}): {} — {}.",
            object.name(),
            list.join(", "),
            yes(ok)
        );
    }
    if let Some((_, c)) = median_of(cells, ObjectKind::Pin, "M4 Γ=100") {
        let _ = writeln!(
            md,
            "- pin, M4(Γ=100): {} of {} decided runs gave up wrongly — the price of impulsiveness (docs/science.md §3.9 asks for it to be reported, whatever it is).",
            c.wrong,
            c.decided()
        );
    }
    let swept: Vec<&Cell> = cells.iter().filter(|c| c.gamma.is_some()).collect();
    if ObjectKind::ALL
        .iter()
        .any(|o| swept.iter().filter(|c| c.object == *o).count() >= 3)
    {
        let _ = writeln!(
            md,
            "\n### The impulsiveness sweep\n\n![Γ sweep](gamma_sweep.svg)\n\n\
             The speed/accuracy price of impulsiveness (S0 sampled Γ = 0.01 and 100 only):\n"
        );
        let _ = writeln!(md, "| object | Γ | trials, median | wrong decisions |");
        let _ = writeln!(md, "|---|---:|---:|---:|");
        for c in swept {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} |",
                c.object.name(),
                c.gamma.unwrap_or(f64::NAN),
                stats::median(&c.trials).map_or("–".into(), |m| format!("{m:.1}")),
                c.wrong_rate()
                    .map_or("–".into(), |w| format!("{:.0} %", 100.0 * w))
            );
        }
    }
    let _ = writeln!(md, "\n### Which parameters are the paper's\n");
    let _ = writeln!(
        md,
        "[S] from S0: Eq. 3–8, R_max 10, R_min 0.1, Γ ∈ {{0.01, 100}}, value = R_max, the frustration \
         limit exp(1/√n), the tolerance exp(−‖O_v‖·φ), the fixture sizes 84 / 116 / 92.  \n\
         [I] our readings (docs/science.md §3): 6 actions (|R_v| ∈ {{0, 1, 2}} cm × top-down/side), α 0.1, γ 0.9, \
         Q₀ 0, ε 0.1, τ 1.0, τ(f) = 0.1 + 1.9·exp(−(f − 0.5)²/(2·0.25²)), Z 1, κ 0.01, \
         E = (n_succ + 1)/(n + 2), K = 3 successes, |A| = 6 failures, the exact-hold integrator, \
         and the simulated objects' physics (DESIGN, simulator crate docs).\n"
    );
    md
}
