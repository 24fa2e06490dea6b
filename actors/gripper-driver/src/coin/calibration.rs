//! Finger calibration in Dynamixel counts (S1 Table II) and the S1 state encoding of a finger.

use serde::{Deserialize, Serialize};

use crate::load_magnitude;

/// Steps of travel per finger: 25 positions `0..=24` per finger give S1's 625 states.
pub const STEPS: u8 = 24;

/// Counts of one step (S1 Table I: every action moves a finger 50 counts).
pub const STEP_COUNTS: u16 = 50;

/// One finger's servo calibration, raw register values (S1 Table II).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct FingerCalibration {
    /// Present position when fully open (i = 0), counts.
    pub open: u16,
    /// Present position when fully closed (i = 24), counts; closing decreases the count.
    pub closed: u16,
    /// Load magnitude at or above which the finger counts as closed, counts.
    pub close_load: u16,
}

impl FingerCalibration {
    /// Finger 1 (the nail finger): open 2000, closed 800, close load 140 (S1 Table II).
    pub const FINGER1: FingerCalibration = FingerCalibration {
        open: 2000,
        closed: 800,
        close_load: 140,
    };

    /// Finger 2: open 1850, closed 650, close load 380 (S1 Table II).
    pub const FINGER2: FingerCalibration = FingerCalibration {
        open: 1850,
        closed: 650,
        close_load: 380,
    };
}

/// Both fingers' calibration and the step size: everything needed to read and plan steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fingers {
    /// Per-finger calibration, finger 1 first.
    pub calibration: [FingerCalibration; 2],
    /// Counts per step.
    pub step_counts: u16,
}

impl Default for Fingers {
    fn default() -> Self {
        Self {
            calibration: [FingerCalibration::FINGER1, FingerCalibration::FINGER2],
            step_counts: STEP_COUNTS,
        }
    }
}

impl Fingers {
    /// Step index `i_k = (open_k − pos_k)/50`, rounded to the nearest step and clamped to
    /// `0..=24` (science §4.2): a servo that settles a few counts off its goal keeps its step.
    pub fn step_index(&self, finger: usize, position: u16) -> u8 {
        let cal = &self.calibration[finger];
        let step = i32::from(self.step_counts.max(1));
        let travel = i32::from(cal.open) - i32::from(position);
        let index = (travel + step / 2).div_euclid(step);
        index.clamp(0, i32::from(STEPS)) as u8
    }

    /// Step indices of both fingers.
    pub fn step_indices(&self, position: [u16; 2]) -> [u8; 2] {
        [
            self.step_index(0, position[0]),
            self.step_index(1, position[1]),
        ]
    }

    /// True when finger `finger` is closed: at the last step (or at/below its closed count) or
    /// pressing with a load at or above its close load (science §4.2 \[I\]).
    pub fn is_closed(&self, finger: usize, position: u16, load: u16) -> bool {
        let cal = &self.calibration[finger];
        self.step_index(finger, position) == STEPS
            || position <= cal.closed
            || load_magnitude(load) >= cal.close_load
    }

    /// Closed flags of both fingers.
    pub fn closed(&self, position: [u16; 2], load: [u16; 2]) -> [bool; 2] {
        [
            self.is_closed(0, position[0], load[0]),
            self.is_closed(1, position[1], load[1]),
        ]
    }

    /// The goal positions that open both fingers fully (i₁ = i₂ = 0).
    pub fn open_goals(&self) -> [u16; 2] {
        [self.calibration[0].open, self.calibration[1].open]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_index_at_open_closed_and_between() {
        let f = Fingers::default();
        assert_eq!(f.step_indices([2000, 1850]), [0, 0]);
        assert_eq!(f.step_indices([800, 650]), [24, 24]);
        assert_eq!(f.step_indices([1500, 1350]), [10, 10]);
        // Rounded to the nearest step: a servo a few counts off its goal keeps its index.
        assert_eq!(f.step_index(0, 1503), 10);
        assert_eq!(f.step_index(0, 1476), 10);
        assert_eq!(f.step_index(0, 1474), 11);
        // Clamped outside the calibrated travel.
        assert_eq!(f.step_index(0, 2100), 0);
        assert_eq!(f.step_index(1, 100), 24);
        assert_eq!(f.step_index(0, 0), 24);
        assert_eq!(f.step_index(0, u16::MAX), 0);
    }

    #[test]
    fn closed_by_index_or_by_load_in_either_direction() {
        let f = Fingers::default();
        assert!(f.is_closed(0, 800, 0));
        assert!(!f.is_closed(0, 1500, 139));
        assert!(f.is_closed(0, 1500, 140));
        // CW loads (1024–2047) are judged by their magnitude.
        assert!(f.is_closed(0, 1500, 1024 + 140));
        assert!(!f.is_closed(0, 1500, 1024 + 139));
        assert!(!f.is_closed(1, 1350, 379));
        assert!(f.is_closed(1, 1350, 1024 + 400));
    }
}
