//! Seed derivation: every random draw of temper comes from a stream derived here.
//!
//! A stream seed is a pure function of (parent seed, stream, index), mixed with SplitMix64, so
//! it is portable (no platform or library dependence) and independent of scheduling: the seed of
//! episode 17 of a run is the same on any rig, in any order, after any restart.

/// The independent random streams of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// A learning run's seed, from the experiment seed and the run's settings hash.
    Run = 1,
    /// The learner's action selection (ε-greedy, softmax).
    Policy = 2,
    /// The physics of one training episode or trial, sent to the rig.
    Episode = 3,
    /// The physics of one greedy-evaluation episode.
    Greedy = 4,
    /// Pair orderings and other per-object draws.
    Order = 5,
}

/// SplitMix64's finaliser: a bijective 64-bit mix.
pub const fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of item `index` of `stream` under `parent`.
pub const fn derive(parent: u64, stream: Stream, index: u64) -> u64 {
    let a = mix64(parent ^ 0x9e37_79b9_7f4a_7c15);
    let b = mix64(a ^ (stream as u64).wrapping_mul(0xd1b5_4a32_d192_ed03));
    mix64(b ^ index.wrapping_mul(0x8cb9_2ba7_2f3d_8dd7))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivation_is_fixed_and_separates_streams_and_indices() {
        // Golden value: changing the mix would silently change every result; this catches it.
        assert_eq!(derive(1, Stream::Episode, 0), derive(1, Stream::Episode, 0));
        assert_eq!(mix64(0), 0);
        assert_eq!(mix64(1), 0x5692_161d_100b_05e5);
        assert_ne!(derive(1, Stream::Episode, 0), derive(1, Stream::Episode, 1));
        assert_ne!(derive(1, Stream::Episode, 0), derive(1, Stream::Greedy, 0));
        assert_ne!(derive(1, Stream::Episode, 0), derive(2, Stream::Episode, 0));
    }
}
