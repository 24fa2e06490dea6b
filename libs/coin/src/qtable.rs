//! The S1 Q table (625 states × 3 actions) and its update, science §4.2 Eq. 1.

use serde::{Deserialize, Serialize};
use temper_protocol::gripper::FingerAction;

use crate::state::{STATE_COUNT, State};

/// Actions per state (science §4.2 Table I).
pub const ACTION_COUNT: usize = FingerAction::ALL.len();

/// The index of an action in a Q row (its Table I number).
pub fn action_index(a: FingerAction) -> usize {
    a as usize
}

/// Q values of one state, in Table I order.
pub type QRow = [f64; ACTION_COUNT];

/// What follows the step being learned from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Next {
    /// The episode goes on in this state: bootstrap from its best Q value.
    State(State),
    /// The step ended the episode: no bootstrap (science §4.2 Eq. 1 at a terminal step).
    Terminal,
}

/// The learning-rate and discount of Eq. 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Learning {
    /// α, the learning rate.
    pub alpha: f64,
    /// γ, the discount factor.
    pub gamma: f64,
}

/// The S1 Q table: 625 finger states × 3 finger actions of action values, all starting at
/// Q₀ = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<QRow>", into = "Vec<QRow>")]
pub struct CoinQTable {
    rows: Box<[QRow]>,
}

/// A checkpointed table that is not a Q table of the S1 state space.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum QTableError {
    /// Not one row per state.
    #[error("Q has {0} rows, not {STATE_COUNT}")]
    Rows(usize),
    /// A value that is NaN or infinite.
    #[error("Q row {0} holds a value that is not finite")]
    NotFinite(usize),
}

impl TryFrom<Vec<QRow>> for CoinQTable {
    type Error = QTableError;
    /// A checkpointed table: exactly one row per state, every value finite.
    fn try_from(rows: Vec<QRow>) -> Result<Self, QTableError> {
        if rows.len() != STATE_COUNT {
            return Err(QTableError::Rows(rows.len()));
        }
        if let Some(i) = rows.iter().position(|r| r.iter().any(|q| !q.is_finite())) {
            return Err(QTableError::NotFinite(i));
        }
        Ok(Self {
            rows: rows.into_boxed_slice(),
        })
    }
}

impl From<CoinQTable> for Vec<QRow> {
    fn from(q: CoinQTable) -> Self {
        q.rows.into_vec()
    }
}

impl Default for CoinQTable {
    fn default() -> Self {
        Self::new()
    }
}

impl CoinQTable {
    /// The table with every value at 0.
    pub fn new() -> Self {
        Self {
            rows: vec![[0.0; ACTION_COUNT]; STATE_COUNT].into_boxed_slice(),
        }
    }

    /// The Q values of state `s`.
    pub fn row(&self, s: State) -> &QRow {
        &self.rows[s.index()]
    }

    /// Q(s, a).
    pub fn get(&self, s: State, a: FingerAction) -> f64 {
        self.rows[s.index()][action_index(a)]
    }

    /// max over a of Q(s, a).
    pub fn max(&self, s: State) -> f64 {
        self.row(s)
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Learns from one step, science §4.2 Eq. 1: `Q ← (1−α)Q + α(r + γ·max Q(s'))`, and
    /// `Q ← (1−α)Q + α·r` when the step was terminal. Returns the new Q(s, a).
    pub fn update(&mut self, s: State, a: FingerAction, r: f64, next: Next, p: Learning) -> f64 {
        let target = match next {
            Next::State(s2) => r + p.gamma * self.max(s2),
            Next::Terminal => r,
        };
        let q = &mut self.rows[s.index()][action_index(a)];
        *q = (1.0 - p.alpha) * *q + p.alpha * target;
        *q
    }

    /// Sets Q(s, a) (for checkpoints restored from elsewhere and for tests).
    pub fn set(&mut self, s: State, a: FingerAction, q: f64) {
        self.rows[s.index()][action_index(a)] = q;
    }

    /// Every row, indexed by state.
    pub fn rows(&self) -> &[QRow] {
        &self.rows
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: Learning = Learning {
        alpha: 0.3,
        gamma: 0.7,
    };

    fn st(i1: u8, i2: u8) -> State {
        State::from_steps(i1, i2).unwrap()
    }

    #[test]
    fn starts_at_zero_with_625_rows() {
        let q = CoinQTable::new();
        assert_eq!(q.rows().len(), 625);
        assert!(q.rows().iter().flatten().all(|&v| v == 0.0));
    }

    #[test]
    fn eq1_bootstraps_from_the_best_next_value() {
        let mut q = CoinQTable::new();
        let (s, s2) = (st(2, 3), st(3, 3));
        q.set(s, FingerAction::CloseFinger1, 2.0);
        q.set(s2, FingerAction::CloseFinger2, 5.0);
        q.set(s2, FingerAction::CloseBoth, -4.0);
        let v = q.update(s, FingerAction::CloseFinger1, -1.0, Next::State(s2), P);
        // 0.7·2 + 0.3·(−1 + 0.7·5) = 1.4 + 0.75
        assert!((v - 2.15).abs() < 1e-12, "{v}");
        assert_eq!(q.get(s, FingerAction::CloseFinger1), v);
        // Other entries are untouched.
        assert_eq!(q.get(s, FingerAction::CloseFinger2), 0.0);
        assert_eq!(q.get(s2, FingerAction::CloseFinger2), 5.0);
    }

    #[test]
    fn terminal_step_does_not_bootstrap() {
        let mut q = CoinQTable::new();
        let s = st(24, 24);
        // A large value elsewhere must not leak in.
        q.set(st(0, 0), FingerAction::CloseBoth, 100.0);
        let v = q.update(s, FingerAction::CloseBoth, 20.0, Next::Terminal, P);
        assert!((v - 6.0).abs() < 1e-12, "{v}");
        let v = q.update(s, FingerAction::CloseBoth, -41.0, Next::Terminal, P);
        // 0.7·6 + 0.3·(−41) = 4.2 − 12.3
        assert!((v - (-8.1)).abs() < 1e-12, "{v}");
    }

    #[test]
    fn max_of_a_row_with_negative_values() {
        let mut q = CoinQTable::new();
        let s = st(1, 1);
        for (a, v) in FingerAction::ALL.into_iter().zip([-3.0, -1.5, -2.0]) {
            q.set(s, a, v);
        }
        assert_eq!(q.max(s), -1.5);
    }
}
