//! S0 results from the journal: each run's trials and verdict, and per object × method the trials
//! to a decision (median, IQR) and the wrong-decision rate (science §3.9), written as `summary.csv`
//! and `trials.csv`.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use temper_graspability::Method;
use temper_protocol::s0_record::{TrialRecord, Verdict};
use temper_protocol::s0_world::ObjectKind;

use crate::experiment::graspability::{GraspabilitySettings, method_label};
use crate::record::journal::Event;
use crate::record::runs::S0RunSpec;
use crate::reports::stats;

/// One S0 run as the journal has it.
#[derive(Debug, Clone, PartialEq)]
pub struct S0RunResult {
    /// The run.
    pub spec: S0RunSpec,
    /// Its trials in trial order, once each.
    pub records: Vec<TrialRecord>,
}

impl S0RunResult {
    /// The verdict of the last trial, if it ended the run.
    pub fn verdict(&self) -> Option<Verdict> {
        self.records.last().and_then(|r| r.decision.verdict())
    }
}

/// Every planned S0 run with its journaled trials (a run with none has an empty list).
pub fn results(plan: &[S0RunSpec], events: &[Event]) -> Vec<S0RunResult> {
    let mut by_run: BTreeMap<&str, BTreeMap<u32, TrialRecord>> = BTreeMap::new();
    for ev in events {
        if let Event::Trial { run_id, record, .. } = ev {
            by_run
                .entry(run_id)
                .or_default()
                .entry(record.trial)
                .or_insert(*record);
        }
    }
    plan.iter()
        .map(|spec| S0RunResult {
            spec: spec.clone(),
            records: by_run
                .get(spec.run_id.as_str())
                .map(|m| m.values().copied().collect())
                .unwrap_or_default(),
        })
        .collect()
}

/// One object × method of the grid, over its seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// The object.
    pub object: ObjectKind,
    /// The method with its parameter (`M4 Γ=100`).
    pub method: String,
    /// Γ for M4 cells (the impulsiveness sweep's x axis).
    pub gamma: Option<f64>,
    /// Runs planned.
    pub runs: usize,
    /// Trials to the decision of each run that decided.
    pub trials: Vec<f64>,
    /// Runs judged graspable.
    pub graspable: usize,
    /// Runs that reached the frustration limit.
    pub not_graspable: usize,
    /// Runs that dropped every pair.
    pub exhausted: usize,
    /// Decided runs whose verdict contradicts the object's truth.
    pub wrong: usize,
}

impl Cell {
    /// Runs with a verdict.
    pub fn decided(&self) -> usize {
        self.graspable + self.not_graspable + self.exhausted
    }

    /// Wrong decisions per decided run (None: no run decided, or no truth for the object).
    pub fn wrong_rate(&self) -> Option<f64> {
        (self.decided() > 0).then(|| self.wrong as f64 / self.decided() as f64)
    }
}

/// The cells in plan order (objects, then methods).
pub fn cells(results: &[S0RunResult], g: &GraspabilitySettings) -> Vec<Cell> {
    let mut cells: Vec<Cell> = Vec::new();
    for r in results {
        let method = method_label(&r.spec.method);
        let i = match cells
            .iter()
            .position(|c| c.object == r.spec.object && c.method == method)
        {
            Some(i) => i,
            None => {
                cells.push(Cell {
                    object: r.spec.object,
                    method,
                    gamma: match r.spec.method {
                        Method::M4 { gamma } => Some(gamma),
                        _ => None,
                    },
                    runs: 0,
                    trials: Vec::new(),
                    graspable: 0,
                    not_graspable: 0,
                    exhausted: 0,
                    wrong: 0,
                });
                cells.len() - 1
            }
        };
        let c = &mut cells[i];
        c.runs += 1;
        let Some(verdict) = r.verdict() else { continue };
        c.trials.push(r.records.len() as f64);
        match verdict {
            Verdict::Graspable => c.graspable += 1,
            Verdict::NotGraspable => c.not_graspable += 1,
            Verdict::Exhausted => c.exhausted += 1,
        }
        if g.truth(r.spec.object)
            .is_some_and(|t| t != verdict.is_graspable())
        {
            c.wrong += 1;
        }
    }
    cells
}

fn num(v: Option<f64>) -> String {
    v.map_or_else(String::new, |x| format!("{x}"))
}

/// `summary.csv`: one row per object × method.
pub fn summary_csv(cells: &[Cell]) -> String {
    let mut out = String::from(
        "object,method,runs,decided,trials_median,trials_q1,trials_q3,trials_mean,graspable,not_graspable,exhausted,wrong,wrong_rate,wrong_ci95_low,wrong_ci95_high\n",
    );
    for c in cells {
        let ci = stats::wilson95(c.wrong, c.decided());
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            c.object.name(),
            c.method,
            c.runs,
            c.decided(),
            num(stats::median(&c.trials)),
            num(stats::quantile(&c.trials, 0.25)),
            num(stats::quantile(&c.trials, 0.75)),
            num(stats::mean(&c.trials)),
            c.graspable,
            c.not_graspable,
            c.exhausted,
            c.wrong,
            num(c.wrong_rate()),
            num(ci.map(|x| x.0)),
            num(ci.map(|x| x.1)),
        );
    }
    out
}

/// `trials.csv`: every journaled trial of every run, with its run's setting.
pub fn trials_csv(results: &[S0RunResult]) -> String {
    let mut out = String::from(
        "run_id,object,method,seed_index,trial,seed,pair,slide_cm,approach,success,ov_cm,f,leak,tau,expectancy,tolerance,decision\n",
    );
    for r in results {
        for t in &r.records {
            let decision = serde_json::to_value(t.decision)
                .ok()
                .and_then(|v| v.as_str().map(str::to_owned))
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                r.spec.run_id,
                r.spec.object.name(),
                method_label(&r.spec.method),
                r.spec.seed_index,
                t.trial,
                t.seed,
                t.pair,
                t.slide_cm,
                t.approach,
                t.success,
                t.ov_cm,
                t.f,
                t.leak,
                num(t.tau),
                t.expectancy,
                t.tolerance,
                decision,
            );
        }
    }
    out
}

/// The terminal table: per object × method, trials to a decision and the decisions.
pub fn terminal_table(cells: &[Cell]) -> String {
    let mut out = format!(
        "{:<6} {:<12} {:>5} {:>9} {:>13} {:>9} {:>9} {:>9} {:>7}\n",
        "object", "method", "runs", "trials", "IQR", "graspable", "not", "exhausted", "wrong"
    );
    for c in cells {
        let iqr = match (
            stats::quantile(&c.trials, 0.25),
            stats::quantile(&c.trials, 0.75),
        ) {
            (Some(a), Some(b)) => format!("{a:.0}–{b:.0}"),
            _ => "–".into(),
        };
        let _ = writeln!(
            out,
            "{:<6} {:<12} {:>5} {:>9} {:>13} {:>9} {:>9} {:>9} {:>7}",
            c.object.name(),
            c.method,
            c.runs,
            stats::median(&c.trials).map_or("–".into(), |m| format!("{m:.1}")),
            iqr,
            c.graspable,
            c.not_graspable,
            c.exhausted,
            c.wrong_rate()
                .map_or("–".into(), |w| format!("{:.0} %", 100.0 * w)),
        );
    }
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use temper_graspability::Decision;
    use temper_protocol::grasp::Approach;

    fn spec(i: usize, object: ObjectKind, method: Method) -> S0RunSpec {
        S0RunSpec {
            index: i,
            run_id: format!("r{i}"),
            object,
            method,
            seed_index: i as u32,
            run_seed: 1,
        }
    }

    /// A trial event of run `run` on rig0, for the reports' tests.
    pub(crate) fn trial(run: &str, trial: u32, success: bool, decision: Decision) -> Event {
        Event::Trial {
            rig: "rig0".into(),
            run_id: run.into(),
            record: TrialRecord {
                trial,
                seed: 3,
                pair: 0,
                slide_cm: 0,
                approach: Approach::TopDown,
                success,
                ov_cm: 0.5,
                f: 0.6,
                leak: 1.0,
                tau: Some(1.0),
                expectancy: 0.5,
                tolerance: 0.6,
                decision,
            },
        }
    }

    #[test]
    fn cells_count_verdicts_trials_and_wrong_decisions_against_the_truth() {
        let plan = [
            spec(0, ObjectKind::Ball, Method::M3),
            spec(1, ObjectKind::Ball, Method::M3),
            spec(2, ObjectKind::Ball, Method::M3),
        ];
        let events = [
            trial("r0", 1, false, Decision::DropPair),
            trial("r0", 2, false, Decision::Exhausted),
            // A duplicate line counts once.
            trial("r0", 2, false, Decision::Exhausted),
            trial("r1", 1, true, Decision::None),
            trial("r1", 2, true, Decision::None),
            trial("r1", 3, true, Decision::Graspable),
            // r2 never decided.
            trial("r2", 1, false, Decision::None),
        ];
        let res = results(&plan, &events);
        assert_eq!(res[0].records.len(), 2);
        let cells = cells(&res, &GraspabilitySettings::default());
        assert_eq!(cells.len(), 1);
        let c = &cells[0];
        assert_eq!(
            (c.runs, c.decided(), c.exhausted, c.graspable),
            (3, 2, 1, 1)
        );
        assert_eq!(c.trials, vec![2.0, 3.0]);
        // The ball is not graspable: the graspable verdict is the one wrong decision.
        assert_eq!((c.wrong, c.wrong_rate()), (1, Some(0.5)));
        let csv = summary_csv(&cells);
        assert!(
            csv.lines()
                .nth(1)
                .unwrap()
                .starts_with("ball,M3,3,2,2.5,2.25,2.75,2.5,1,0,1,1,0.5,"),
            "{csv}"
        );
        assert_eq!(trials_csv(&res).lines().count(), 1 + 2 + 3 + 1);
    }
}
