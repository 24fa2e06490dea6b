//! One simulated finger servo: position, goal, and the load it reports.

use super::config::{FingerLimits, STEPS};

/// A finger servo of the simulated gripper (S1 Table II counts).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Finger {
    /// Travel and loads.
    pub limits: FingerLimits,
    /// Counts per step.
    pub step_counts: u16,
    /// Present position, counts.
    pub position: u16,
    /// Goal position, always within `[closed, open]`; the servo keeps driving toward it.
    pub goal: u16,
    /// Pressed against the coin and held back from its goal.
    pub blocked: bool,
}

impl Finger {
    /// An open finger.
    pub fn open(limits: FingerLimits, step_counts: u16) -> Self {
        Self {
            limits,
            step_counts,
            position: limits.open,
            goal: limits.open,
            blocked: false,
        }
    }

    /// A goal clamped to the finger's travel: the tendon cannot pull past closed or open.
    pub fn clamp(&self, goal: u16) -> u16 {
        goal.clamp(self.limits.closed, self.limits.open)
    }

    /// Step index of a position, `(open − pos)/step` rounded and clamped to `0..=24`
    /// (science §4.2).
    pub fn index_of(&self, position: u16) -> u8 {
        let step = i32::from(self.step_counts.max(1));
        let travel = i32::from(self.limits.open) - i32::from(position);
        (travel + step / 2)
            .div_euclid(step)
            .clamp(0, i32::from(STEPS)) as u8
    }

    /// Step index of the present position.
    pub fn index(&self) -> u8 {
        self.index_of(self.position)
    }

    /// The position of step `index`, never past closed.
    pub fn position_of(&self, index: u8) -> u16 {
        let travel = u32::from(index) * u32::from(self.step_counts);
        u32::from(self.limits.open)
            .saturating_sub(travel)
            .max(u32::from(self.limits.closed)) as u16
    }

    /// Present load, raw counts: the close load plus `blocked_extra` when pressed against the
    /// coin, the close load at the closed limit, and 0 while free (science §4.5).
    pub fn load(&self, blocked_extra: u16) -> u16 {
        if self.blocked {
            self.limits
                .close_load
                .saturating_add(blocked_extra)
                .min(1023)
        } else if self.index() == STEPS {
            self.limits.close_load
        } else {
            0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coin::GripperConfig;

    #[test]
    fn indices_positions_and_loads() {
        let g = GripperConfig::default();
        let mut f = Finger::open(g.fingers[0], g.step_counts);
        assert_eq!(f.index(), 0);
        assert_eq!(f.load(20), 0);
        assert_eq!(f.position_of(24), 800);
        assert_eq!(f.position_of(30), 800);
        assert_eq!(f.position_of(17), 1150);
        assert_eq!(f.clamp(100), 800);
        assert_eq!(f.clamp(3000), 2000);
        f.position = 800;
        assert_eq!(f.index(), 24);
        assert_eq!(f.load(20), 140);
        f.blocked = true;
        assert_eq!(f.load(20), 160);
    }
}
