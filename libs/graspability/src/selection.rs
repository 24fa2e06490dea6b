//! Action selection, science §3.2: ε-greedy (M1) and softmax (M2; M3/M4 with
//! τ = τ(f)).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::qtable::QRow;
use temper_protocol::grasp::{ACTION_COUNT, GraspAction};

/// The selection rule of one trial, with its parameter for that trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Policy {
    /// M1: with probability ε a uniform action, else a greedy one (ties uniform).
    EpsilonGreedy {
        /// ε.
        epsilon: f64,
    },
    /// M2–M4, science §3.2 Eq. 4: P(a) = e^{Q(a)/τ} / Σ e^{Q(b)/τ}.
    Softmax {
        /// τ (fixed for M2, τ(f) for M3/M4).
        tau: f64,
    },
}

impl Policy {
    /// The probability of each action under this rule.
    pub fn probabilities(&self, row: &QRow) -> [f64; ACTION_COUNT] {
        match *self {
            Self::EpsilonGreedy { epsilon } => eps_greedy_probabilities(row, epsilon),
            Self::Softmax { tau } => softmax(row, tau),
        }
    }

    /// The probability of the greedy action (the literal Eq. 6 expectancy reading).
    pub fn greedy_probability(&self, row: &QRow) -> f64 {
        self.probabilities(row).into_iter().fold(0.0, f64::max)
    }

    /// Draws an action. ε-greedy takes one uniform draw to decide exploration and one more for
    /// the action (or the tie break, if any); softmax takes exactly one draw.
    pub fn select(&self, row: &QRow, rng: &mut ChaCha8Rng) -> GraspAction {
        match *self {
            Self::EpsilonGreedy { epsilon } => {
                if rng.random::<f64>() < epsilon {
                    uniform(rng)
                } else {
                    greedy(row, rng)
                }
            }
            Self::Softmax { tau } => sample(&softmax(row, tau), rng),
        }
    }
}

/// science §3.2 Eq. 4 with the maximum subtracted first, so large Q/τ cannot overflow. A row or τ
/// that gives no finite distribution (NaN, τ ≤ 0) gives the uniform one.
pub fn softmax(row: &QRow, tau: f64) -> [f64; ACTION_COUNT] {
    let max = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let w = row.map(|q| ((q - max) / tau).exp());
    let sum: f64 = w.iter().sum();
    if !(sum.is_finite() && sum > 0.0) || w.iter().any(|x| x.is_nan()) {
        return [1.0 / ACTION_COUNT as f64; ACTION_COUNT];
    }
    w.map(|x| x / sum)
}

/// The actions of highest Q (a mask), for ties broken uniformly.
fn best(row: &QRow) -> [bool; ACTION_COUNT] {
    let max = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mask = row.map(|q| q == max);
    // Only a NaN row has no maximum; Q values stay finite, but never fail on it.
    if mask.contains(&true) {
        mask
    } else {
        [true; ACTION_COUNT]
    }
}

/// ε-greedy's distribution: ε/|A| each, plus (1 − ε)/k for each of the k tied best actions.
pub fn eps_greedy_probabilities(row: &QRow, epsilon: f64) -> [f64; ACTION_COUNT] {
    let mask = best(row);
    let k = mask.iter().filter(|&&b| b).count() as f64;
    mask.map(|b| epsilon / ACTION_COUNT as f64 + if b { (1.0 - epsilon) / k } else { 0.0 })
}

/// A uniformly random action.
pub fn uniform(rng: &mut ChaCha8Rng) -> GraspAction {
    GraspAction::ALL[rng.random_range(0..ACTION_COUNT)]
}

/// An action of highest Q, ties broken uniformly at random (Q₀ = 0 makes ties common).
pub fn greedy(row: &QRow, rng: &mut ChaCha8Rng) -> GraspAction {
    let mask = best(row);
    let mut ties = [0; ACTION_COUNT];
    let mut n = 0;
    for (i, _) in mask.iter().enumerate().filter(|(_, b)| **b) {
        ties[n] = i;
        n += 1;
    }
    let pick = if n == 1 { 0 } else { rng.random_range(0..n) };
    GraspAction::ALL[ties[pick]]
}

/// Draws from a distribution with one uniform draw (inverse CDF).
fn sample(p: &[f64; ACTION_COUNT], rng: &mut ChaCha8Rng) -> GraspAction {
    let u = rng.random::<f64>();
    let mut acc = 0.0;
    let mut last = 0;
    for (i, &pi) in p.iter().enumerate() {
        if pi > 0.0 {
            acc += pi;
            last = i;
            if u < acc {
                return GraspAction::ALL[i];
            }
        }
    }
    // Rounding can leave Σp a hair below u: the last possible action takes the remainder.
    GraspAction::ALL[last]
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    const DRAWS: usize = 60_000;

    fn shares(policy: Policy, row: &QRow) -> [f64; ACTION_COUNT] {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut c = [0usize; ACTION_COUNT];
        for _ in 0..DRAWS {
            c[policy.select(row, &mut rng).index()] += 1;
        }
        c.map(|n| n as f64 / DRAWS as f64)
    }

    fn close(a: &[f64], b: &[f64], tol: f64) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < tol, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn softmax_against_hand_values() {
        // Q = [0, 1, 2, 0, 0, 0], τ = 1: weights 1, e, e², 1, 1, 1.
        let row = [0.0, 1.0, 2.0, 0.0, 0.0, 0.0];
        let e = std::f64::consts::E;
        let z = 4.0 + e + e * e;
        let want = [1.0 / z, e / z, e * e / z, 1.0 / z, 1.0 / z, 1.0 / z];
        close(&softmax(&row, 1.0), &want, 1e-15);
        // 0.0709, 0.1927, 0.5238 by hand (to 1e-4).
        close(&softmax(&row, 1.0)[..3], &[0.0709, 0.1927, 0.5238], 1e-4);
        // τ = 2 halves the exponents: weights 1, e^½, e, 1, 1, 1.
        let h = e.sqrt();
        let z2 = 4.0 + h + e;
        close(&softmax(&row, 2.0)[..3], &[1.0 / z2, h / z2, e / z2], 1e-15);
        // Equal Q: uniform at any τ.
        close(&softmax(&[3.0; 6], 0.1), &[1.0 / 6.0; 6], 1e-15);
    }

    #[test]
    fn softmax_subtracts_the_max_so_huge_values_do_not_overflow() {
        let row = [1000.0, 1000.0, 0.0, 0.0, 0.0, 0.0];
        let p = softmax(&row, 0.1);
        close(&p, &[0.5, 0.5, 0.0, 0.0, 0.0, 0.0], 1e-15);
        assert_eq!(softmax(&[f64::NAN; 6], 1.0), [1.0 / 6.0; 6]);
        assert_eq!(softmax(&row, 0.0), [1.0 / 6.0; 6]);
    }

    #[test]
    fn sampled_softmax_matches_its_probabilities() {
        let row = [0.0, 1.0, 2.0, 0.0, -1.0, 0.5];
        let p = Policy::Softmax { tau: 1.0 };
        close(&shares(p, &row), &p.probabilities(&row), 0.01);
    }

    #[test]
    fn eps_greedy_breaks_ties_uniformly_and_explores_eps() {
        let row = [1.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        let p = Policy::EpsilonGreedy { epsilon: 0.1 };
        // Tied best: 0.1/6 + 0.9/2 each; the others 0.1/6.
        let want = eps_greedy_probabilities(&row, 0.1);
        let (hi, lo) = (0.1 / 6.0 + 0.45, 0.1 / 6.0);
        close(&want, &[hi, lo, hi, lo, lo, lo], 1e-15);
        close(&shares(p, &row), &want, 0.01);
        assert!((p.greedy_probability(&row) - hi).abs() < 1e-15);
        // ε = 0 never leaves the best set.
        let s = shares(Policy::EpsilonGreedy { epsilon: 0.0 }, &row);
        assert_eq!((s[1], s[3], s[4], s[5]), (0.0, 0.0, 0.0, 0.0));
        assert!((s[0] - 0.5).abs() < 0.01, "{s:?}");
    }

    #[test]
    fn same_seed_same_choices() {
        let row = [0.0; 6];
        for p in [
            Policy::EpsilonGreedy { epsilon: 0.1 },
            Policy::Softmax { tau: 0.7 },
        ] {
            let mut a = ChaCha8Rng::seed_from_u64(42);
            let mut b = ChaCha8Rng::seed_from_u64(42);
            for _ in 0..200 {
                assert_eq!(p.select(&row, &mut a), p.select(&row, &mut b));
            }
        }
    }
}
