//! The order in which an object's pairs are tried, science §3.1 \[I\]: a seeded random permutation.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A permutation of `0..n` by Fisher–Yates on ChaCha8Rng seeded with `seed` (written out here,
/// not `SliceRandom::shuffle`, so the order is ours to keep stable).
pub fn permutation(n: usize, seed: u64) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        order.swap(i, j);
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seeded_permutation_of_every_pair() {
        let p = permutation(92, 3);
        let mut sorted = p.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..92).collect::<Vec<_>>());
        assert_eq!(p, permutation(92, 3));
        assert_ne!(p, permutation(92, 4));
        assert_ne!(p, (0..92).collect::<Vec<_>>());
        assert!(permutation(0, 1).is_empty());
        assert_eq!(permutation(1, 1), vec![0]);
    }
}
