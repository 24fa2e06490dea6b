//! The S1 state: the two fingers' step indices packed into one of 625 states.

/// Positions per finger (science §4.2: 1200 counts of travel in 50-count steps, 0..=24).
pub const STEPS_PER_FINGER: u8 = 25;

/// The last step index of a finger: fully closed by position.
pub const MAX_STEP: u8 = STEPS_PER_FINGER - 1;

/// Number of states, 25 × 25 (science §4.2).
pub const STATE_COUNT: usize = STEPS_PER_FINGER as usize * STEPS_PER_FINGER as usize;

/// A step index outside 0..=24 (a gripper status that does not fit the S1 state space).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("finger step indices ({0}, {1}) are outside 0..={MAX_STEP}")]
pub struct StateError(pub u8, pub u8);

/// One of the 625 S1 states, `s = 25·i₁ + i₂` (science §4.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct State(u16);

impl State {
    /// The state with both fingers open (i₁ = i₂ = 0).
    pub const OPEN: State = State(0);

    /// Encodes the step indices of finger 1 and finger 2. science §4.2: `s = 25·i₁ + i₂`.
    pub fn from_steps(i1: u8, i2: u8) -> Result<Self, StateError> {
        if i1 > MAX_STEP || i2 > MAX_STEP {
            return Err(StateError(i1, i2));
        }
        Ok(State(
            u16::from(i1) * u16::from(STEPS_PER_FINGER) + u16::from(i2),
        ))
    }

    /// Decodes back to (i₁, i₂).
    pub fn steps(self) -> (u8, u8) {
        let n = u16::from(STEPS_PER_FINGER);
        // Both quotient and remainder are < 25 by construction, so the casts are lossless.
        ((self.0 / n) as u8, (self.0 % n) as u8)
    }

    /// The state's index, 0..625, into a Q table.
    pub fn index(self) -> usize {
        usize::from(self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_625_states_are_distinct_in_range_and_decode_back() {
        let mut seen = vec![false; STATE_COUNT];
        for i1 in 0..=MAX_STEP {
            for i2 in 0..=MAX_STEP {
                let s = State::from_steps(i1, i2).unwrap();
                assert!(s.index() < STATE_COUNT);
                assert!(!seen[s.index()], "state {} twice", s.index());
                seen[s.index()] = true;
                assert_eq!(s.steps(), (i1, i2));
            }
        }
        assert!(seen.iter().all(|&b| b));
        assert_eq!(STATE_COUNT, 625);
    }

    #[test]
    fn hand_values() {
        assert_eq!(State::from_steps(0, 0).unwrap().index(), 0);
        assert_eq!(State::from_steps(24, 24).unwrap().index(), 624);
        assert_eq!(State::from_steps(1, 0).unwrap().index(), 25);
        assert_eq!(State::from_steps(0, 1).unwrap().index(), 1);
        assert_eq!(State::from_steps(3, 7).unwrap().index(), 82);
        assert_eq!(State::OPEN, State::from_steps(0, 0).unwrap());
    }

    #[test]
    fn out_of_range_steps_are_an_error() {
        assert_eq!(State::from_steps(25, 0), Err(StateError(25, 0)));
        assert_eq!(State::from_steps(0, 200), Err(StateError(0, 200)));
    }
}
