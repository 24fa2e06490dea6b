//! ε-greedy action selection, science §4.2 Eq. 2, with ties broken uniformly at random.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use temper_protocol::gripper::FingerAction;

use crate::qtable::{ACTION_COUNT, QRow};

/// science §4.2 Eq. 2: with probability ε a uniformly random action, otherwise a greedy one.
/// ε = 1 is the paper's uniform random policy; ε = 0 is purely greedy.
///
/// Exactly one uniform draw decides exploration on every call, so the random stream of a run
/// does not depend on ε's value.
pub fn eps_greedy(row: &QRow, epsilon: f64, rng: &mut ChaCha8Rng) -> FingerAction {
    if rng.random::<f64>() < epsilon {
        uniform(rng)
    } else {
        greedy(row, rng)
    }
}

/// A uniformly random Table I action.
pub fn uniform(rng: &mut ChaCha8Rng) -> FingerAction {
    FingerAction::ALL[rng.random_range(0..ACTION_COUNT)]
}

/// An action of highest Q, ties broken uniformly at random (Q₀ = 0 makes ties common early).
pub fn greedy(row: &QRow, rng: &mut ChaCha8Rng) -> FingerAction {
    greedy_among(row, [true; ACTION_COUNT], rng)
}

/// An action of highest Q among the `allowed` ones, ties broken uniformly at random; with
/// nothing allowed, among all.
pub fn greedy_among(
    row: &QRow,
    allowed: [bool; ACTION_COUNT],
    rng: &mut ChaCha8Rng,
) -> FingerAction {
    let allowed = if allowed.contains(&true) {
        allowed
    } else {
        [true; ACTION_COUNT]
    };
    let best = row
        .iter()
        .zip(allowed)
        .filter(|(_, ok)| *ok)
        .map(|(q, _)| *q)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut ties = [FingerAction::CloseFinger1; ACTION_COUNT];
    let mut n = 0;
    for ((a, &q), ok) in FingerAction::ALL.into_iter().zip(row).zip(allowed) {
        if ok && q == best {
            ties[n] = a;
            n += 1;
        }
    }
    match n {
        // Only a NaN row has no maximum; Q values stay finite, but never panic on it.
        0 => uniform(rng),
        1 => ties[0],
        _ => ties[rng.random_range(0..n)],
    }
}

/// The actions that move at least one finger that is not closed. An action that moves only
/// closed fingers cannot change the state (the driver clamps it), so a frozen greedy policy
/// that picked it would repeat it until the epoch limit.
pub fn effective_actions(closed: [bool; 2]) -> [bool; ACTION_COUNT] {
    FingerAction::ALL.map(|a| a.moves().iter().zip(closed).any(|(m, c)| *m && !c))
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    const DRAWS: usize = 30_000;

    fn counts(mut pick: impl FnMut(&mut ChaCha8Rng) -> FingerAction) -> [usize; 3] {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut c = [0; 3];
        for _ in 0..DRAWS {
            c[pick(&mut rng) as usize] += 1;
        }
        c
    }

    fn share(c: usize) -> f64 {
        c as f64 / DRAWS as f64
    }

    #[test]
    fn epsilon_one_is_uniform_whatever_the_q_values() {
        let row = [10.0, -5.0, 0.0];
        let c = counts(|rng| eps_greedy(&row, 1.0, rng));
        for n in c {
            assert!((share(n) - 1.0 / 3.0).abs() < 0.015, "{c:?}");
        }
    }

    #[test]
    fn epsilon_zero_always_takes_the_unique_best() {
        let row = [-1.0, 3.0, 2.9];
        let c = counts(|rng| eps_greedy(&row, 0.0, rng));
        assert_eq!(c, [0, DRAWS, 0]);
    }

    #[test]
    fn ties_are_broken_uniformly_and_only_among_the_best() {
        let row = [1.0, -2.0, 1.0];
        let c = counts(|rng| greedy(&row, rng));
        assert_eq!(c[1], 0);
        assert!((share(c[0]) - 0.5).abs() < 0.015, "{c:?}");
        let all_tied = counts(|rng| greedy(&[0.0; 3], rng));
        for n in all_tied {
            assert!((share(n) - 1.0 / 3.0).abs() < 0.015, "{all_tied:?}");
        }
    }

    #[test]
    fn epsilon_point_three_explores_thirty_percent_of_the_time() {
        // The best action is chosen with 0.7 + 0.3/3 = 0.8, each other with 0.1.
        let row = [0.0, 0.0, 1.0];
        let c = counts(|rng| eps_greedy(&row, 0.3, rng));
        assert!((share(c[2]) - 0.8).abs() < 0.015, "{c:?}");
        assert!((share(c[0]) - 0.1).abs() < 0.015, "{c:?}");
    }

    #[test]
    fn same_seed_same_choices() {
        let row = [0.0; 3];
        let mut a = ChaCha8Rng::seed_from_u64(42);
        let mut b = ChaCha8Rng::seed_from_u64(42);
        for _ in 0..200 {
            assert_eq!(eps_greedy(&row, 0.3, &mut a), eps_greedy(&row, 0.3, &mut b));
        }
    }

    #[test]
    fn a_nan_row_still_yields_an_action() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let _ = greedy(&[f64::NAN; 3], &mut rng);
    }

    #[test]
    fn futile_actions_are_those_moving_only_closed_fingers() {
        assert_eq!(effective_actions([false, false]), [true, true, true]);
        assert_eq!(effective_actions([true, false]), [false, true, true]);
        assert_eq!(effective_actions([false, true]), [true, false, true]);
        assert_eq!(effective_actions([true, true]), [false, false, false]);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let row = [5.0, 1.0, 2.0];
        assert_eq!(
            greedy_among(&row, [false, true, true], &mut rng),
            FingerAction::CloseBoth
        );
        assert_eq!(
            greedy_among(&row, [false, false, false], &mut rng),
            FingerAction::CloseFinger1
        );
    }
}
