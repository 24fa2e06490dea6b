//! `[coin]`: S1's grid, every ε × every seed one learning run. Its defaults are science §4.2 Table
//! V, as temper-coin defines them once.

use serde::{Deserialize, Serialize};
use temper_coin::table_v;

use super::Invalid;

/// The S1 grid: every ε × every seed is one learning run (science §4.2 Table V defaults).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CoinSettings {
    /// Training episodes per run \[S\] 500.
    pub episodes: u32,
    /// Epoch limit per episode \[S\] 50.
    pub epochs: u32,
    /// Learning rate α \[S\] 0.3.
    pub alpha: f64,
    /// Discount γ \[S\] 0.7.
    pub gamma: f64,
    /// Exploration rates ε to sweep \[S\] 0.3; 1.0 = the paper's uniform random runs.
    pub epsilon: Vec<f64>,
    /// Seeds per setting.
    pub seeds: u32,
    /// Greedy evaluation episodes after training \[I\] (Fig 9).
    pub greedy_episodes: u32,
    /// Spin budget of the learner's receive, µs (0 = block at once).
    pub spin_us: u64,
}

impl Default for CoinSettings {
    fn default() -> Self {
        Self {
            episodes: table_v::EPISODES,
            epochs: table_v::EPOCHS,
            alpha: table_v::ALPHA,
            gamma: table_v::GAMMA,
            epsilon: vec![table_v::EPSILON],
            seeds: 1,
            greedy_episodes: temper_coin::GREEDY_EPISODES,
            spin_us: 0,
        }
    }
}

impl CoinSettings {
    /// Checks every value's range; the message names the field.
    pub fn validate(&self) -> Result<(), Invalid> {
        let bad = |problem: String| Err(Invalid::section("coin", problem));
        if self.episodes == 0 {
            return bad("`episodes` must be at least 1".into());
        }
        if self.epochs == 0 {
            return bad("`epochs` must be at least 1".into());
        }
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return bad(format!("`alpha` = {} must be in (0, 1]", self.alpha));
        }
        if !(0.0..1.0).contains(&self.gamma) {
            return bad(format!("`gamma` = {} must be in [0, 1)", self.gamma));
        }
        if self.epsilon.is_empty() {
            return bad("`epsilon` needs at least one value".into());
        }
        if let Some(e) = self.epsilon.iter().find(|e| !(0.0..=1.0).contains(*e)) {
            return bad(format!("`epsilon` value {e} must be in [0, 1]"));
        }
        if self.seeds == 0 {
            return bad("`seeds` must be at least 1".into());
        }
        Ok(())
    }
}
