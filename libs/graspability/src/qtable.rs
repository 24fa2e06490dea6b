//! The S0 Q table, science §3.1 \[I\]: one row per grasp-pair index ρ, one column per action; the
//! update is science §3.1 Eq. 3.

use serde::{Deserialize, Serialize};

use temper_protocol::grasp::{ACTION_COUNT, GraspAction};

/// Q values of one grasp pair, in [`GraspAction::ALL`] order.
pub type QRow = [f64; ACTION_COUNT];

/// α and γ of Eq. 3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Learning {
    /// α, the learning rate.
    pub alpha: f64,
    /// γ, the discount factor.
    pub gamma: f64,
}

/// What follows the trial being learned from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Next {
    /// The run goes on with this pair (the same one, or the next queued one after a drop).
    Pair(usize),
    /// The trial ended the run: no bootstrap term (science §3.1).
    Terminal,
}

/// The S0 Q table: n grasp pairs × 6 actions (slide × approach) of action values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct PairQTable {
    rows: Vec<QRow>,
}

impl PairQTable {
    /// The table for `pairs` pairs with every value at `q0` (science §3.1: Q₀ = 0).
    pub fn new(pairs: usize, q0: f64) -> Self {
        Self {
            rows: vec![[q0; ACTION_COUNT]; pairs],
        }
    }

    /// Number of pairs (rows).
    pub fn pairs(&self) -> usize {
        self.rows.len()
    }

    /// The row of pair `s`, if it exists.
    pub fn row(&self, s: usize) -> Option<&QRow> {
        self.rows.get(s)
    }

    /// Every row, indexed by pair.
    pub fn rows(&self) -> &[QRow] {
        &self.rows
    }

    /// Q(s, a), if pair `s` exists.
    pub fn get(&self, s: usize, a: GraspAction) -> Option<f64> {
        self.rows.get(s).map(|r| r[a.index()])
    }

    /// Sets Q(s, a); false if pair `s` does not exist.
    pub fn set(&mut self, s: usize, a: GraspAction, q: f64) -> bool {
        match self.rows.get_mut(s) {
            Some(r) => {
                r[a.index()] = q;
                true
            }
            None => false,
        }
    }

    /// max over a of Q(s, a), if pair `s` exists.
    pub fn max(&self, s: usize) -> Option<f64> {
        self.rows
            .get(s)
            .map(|r| r.iter().copied().fold(f64::NEG_INFINITY, f64::max))
    }

    /// science §3.1 Eq. 3: `Q(s,a) ← Q(s,a) + α[R + γ·max_a' Q(s',a') − Q(s,a)]`, without the γ
    /// term when the trial was terminal. Returns the new Q(s, a), or `None` (and changes nothing)
    /// if `s` or `s'` is not a pair of this table.
    pub fn update(
        &mut self,
        s: usize,
        a: GraspAction,
        r: f64,
        next: Next,
        p: Learning,
    ) -> Option<f64> {
        let bootstrap = match next {
            Next::Pair(s2) => p.gamma * self.max(s2)?,
            Next::Terminal => 0.0,
        };
        let q = self.rows.get_mut(s)?.get_mut(a.index())?;
        *q += p.alpha * (r + bootstrap - *q);
        Some(*q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use temper_protocol::grasp::Approach;

    const P: Learning = Learning {
        alpha: 0.1,
        gamma: 0.9,
    };

    fn act(slide: u8, w: Approach) -> GraspAction {
        GraspAction::new(slide, w).unwrap()
    }

    #[test]
    fn starts_at_q0_with_one_row_per_pair() {
        let q = PairQTable::new(92, 0.0);
        assert_eq!(q.pairs(), 92);
        assert!(q.rows().iter().flatten().all(|&v| v == 0.0));
        assert_eq!(q.row(92), None);
    }

    #[test]
    fn eq3_bootstraps_from_the_next_pairs_best_value() {
        let mut q = PairQTable::new(3, 0.0);
        let a = act(1, Approach::Side);
        q.set(0, a, 2.0);
        q.set(2, act(0, Approach::TopDown), 5.0);
        q.set(2, act(2, Approach::Side), -4.0);
        // 2 + 0.1·(10 + 0.9·5 − 2) = 3.25
        let v = q.update(0, a, 10.0, Next::Pair(2), P).unwrap();
        assert!((v - 3.25).abs() < 1e-12, "{v}");
        assert_eq!(q.get(0, a), Some(v));
        // The same pair as s': a failure (R_min = 0.1) bootstraps from its own row.
        // 3.25 + 0.1·(0.1 + 0.9·3.25 − 3.25) = 3.25 + 0.1·(−0.225) = 3.2275
        let v = q.update(0, a, 0.1, Next::Pair(0), P).unwrap();
        assert!((v - 3.2275).abs() < 1e-12, "{v}");
        assert_eq!(q.get(2, act(0, Approach::TopDown)), Some(5.0));
        assert_eq!(q.get(1, a), Some(0.0));
    }

    #[test]
    fn a_terminal_trial_does_not_bootstrap() {
        let mut q = PairQTable::new(2, 0.0);
        let a = act(0, Approach::TopDown);
        q.set(1, a, 100.0);
        q.set(0, a, 2.0);
        // 2 + 0.1·(10 − 2) = 2.8
        let v = q.update(0, a, 10.0, Next::Terminal, P).unwrap();
        assert!((v - 2.8).abs() < 1e-12, "{v}");
    }

    #[test]
    fn unknown_pairs_change_nothing() {
        let mut q = PairQTable::new(2, 0.0);
        let a = act(0, Approach::Side);
        assert_eq!(q.update(5, a, 10.0, Next::Terminal, P), None);
        assert_eq!(q.update(0, a, 10.0, Next::Pair(7), P), None);
        assert_eq!(q, PairQTable::new(2, 0.0));
        assert!(!q.set(2, a, 1.0));
    }
}
