//! What the controller's reported state means for a motion: every state but "motors on, RAPID
//! running, EGM running" is a named fault that aborts it (`docs/egm.md` gives the reading).

use std::fmt;

use crate::wire::{ControllerState, Egm, Motors, Rapid};

/// Why the controller cannot follow, or stopped following, a motion.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerFault {
    /// Motors off and RAPID stopped in the same cycle: the emergency stop's signature.
    #[error("emergency stop: the controller's motors are off and its RAPID program has stopped")]
    EmergencyStop,
    /// EGM in error with the motors on: the motion supervision (collision detection) stopped
    /// the arm.
    #[error(
        "collision stop: the controller's motion supervision stopped the arm (EGM reports an error)"
    )]
    CollisionStop,
    /// Motors off, RAPID still running (the enabling device released, a guard stop).
    #[error("the controller's motors are off")]
    MotorsOff,
    /// RAPID stopped with the motors on (the operator stopped the program).
    #[error("the controller's RAPID program has stopped")]
    RapidStopped,
    /// Motors on, RAPID running, but no EGM session following setpoints.
    #[error("EGM is not running on the controller (its state is {0})")]
    EgmNotRunning(EgmShown),
    /// No feedback for `cycles` controller cycles.
    #[error("no feedback from the controller for {cycles} cycles ({waited_ms} ms)")]
    NoFeedback {
        /// Cycles without feedback.
        cycles: u32,
        /// How long that is, ms.
        waited_ms: u64,
    },
}

/// An EGM state as the fault message names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EgmShown(pub Egm);

impl fmt::Display for EgmShown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self.0 {
            Egm::Undefined => "undefined",
            Egm::Error => "error",
            Egm::Stopped => "stopped",
            Egm::Running => "running",
        })
    }
}

impl ControllerState {
    /// The fault this state is, if it is one. An undefined motor or RAPID state (a controller
    /// that does not report it) is not a fault; an EGM session that is not running is.
    pub fn fault(&self) -> Option<ControllerFault> {
        let off = self.motors == Motors::Off;
        let stopped = self.rapid == Rapid::Stopped;
        if self.egm == Egm::Error && !off {
            return Some(ControllerFault::CollisionStop);
        }
        match (off, stopped) {
            (true, true) => return Some(ControllerFault::EmergencyStop),
            (true, false) => return Some(ControllerFault::MotorsOff),
            (false, true) => return Some(ControllerFault::RapidStopped),
            (false, false) => {}
        }
        (self.egm != Egm::Running).then_some(ControllerFault::EgmNotRunning(EgmShown(self.egm)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(motors: Motors, rapid: Rapid, egm: Egm) -> Option<String> {
        ControllerState { motors, rapid, egm }
            .fault()
            .map(|f| f.to_string())
    }

    #[test]
    fn every_state_but_running_is_a_named_fault() {
        use Egm as E;
        use Motors as M;
        use Rapid as R;
        assert_eq!(state(M::On, R::Running, E::Running), None);
        assert_eq!(state(M::Undefined, R::Undefined, E::Running), None);
        assert!(
            state(M::Off, R::Stopped, E::Stopped)
                .unwrap()
                .starts_with("emergency stop")
        );
        assert!(
            state(M::On, R::Stopped, E::Error)
                .unwrap()
                .starts_with("collision stop")
        );
        assert_eq!(
            state(M::Off, R::Running, E::Running).unwrap(),
            "the controller's motors are off"
        );
        assert_eq!(
            state(M::On, R::Stopped, E::Stopped).unwrap(),
            "the controller's RAPID program has stopped"
        );
        assert_eq!(
            state(M::On, R::Running, E::Stopped).unwrap(),
            "EGM is not running on the controller (its state is stopped)"
        );
        assert!(
            state(M::On, R::Running, E::Undefined)
                .unwrap()
                .contains("undefined")
        );
    }
}
