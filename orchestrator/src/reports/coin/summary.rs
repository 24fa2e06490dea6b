//! Turning journaled episodes into per-run summaries and `summary.csv`.
//!
//! Only learning results go in: no times of day, pids or rig names, so the same experiment
//! file gives a byte-identical `summary.csv` whatever the schedule.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use temper_protocol::control::{CoinEnding, EpisodeRecord, Phase};

use crate::record::journal::Event;
use crate::record::runs::RunSpec;
use crate::reports::stats::{self, Trend};

/// The paper's force-monitoring baseline: 1200 single-count movements per finger
/// (science §4.6, Fig 9).
pub const BASELINE_MOVEMENTS: u32 = 2400;
/// The baseline's grasp time, s (S1: 24 s).
pub const BASELINE_GRASP_TIME_S: f64 = 24.0;

/// One run's results.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// The run.
    pub spec: RunSpec,
    /// Training returns in episode order (skipped episodes excluded).
    pub returns: Vec<f64>,
    /// Training episodes skipped (no coin seen at the start).
    pub skipped: u32,
    /// Fraction of training episodes that picked the coin.
    pub train_pick_rate: f64,
    /// OLS trend of the training return.
    pub trend: Option<Trend>,
    /// Greedy episodes run.
    pub greedy: Vec<EpisodeRecord>,
}

impl RunSummary {
    /// Mean of the first or last `k` training returns.
    pub fn window_mean(&self, k: usize, last: bool) -> f64 {
        let k = k.min(self.returns.len());
        let w = if last {
            &self.returns[self.returns.len() - k..]
        } else {
            &self.returns[..k]
        };
        stats::mean(w).unwrap_or(f64::NAN)
    }

    /// Greedy episodes that closed the gripper.
    pub fn greedy_closed(&self) -> usize {
        self.greedy
            .iter()
            .filter(|r| {
                matches!(
                    r.ending,
                    CoinEnding::ClosedCoinGone | CoinEnding::ClosedCoinThere
                )
            })
            .count()
    }

    /// Greedy episodes that picked the coin.
    pub fn greedy_picked(&self) -> usize {
        self.greedy.iter().filter(|r| picked(r.ending)).count()
    }

    /// Mean actions of the greedy policy.
    pub fn greedy_mean_actions(&self) -> f64 {
        stats::mean(
            &self
                .greedy
                .iter()
                .map(|r| f64::from(r.actions))
                .collect::<Vec<_>>(),
        )
        .unwrap_or(f64::NAN)
    }

    /// Mean simulated grasp time of the greedy policy, s.
    pub fn greedy_mean_time_s(&self) -> f64 {
        stats::mean(
            &self
                .greedy
                .iter()
                .map(|r| r.grasp_time_s)
                .collect::<Vec<_>>(),
        )
        .unwrap_or(f64::NAN)
    }

    /// Largest number of actions the greedy policy took.
    pub fn greedy_max_actions(&self) -> u32 {
        self.greedy.iter().map(|r| r.actions).max().unwrap_or(0)
    }
}

fn picked(e: CoinEnding) -> bool {
    matches!(e, CoinEnding::ClosedCoinGone | CoinEnding::OpenCoinGone)
}

/// Summarises every planned run from the journal's episodes (records keyed by run and phase,
/// ordered by episode index, so arrival order does not matter).
pub fn summarise(runs: &[RunSpec], events: &[Event]) -> Vec<RunSummary> {
    let mut by_run: BTreeMap<&str, BTreeMap<(u8, u32), &EpisodeRecord>> = BTreeMap::new();
    for ev in events {
        if let Event::Episode { record, .. } = ev {
            let phase = match record.phase {
                Phase::Train => 0,
                Phase::Greedy => 1,
            };
            by_run
                .entry(&record.run_id)
                .or_default()
                .insert((phase, record.episode), record);
        }
    }
    runs.iter()
        .map(|spec| {
            let recs = by_run.remove(spec.run_id.as_str()).unwrap_or_default();
            let train: Vec<&EpisodeRecord> = recs
                .iter()
                .filter(|(k, _)| k.0 == 0)
                .map(|(_, r)| *r)
                .collect();
            let counted: Vec<&&EpisodeRecord> = train
                .iter()
                .filter(|r| r.ending != CoinEnding::Skipped)
                .collect();
            let returns: Vec<f64> = counted.iter().map(|r| r.episode_return).collect();
            let picks = counted.iter().filter(|r| picked(r.ending)).count();
            RunSummary {
                spec: spec.clone(),
                trend: stats::trend(&returns),
                train_pick_rate: if counted.is_empty() {
                    f64::NAN
                } else {
                    picks as f64 / counted.len() as f64
                },
                skipped: (train.len() - counted.len()) as u32,
                returns,
                greedy: recs
                    .iter()
                    .filter(|(k, _)| k.0 == 1)
                    .map(|(_, r)| (*r).clone())
                    .collect(),
            }
        })
        .collect()
}

/// The `summary.csv` text: one row per run, in the experiment's canonical order.
pub fn summary_csv(summaries: &[RunSummary]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "run_id",
        "epsilon",
        "seed_index",
        "train_episodes",
        "skipped",
        "mean_return",
        "first100_mean_return",
        "last100_mean_return",
        "train_pick_rate",
        "return_slope",
        "return_slope_p",
        "trend_at_95",
        "greedy_episodes",
        "greedy_closed",
        "greedy_picked",
        "greedy_mean_actions",
        "greedy_max_actions",
        "greedy_mean_grasp_time_s",
    ])
    .expect("writing to memory");
    for s in summaries {
        let (slope, p, trend) = match s.trend {
            Some(t) => (
                format!("{:.6}", t.slope),
                format!("{:.4}", t.p_value),
                t.significant(0.05).to_string(),
            ),
            None => (String::new(), String::new(), String::new()),
        };
        w.write_record([
            s.spec.run_id.clone(),
            format!("{}", s.spec.epsilon),
            s.spec.seed_index.to_string(),
            s.returns.len().to_string(),
            s.skipped.to_string(),
            format!("{:.4}", stats::mean(&s.returns).unwrap_or(f64::NAN)),
            format!("{:.4}", s.window_mean(100, false)),
            format!("{:.4}", s.window_mean(100, true)),
            format!("{:.4}", s.train_pick_rate),
            slope,
            p,
            trend,
            s.greedy.len().to_string(),
            s.greedy_closed().to_string(),
            s.greedy_picked().to_string(),
            format!("{:.2}", s.greedy_mean_actions()),
            s.greedy_max_actions().to_string(),
            format!("{:.3}", s.greedy_mean_time_s()),
        ])
        .expect("writing to memory");
    }
    String::from_utf8(w.into_inner().expect("flushing to memory")).expect("csv is UTF-8")
}

/// A plain-text table of the summaries for the terminal.
pub fn terminal_table(summaries: &[RunSummary]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<17} {:>5} {:>4} {:>8} {:>12} {:>11} {:>10} {:>13} {:>11}",
        "run",
        "ε",
        "seed",
        "episodes",
        "mean return",
        "last 100",
        "picked %",
        "greedy acts",
        "greedy time"
    );
    for s in summaries {
        let _ = writeln!(
            out,
            "{:<17} {:>5} {:>4} {:>8} {:>12.2} {:>11.2} {:>10.1} {:>13.1} {:>10.2}s",
            s.spec.run_id,
            s.spec.epsilon,
            s.spec.seed_index,
            s.returns.len(),
            stats::mean(&s.returns).unwrap_or(f64::NAN),
            s.window_mean(100, true),
            100.0 * s.train_pick_rate,
            s.greedy_mean_actions(),
            s.greedy_mean_time_s(),
        );
    }
    out
}
