//! temper-policy-rng: the policy's random stream of both learners (the S1 coin Q-learner and
//! the S0 graspability learner), with a serde form, so a checkpointed learner resumes
//! mid-stream. Pure: no I/O.

#![warn(missing_docs)]

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// ChaCha8Rng seeded with `seed_from_u64(seed)`, serialised as `{seed, word_pos}`: the seed and
/// the number of 32-bit words drawn so far, which restore the exact position of the stream.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyRng {
    seed: u64,
    rng: ChaCha8Rng,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Position {
    seed: u64,
    word_pos: u128,
}

impl PolicyRng {
    /// The stream of `seed`, at its start.
    pub fn new(seed: u64) -> Self {
        Self {
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// The generator, to draw from.
    pub fn rng(&mut self) -> &mut ChaCha8Rng {
        &mut self.rng
    }

    /// The seed the stream started from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// 32-bit words drawn so far.
    pub fn word_pos(&self) -> u128 {
        self.rng.get_word_pos()
    }
}

impl Serialize for PolicyRng {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        Position {
            seed: self.seed,
            word_pos: self.word_pos(),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for PolicyRng {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let p = Position::deserialize(d)?;
        let mut r = Self::new(p.seed);
        r.rng.set_word_pos(p.word_pos);
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use rand::RngExt;

    use super::*;

    #[test]
    fn a_restored_stream_continues_where_it_stopped() {
        let mut a = PolicyRng::new(9);
        // An odd number of 32-bit words leaves the position mid-block and mid-u64.
        let _: u32 = a.rng().random();
        for _ in 0..37 {
            let _: f64 = a.rng().random();
        }
        let json = serde_json::to_string(&a).unwrap();
        let mut b: PolicyRng = serde_json::from_str(&json).unwrap();
        assert_eq!(b, a);
        for _ in 0..100 {
            assert_eq!(a.rng().random::<u64>(), b.rng().random::<u64>());
        }
        assert_eq!(b.seed(), 9);
    }
}
