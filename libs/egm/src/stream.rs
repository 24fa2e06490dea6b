//! The sensor's side of a motion (temper streaming to the controller): a speed-limited joint
//! trajectory, one setpoint per feedback, timed by the controller's clock, done when the
//! feedback is within tolerance of the goal.

use serde::{Deserialize, Serialize};
use temper_protocol::Seconds;

use crate::fault::ControllerFault;
use crate::wire::{Feedback, JointsDeg};

/// ABB's largest speed of each IRB 140 axis, °/s (product specification).
pub const IRB140_MAX_SPEED_DEG_S: JointsDeg = [200.0, 200.0, 260.0, 360.0, 360.0, 450.0];

/// How temper streams a motion to the controller.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct StreamConfig {
    /// The controller's cycle, s: EGM's fastest is 4 ms (250 Hz).
    pub cycle_s: Seconds,
    /// \[I\] The largest speed of each axis along a motion, °/s: a quarter of ABB's.
    pub max_speed_deg_s: JointsDeg,
    /// A motion is done when every axis is within this of its goal, °.
    pub tolerance_deg: f64,
    /// How long after the trajectory's end the axes may take to come within tolerance, s.
    pub settle_s: Seconds,
    /// Cycles without feedback before that is a fault.
    pub no_feedback_cycles: u32,
    /// How long a motion waits for the controller to follow (motors on, RAPID and EGM
    /// running) before it starts, s.
    pub ready_s: Seconds,
}

impl Default for StreamConfig {
    fn default() -> Self {
        Self {
            cycle_s: Seconds::lit(0.004),
            max_speed_deg_s: IRB140_MAX_SPEED_DEG_S.map(|v| v / 4.0),
            tolerance_deg: 0.05,
            settle_s: Seconds::lit(2.0),
            no_feedback_cycles: 25,
            ready_s: Seconds::lit(2.0),
        }
    }
}

impl StreamConfig {
    /// Why this configuration cannot be used, naming the field, if so.
    pub fn problem(&self) -> Option<String> {
        let cycle = self.cycle_s.get();
        if !(0.001..=0.1).contains(&cycle) {
            return Some(format!("`cycle_s` = {cycle} must be within 0.001..=0.1 s"));
        }
        if let Some((k, v)) = self
            .max_speed_deg_s
            .iter()
            .enumerate()
            .find(|(k, v)| !(v.is_finite() && **v > 0.0 && **v <= IRB140_MAX_SPEED_DEG_S[*k]))
        {
            return Some(format!(
                "`max_speed_deg_s` of axis {} = {v} must be positive and at most ABB's {} °/s",
                k + 1,
                IRB140_MAX_SPEED_DEG_S[k]
            ));
        }
        if !(self.tolerance_deg.is_finite() && self.tolerance_deg > 0.0) {
            return Some(format!(
                "`tolerance_deg` = {} must be positive",
                self.tolerance_deg
            ));
        }
        if self.no_feedback_cycles == 0 {
            return Some("`no_feedback_cycles` must be at least 1".into());
        }
        None
    }
}

/// A joint motion from `from` to `to` in `duration_s`, each axis on a cosine profile: it starts
/// and ends at rest, and its peak speed is π/2 times its mean.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMove {
    /// Where it starts, °.
    pub from: JointsDeg,
    /// Where it ends, °.
    pub to: JointsDeg,
    /// How long it takes, s.
    pub duration_s: f64,
}

impl JointMove {
    /// The motion that brings the axis with the longest way at its speed limit at its peak.
    pub fn new(from: JointsDeg, to: JointsDeg, max_speed_deg_s: &JointsDeg) -> Self {
        let slowest = (0..6)
            .map(|k| (to[k] - from[k]).abs() / max_speed_deg_s[k])
            .fold(0.0, f64::max);
        Self {
            from,
            to,
            duration_s: std::f64::consts::FRAC_PI_2 * slowest,
        }
    }

    /// Where the axes are `t_s` after the start: exactly `to` from the end on.
    pub fn at(&self, t_s: f64) -> JointsDeg {
        if t_s >= self.duration_s {
            return self.to;
        }
        let s = 0.5 - 0.5 * (std::f64::consts::PI * t_s.max(0.0) / self.duration_s).cos();
        std::array::from_fn(|k| self.from[k] + s * (self.to[k] - self.from[k]))
    }
}

/// What to do with one feedback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Next {
    /// Answer with this setpoint.
    Send(JointsDeg),
    /// The motion is done: the axes are here, within tolerance of the goal.
    Done(JointsDeg),
    /// An older feedback than one already answered (a late packet): not answered.
    Stale,
    /// The controller does not follow yet: not answered.
    Wait,
}

/// Why a motion stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MotionFault {
    /// The controller's state.
    #[error(transparent)]
    Controller(#[from] ControllerFault),
    /// The axes did not come within tolerance in time.
    #[error(
        "the arm did not settle: axis {axis} is {off_deg:.3}° from its goal {after_s:.2} s after the trajectory's end"
    )]
    NotSettled {
        /// The axis farthest off, 1-based.
        axis: usize,
        /// How far, °.
        off_deg: f64,
        /// How long after the trajectory's end, s.
        after_s: f64,
    },
}

/// One motion being streamed.
#[derive(Debug, Clone)]
pub struct Follower {
    goal: JointsDeg,
    max_speed_deg_s: JointsDeg,
    motion: Option<JointMove>,
    cycle_s: f64,
    tolerance_deg: f64,
    settle_s: f64,
    ready_s: f64,
    first_ms: Option<u32>,
    start_ms: u32,
    last_seq: Option<u32>,
    goal_sent: u32,
}

fn since(now_ms: u32, then_ms: u32) -> f64 {
    f64::from(now_ms.wrapping_sub(then_ms)) / 1000.0
}

impl Follower {
    /// A motion to `goal`, streamed as `cfg` says.
    pub fn new(goal: JointsDeg, cfg: &StreamConfig) -> Self {
        Self {
            goal,
            max_speed_deg_s: cfg.max_speed_deg_s,
            motion: None,
            cycle_s: cfg.cycle_s.get(),
            tolerance_deg: cfg.tolerance_deg,
            settle_s: cfg.settle_s.get(),
            ready_s: cfg.ready_s.get(),
            first_ms: None,
            start_ms: 0,
            last_seq: None,
            goal_sent: 0,
        }
    }

    /// The goal, °.
    pub fn goal(&self) -> JointsDeg {
        self.goal
    }

    /// The trajectory, once the controller has been ready to follow it.
    pub fn motion(&self) -> Option<&JointMove> {
        self.motion.as_ref()
    }

    /// The answer to `f`.
    ///
    /// Until the controller follows (motors on, RAPID and EGM running), nothing moves: an EGM
    /// session that is not running is sent the axes' own position (a setpoint that holds them,
    /// and runs EGM again), any other state nothing, for up to `ready_s`; then the state is
    /// the fault. From the first feedback of a controller that follows, the trajectory runs
    /// from where the axes are, one setpoint a cycle ahead, timed by the controller's clock.
    /// Done once the goal has been sent twice (the controller holds a setpoint it has been
    /// sent repeatedly) and the axes are within tolerance of it. A fault during the motion, or
    /// a motion that does not settle, is an error.
    pub fn on_feedback(&mut self, f: &Feedback) -> Result<Next, MotionFault> {
        if self
            .last_seq
            .is_some_and(|s| f.seq.wrapping_sub(s) as i32 <= 0)
        {
            return Ok(Next::Stale);
        }
        self.last_seq = Some(f.seq);
        let motion = match (self.motion, f.state.fault()) {
            (Some(_), Some(fault)) => return Err(fault.into()),
            (Some(m), None) => m,
            (None, Some(fault)) => {
                let first = *self.first_ms.get_or_insert(f.time_ms);
                if since(f.time_ms, first) > self.ready_s {
                    return Err(fault.into());
                }
                return Ok(match fault {
                    ControllerFault::EgmNotRunning(_) => Next::Send(f.joints_deg),
                    _ => Next::Wait,
                });
            }
            (None, None) => {
                let m = JointMove::new(f.joints_deg, self.goal, &self.max_speed_deg_s);
                self.motion = Some(m);
                self.start_ms = f.time_ms;
                m
            }
        };
        let t = since(f.time_ms, self.start_ms);
        let goal = self.goal;
        let (axis, off) = (0..6)
            .map(|k| (k + 1, (f.joints_deg[k] - goal[k]).abs()))
            .fold((1, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        if self.goal_sent >= 2 && off <= self.tolerance_deg {
            return Ok(Next::Done(f.joints_deg));
        }
        let late = t - motion.duration_s;
        if late > self.settle_s {
            return Err(MotionFault::NotSettled {
                axis,
                off_deg: off,
                after_s: late,
            });
        }
        let setpoint = motion.at(t + self.cycle_s);
        if setpoint == goal {
            self.goal_sent += 1;
        }
        Ok(Next::Send(setpoint))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{ControllerState, Motors};

    fn feedback(seq: u32, time_ms: u32, q: JointsDeg) -> Feedback {
        Feedback {
            seq,
            time_ms,
            joints_deg: q,
            state: ControllerState::RUNNING,
        }
    }

    #[test]
    fn the_trajectory_keeps_every_axis_under_its_speed_and_ends_exactly_at_the_goal() {
        let cfg = StreamConfig::default();
        let to = [30.0, -10.0, 20.0, 90.0, 45.0, -120.0];
        let m = JointMove::new([0.0; 6], to, &cfg.max_speed_deg_s);
        // Axis 6 has the longest way for its speed: 120° at 112.5 °/s peak.
        assert!((m.duration_s - std::f64::consts::FRAC_PI_2 * 120.0 / 112.5).abs() < 1e-12);
        let dt = 1e-4;
        let mut t = 0.0;
        while t < m.duration_s {
            let (a, b) = (m.at(t), m.at(t + dt));
            for k in 0..6 {
                let v = (b[k] - a[k]).abs() / dt;
                assert!(
                    v <= cfg.max_speed_deg_s[k] * (1.0 + 1e-6),
                    "axis {k} at {t}: {v}"
                );
            }
            t += dt;
        }
        assert_eq!(m.at(m.duration_s), to);
        assert_eq!(m.at(0.0), [0.0; 6]);
    }

    #[test]
    fn a_motion_answers_each_feedback_and_is_done_within_tolerance_of_the_goal() {
        let cfg = StreamConfig::default();
        let to = [1.0, 0.0, 0.0, 0.0, 90.0, 0.0];
        let mut f = Follower::new(to, &cfg);
        let mut q = [0.0, 0.0, 0.0, 0.0, 90.0, 0.0];
        let mut seq = 0;
        let done = loop {
            seq += 1;
            match f.on_feedback(&feedback(seq, 1000 + 4 * seq, q)).unwrap() {
                Next::Send(s) => q = s,
                Next::Done(at) => break at,
                Next::Stale | Next::Wait => panic!("the controller follows"),
            }
            assert!(seq < 1000);
        };
        assert_eq!(done, to);
        // An older feedback is not answered.
        assert_eq!(f.on_feedback(&feedback(seq - 3, 0, q)), Ok(Next::Stale));
    }

    #[test]
    fn a_fault_and_a_motion_that_does_not_settle_are_named() {
        let cfg = StreamConfig::default();
        let mut f = Follower::new([10.0; 6], &cfg);
        assert!(matches!(
            f.on_feedback(&feedback(1, 0, [0.0; 6])),
            Ok(Next::Send(_))
        ));
        let mut off = feedback(2, 4, [0.0; 6]);
        off.state.motors = Motors::Off;
        assert_eq!(
            f.on_feedback(&off).unwrap_err().to_string(),
            "the controller's motors are off"
        );
        // The axes never move: past the end plus `settle_s`, it is a fault naming the axis.
        let mut f = Follower::new([10.0; 6], &cfg);
        let mut seq = 0;
        let e = loop {
            seq += 1;
            match f.on_feedback(&feedback(seq, 4 * seq, [0.0; 6])) {
                Ok(_) => assert!(seq < 10_000),
                Err(e) => break e,
            }
        };
        assert!(
            e.to_string()
                .starts_with("the arm did not settle: axis 1 is 10.000°"),
            "{e}"
        );
    }

    #[test]
    fn a_controller_not_following_yet_is_waited_for_then_named() {
        let cfg = StreamConfig::default();
        let here = [3.0; 6];
        let mut f = Follower::new([10.0; 6], &cfg);
        let mut fb = feedback(1, 0, here);
        fb.state.egm = crate::wire::Egm::Stopped;
        // EGM stopped: the axes' own position, which holds them and runs EGM again.
        assert_eq!(f.on_feedback(&fb), Ok(Next::Send(here)));
        let mut off = feedback(2, 4, here);
        off.state.motors = Motors::Off;
        assert_eq!(f.on_feedback(&off), Ok(Next::Wait));
        assert!(f.motion().is_none());
        off.seq = 3;
        off.time_ms = 2100;
        assert_eq!(
            f.on_feedback(&off).unwrap_err().to_string(),
            "the controller's motors are off"
        );
        // Ready: the trajectory starts from where the axes are.
        let mut f = Follower::new([10.0; 6], &cfg);
        assert!(matches!(
            f.on_feedback(&feedback(1, 0, here)),
            Ok(Next::Send(_))
        ));
        assert_eq!(f.motion().unwrap().from, here);
    }
}
