//! The angles the Cyton's joint servos can stand at: \[I\] `count = zero_count + rad ·
//! counts_per_rad` (MX series: 0 rad mid-range at 2048, 4096 counts a turn). The arm driver's
//! Dynamixel backend and the simulator's emulated Cyton bus both map through this one type, so
//! the two sides agree bit for bit.

use std::f64::consts::PI;

use super::limits::{JOINT_LIMITS, JOINT_NAMES, Joints};

/// The largest goal position the servos take.
const MAX_COUNT: u16 = 4095;

/// A joint servo's count ↔ angle mapping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointGrid {
    /// The count at 0 rad.
    pub zero_count: u16,
    /// Counts per radian.
    pub counts_per_rad: f64,
}

impl Default for JointGrid {
    fn default() -> Self {
        Self {
            zero_count: 2048,
            counts_per_rad: 4096.0 / (2.0 * PI),
        }
    }
}

impl JointGrid {
    /// The nearest count of `rad`, unbounded (NaN for a non-finite angle).
    pub fn nearest(&self, rad: f64) -> f64 {
        (f64::from(self.zero_count) + rad * self.counts_per_rad).round()
    }

    /// The count of `rad`, if it is one (0–4095).
    pub fn count(&self, rad: f64) -> Option<u16> {
        let c = self.nearest(rad);
        (c.is_finite() && (0.0..=f64::from(MAX_COUNT)).contains(&c)).then_some(c as u16)
    }

    /// The angle of a count, rad.
    pub fn rad(&self, count: u16) -> f64 {
        (f64::from(count) - f64::from(self.zero_count)) / self.counts_per_rad
    }

    /// `q` with each joint at its nearest count's angle, a count further in where the nearest
    /// lies beyond the joint's science §5.1 limits; a joint no count holds is left as it is (the
    /// bus refuses it, naming it).
    pub fn snap(&self, q: &Joints) -> Joints {
        let mut out = *q;
        for (j, [lo, hi]) in out.iter_mut().zip(JOINT_LIMITS) {
            let Some(c) = self.count(*j) else { continue };
            let r = self.rad(c);
            *j = if r > hi && c > 0 {
                self.rad(c - 1)
            } else if r < lo && c < MAX_COUNT {
                self.rad(c + 1)
            } else {
                r
            };
        }
        out
    }

    /// Why this mapping cannot serve the arm, if it cannot: a scale that is not positive, or
    /// a joint whose science §5.1 limits fall outside the servos' counts.
    pub fn problem(&self) -> Option<String> {
        if !(self.counts_per_rad.is_finite() && self.counts_per_rad > 0.0) {
            return Some(format!(
                "counts_per_rad {} must be positive",
                self.counts_per_rad
            ));
        }
        for (name, lim) in JOINT_NAMES.iter().zip(JOINT_LIMITS) {
            if lim.iter().any(|r| self.count(*r).is_none()) {
                return Some(format!(
                    "{name}'s limits {lim:?} rad fall outside 0–{MAX_COUNT} counts"
                ));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_angles_round_trip_and_snaps_stay_within_limits() {
        let g = JointGrid::default();
        assert_eq!((g.count(0.0), g.rad(2048)), (Some(2048), 0.0));
        assert_eq!(g.count(PI / 2.0), Some(3072));
        // Half a turn up is one past the last count.
        assert_eq!(g.count(PI), None);
        assert_eq!(g.count(f64::NAN), None);
        assert_eq!(g.count(-4.0), None);
        let q = [0.1234, -1.4999, 2.6, -2.0, 0.0, 1.8, -1.7];
        let s = g.snap(&q);
        for (j, (r, [lo, hi])) in s.iter().zip(JOINT_LIMITS).enumerate() {
            assert!((lo..=hi).contains(r), "joint {j}: {r}");
            let c = g.count(*r).unwrap();
            assert_eq!(g.rad(c), *r, "joint {j} stands on a count");
        }
        assert_eq!(g.problem(), None);
        let bad = JointGrid {
            counts_per_rad: 2000.0,
            ..g
        };
        assert!(bad.problem().unwrap().contains("shoulder_roll"));
    }
}
