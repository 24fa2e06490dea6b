//! Planning one S1 Table I action: goal positions and which fingers were pushed past their limit.

use temper_protocol::gripper::FingerAction;

use crate::{FingerReadings, Fingers};

/// The goals of one step and the fingers it could not move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepPlan {
    /// Goal position per finger, counts (an unmoved finger keeps its present position).
    pub goals: [u16; 2],
    /// True for a finger the action asked to move that was already closed (S1 Table III: −10).
    pub clamped: [bool; 2],
}

impl StepPlan {
    /// True when at least one finger gets a new goal.
    pub fn moves_any(&self, readings: &FingerReadings) -> bool {
        self.goals != readings.position
    }
}

impl Fingers {
    /// Plans `action` from the present `readings`.
    ///
    /// Each finger the action moves goes one step toward closed, to the next step of the grid
    /// (`open − (i+1)·50`) so rounding errors of the servo never accumulate, and never past the
    /// closed count. A finger already closed, by index or by load, is not moved and is reported
    /// clamped (science §4.2: "−10 per finger pushed past its closed limit; position stays").
    pub fn plan_step(&self, action: FingerAction, readings: &FingerReadings) -> StepPlan {
        let moves = action.moves();
        let mut goals = [0u16; 2];
        let mut clamped = [false; 2];
        for k in 0..2 {
            let cal = &self.calibration[k];
            let pos = readings.position[k];
            // Hold an unmoved finger where it is, within its calibrated travel.
            let hold = pos.clamp(cal.closed.min(cal.open), cal.open.max(cal.closed));
            goals[k] = hold;
            if !moves[k] {
                continue;
            }
            if self.is_closed(k, pos, readings.load[k]) {
                clamped[k] = true;
                continue;
            }
            let next = u32::from(self.step_index(k, pos)) + 1;
            let travel = next * u32::from(self.step_counts);
            let goal = u32::from(cal.open).saturating_sub(travel);
            goals[k] = goal.max(u32::from(cal.closed)) as u16;
        }
        StepPlan { goals, clamped }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(position: [u16; 2], load: [u16; 2]) -> FingerReadings {
        FingerReadings {
            position,
            load,
            device_time_ns: 0,
        }
    }

    #[test]
    fn each_moved_finger_closes_one_step() {
        let f = Fingers::default();
        let open = at([2000, 1850], [0, 0]);
        let p = f.plan_step(FingerAction::CloseFinger1, &open);
        assert_eq!(p.goals, [1950, 1850]);
        assert_eq!(p.clamped, [false, false]);
        let p = f.plan_step(FingerAction::CloseFinger2, &open);
        assert_eq!(p.goals, [2000, 1800]);
        let p = f.plan_step(FingerAction::CloseBoth, &open);
        assert_eq!(p.goals, [1950, 1800]);
        assert!(p.moves_any(&open));
        // Off-grid positions go to the next grid step, not 50 counts from wherever they are.
        let p = f.plan_step(FingerAction::CloseBoth, &at([1497, 1353], [0, 0]));
        assert_eq!(p.goals, [1450, 1300]);
    }

    #[test]
    fn clamps_at_the_closed_limit() {
        let f = Fingers::default();
        // Finger 1 at i = 24: clamped, goal unchanged; finger 2 at i = 23: goal exactly closed.
        let r = at([800, 700], [140, 0]);
        let p = f.plan_step(FingerAction::CloseBoth, &r);
        assert_eq!(p.goals, [800, 650]);
        assert_eq!(p.clamped, [true, false]);
        // i = 24 by position alone (no load reported) is also closed.
        let p = f.plan_step(FingerAction::CloseFinger1, &at([800, 1850], [0, 0]));
        assert_eq!(p.goals, [800, 1850]);
        assert_eq!(p.clamped, [true, false]);
        // Both closed: nothing moves, both clamped.
        let r = at([800, 650], [140, 380]);
        let p = f.plan_step(FingerAction::CloseBoth, &r);
        assert_eq!(p.goals, [800, 650]);
        assert_eq!(p.clamped, [true, true]);
        assert!(!p.moves_any(&r));
    }

    #[test]
    fn a_loaded_finger_is_closed_and_clamped_before_its_limit() {
        let f = Fingers::default();
        // Finger 2 blocked at i = 10 with a load at its close load.
        let r = at([1500, 1350], [0, 380]);
        let p = f.plan_step(FingerAction::CloseBoth, &r);
        assert_eq!(p.goals, [1450, 1350]);
        assert_eq!(p.clamped, [false, true]);
        // A CW load (bit 10 set) counts by its magnitude.
        let p = f.plan_step(
            FingerAction::CloseFinger1,
            &at([1500, 1350], [1024 + 160, 0]),
        );
        assert_eq!(p.goals, [1500, 1350]);
        assert_eq!(p.clamped, [true, false]);
        // Below the close load the finger still moves.
        let p = f.plan_step(
            FingerAction::CloseFinger1,
            &at([1500, 1350], [1024 + 139, 0]),
        );
        assert_eq!(p.goals, [1450, 1350]);
        assert_eq!(p.clamped, [false, false]);
    }

    #[test]
    fn unmoved_fingers_hold_within_their_travel() {
        let f = Fingers::default();
        let p = f.plan_step(FingerAction::CloseFinger1, &at([2010, 640], [0, 0]));
        assert_eq!(p.goals, [1950, 650]);
        assert_eq!(f.open_goals(), [2000, 1850]);
    }
}
