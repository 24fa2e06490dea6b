//! An emulated IRB 140 controller running EGM in joint mode, one cycle at a time (pure: the
//! clock is its cycle count). Its axes follow the latest setpoint through a first-order lag
//! within the axes' speed limits; a setpoint the sensor has repeated is held, and once the axes
//! come within `in_position_deg` of it they are in position there (the controller's fine
//! point). Without setpoints for `comm_timeout_cycles`, EGM stops and the axes hold; the RAPID
//! loop of the README's module runs EGM again at the next setpoint. Faults are injected by
//! motion and cycle.

use serde::{Deserialize, Serialize};
use temper_kinematics::irb140::JOINT_LIMITS;
use temper_protocol::Seconds;

use crate::stream::IRB140_MAX_SPEED_DEG_S;
use crate::wire::{ControllerState, Egm, Feedback, JointsDeg, Motors, Rapid, Setpoint};

/// A fault the emulated controller injects.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum FaultKind {
    /// Its feedback is lost for `cycles` cycles.
    Lost,
    /// Its feedback of `cycles` cycles is held back and sent late, all at once.
    Late,
    /// The motors go off (RAPID keeps running) for `cycles` cycles.
    MotorsOff,
    /// An emergency stop: motors off and RAPID stopped for `cycles` cycles.
    EStop,
    /// A collision stop: the motion supervision stops the arm, EGM in error, RAPID stopped,
    /// for `cycles` cycles.
    Collision,
    /// RAPID stopped for `cycles` cycles.
    RapidStop,
    /// EGM stops (motors on, RAPID running) until the next setpoint after `cycles` cycles.
    EgmStop,
    /// The controller never sends anything (`motion` 0: from the start).
    Silent,
}

/// One injected fault: in the `motion`-th motion (1 the first; 0 before any), `after_cycles`
/// cycles after it starts, for `cycles` cycles (then the operator has cleared it).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct InjectedFault {
    /// What happens.
    pub kind: FaultKind,
    /// In which motion.
    pub motion: u32,
    /// When in it, cycles after its start.
    #[serde(default)]
    pub after_cycles: u32,
    /// For how long, cycles.
    #[serde(default = "default_fault_cycles")]
    pub cycles: u32,
}

fn default_fault_cycles() -> u32 {
    250
}

/// The emulated controller's settings.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Its cycle, s (EGM's 4 ms).
    pub cycle_s: Seconds,
    /// \[I\] The axes' first-order lag behind the setpoint, s.
    pub time_constant_s: f64,
    /// The axes' speed limits, °/s (ABB's).
    pub max_speed_deg_s: JointsDeg,
    /// \[I\] Within this of a held setpoint, the axes are in position there, °.
    pub in_position_deg: f64,
    /// Cycles without a setpoint before EGM stops (`EGMSetupUC \CommTimeout`).
    pub comm_timeout_cycles: u32,
    /// Where the axes start, °.
    pub initial_joints_deg: JointsDeg,
    /// The faults to inject.
    pub faults: Vec<InjectedFault>,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            cycle_s: Seconds::lit(0.004),
            time_constant_s: 0.02,
            max_speed_deg_s: IRB140_MAX_SPEED_DEG_S,
            in_position_deg: 0.1,
            comm_timeout_cycles: 250,
            initial_joints_deg: [0.0, 0.0, 0.0, 0.0, 90.0, 0.0],
            faults: Vec::new(),
        }
    }
}

impl ControllerConfig {
    /// Why this configuration cannot be used, naming the field, if so.
    pub fn problem(&self) -> Option<String> {
        let cycle = self.cycle_s.get();
        if !(0.001..=0.1).contains(&cycle) {
            return Some(format!("`cycle_s` = {cycle} must be within 0.001..=0.1 s"));
        }
        if !(self.time_constant_s.is_finite() && self.time_constant_s > 0.0) {
            return Some("`time_constant_s` must be positive".into());
        }
        if self
            .max_speed_deg_s
            .iter()
            .any(|v| !(v.is_finite() && *v > 0.0))
        {
            return Some("`max_speed_deg_s` must be positive on every axis".into());
        }
        if !(self.in_position_deg.is_finite() && self.in_position_deg > 0.0) {
            return Some("`in_position_deg` must be positive".into());
        }
        if self.comm_timeout_cycles == 0 {
            return Some("`comm_timeout_cycles` must be at least 1".into());
        }
        for (k, (q, [lo, hi])) in self.initial_joints_deg.iter().zip(JOINT_LIMITS).enumerate() {
            if !(q.is_finite() && (lo.to_degrees()..=hi.to_degrees()).contains(q)) {
                return Some(format!(
                    "`initial_joints_deg` of axis {} = {q} is outside its range",
                    k + 1
                ));
            }
        }
        self.faults
            .iter()
            .find(|f| f.kind != FaultKind::Silent && f.motion == 0)
            .map(|f| {
                format!(
                    "fault {:?} needs `motion` ≥ 1 (the motion it strikes in)",
                    f.kind
                )
            })
    }
}

/// What the controller has counted.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Counts {
    /// Setpoints received (every datagram that decoded as one).
    pub setpoints: u64,
    /// Setpoints received while not following (ignored).
    pub ignored: u64,
    /// Feedback datagrams sent.
    pub feedbacks: u64,
    /// Motions started.
    pub motions: u32,
    /// Axes clamped to their range.
    pub clamped: u64,
    /// Datagrams that were not a setpoint, or not from the sensor.
    pub malformed: u64,
    /// The last setpoint received, °.
    pub last_setpoint: Option<JointsDeg>,
    /// Whether the last setpoint was a hold: exactly the axes' position in one of the last
    /// feedbacks sent (not a point of a motion).
    pub last_was_hold: bool,
    /// Where the axes are, °.
    pub joints: JointsDeg,
}

/// The emulated controller.
#[derive(Debug, Clone)]
pub struct Controller {
    cfg: ControllerConfig,
    q: JointsDeg,
    target: JointsDeg,
    /// Where the axes last came into position.
    arrived: JointsDeg,
    repeats: u32,
    moving: bool,
    motion_cycles: u32,
    state: ControllerState,
    /// The active fault and the cycles it has left.
    fault: Option<(FaultKind, u32)>,
    fired: Vec<bool>,
    late: Vec<Feedback>,
    /// The axes of the last feedbacks sent, newest last.
    recent: std::collections::VecDeque<JointsDeg>,
    since_setpoint: u32,
    cycle: u64,
    counts: Counts,
}

impl Controller {
    /// A controller at rest at `cfg.initial_joints_deg`, motors on, RAPID and EGM running.
    pub fn new(cfg: ControllerConfig) -> Self {
        let q = cfg.initial_joints_deg;
        let fired = vec![false; cfg.faults.len()];
        let mut c = Self {
            cfg,
            q,
            target: q,
            arrived: q,
            repeats: 0,
            moving: false,
            motion_cycles: 0,
            state: ControllerState::RUNNING,
            fault: None,
            fired,
            late: Vec::new(),
            recent: std::collections::VecDeque::new(),
            since_setpoint: 0,
            cycle: 0,
            counts: Counts::default(),
        };
        c.trigger();
        c
    }

    /// Where the axes are, °.
    pub fn joints(&self) -> JointsDeg {
        self.q
    }

    /// Its state.
    pub fn state(&self) -> ControllerState {
        self.state
    }

    /// What it has counted.
    pub fn counts(&self) -> Counts {
        Counts {
            joints: self.q,
            ..self.counts
        }
    }

    /// True while a motion is under way (a setpoint the axes are not in position at).
    pub fn moving(&self) -> bool {
        self.moving
    }

    /// The controller's clock, ms.
    pub fn time_ms(&self) -> u32 {
        (self.cycle as f64 * self.cfg.cycle_s.get() * 1000.0).round() as u32
    }

    /// The feedback datagrams to send this cycle: one, none (lost, or a silent controller),
    /// or the late ones all at once.
    pub fn feedback(&mut self) -> Vec<Feedback> {
        let f = Feedback {
            seq: self.cycle as u32,
            time_ms: self.time_ms(),
            joints_deg: self.q,
            state: self.state,
        };
        let out = match self.fault {
            Some((FaultKind::Silent | FaultKind::Lost, _)) => Vec::new(),
            Some((FaultKind::Late, left)) => {
                self.late.push(f);
                if left <= 1 {
                    std::mem::take(&mut self.late)
                } else {
                    Vec::new()
                }
            }
            _ => vec![f],
        };
        self.counts.feedbacks += out.len() as u64;
        for f in &out {
            if self.recent.len() == 8 {
                self.recent.pop_front();
            }
            self.recent.push_back(f.joints_deg);
        }
        out
    }

    /// Takes a setpoint. Followed only with the motors on and RAPID running (EGM runs again
    /// at a setpoint after a stop); each axis is kept within its range.
    pub fn receive(&mut self, s: &Setpoint) {
        self.counts.setpoints += 1;
        self.counts.last_setpoint = Some(s.joints_deg);
        self.counts.last_was_hold = self.recent.contains(&s.joints_deg);
        let follows = self.state.motors == Motors::On
            && self.state.rapid == Rapid::Running
            && self.state.egm != Egm::Error
            && !matches!(self.fault, Some((FaultKind::EgmStop, _)));
        if !follows {
            self.counts.ignored += 1;
            return;
        }
        self.state.egm = Egm::Running;
        self.since_setpoint = 0;
        let mut sp = s.joints_deg;
        for (v, [lo, hi]) in sp.iter_mut().zip(JOINT_LIMITS) {
            let clamped = v.clamp(lo.to_degrees(), hi.to_degrees());
            if clamped != *v {
                self.counts.clamped += 1;
                *v = clamped;
            }
        }
        if sp == self.target {
            self.repeats += 1;
        } else {
            self.target = sp;
            self.repeats = 1;
        }
        if !self.moving && sp != self.arrived {
            self.moving = true;
            self.motion_cycles = 0;
            self.counts.motions += 1;
            self.trigger();
        }
    }

    /// Counts a datagram that was not a setpoint from the sensor.
    pub fn refuse(&mut self) {
        self.counts.malformed += 1;
    }

    /// Runs one cycle: faults start and clear, the axes move. Returns the axes when they have
    /// just come into position at a new setpoint (the end of a motion).
    pub fn step(&mut self) -> Option<JointsDeg> {
        self.cycle += 1;
        if self.moving {
            self.motion_cycles += 1;
        }
        self.trigger();
        if let Some((kind, left)) = self.fault {
            if left <= 1 {
                self.clear(kind);
            } else {
                self.fault = Some((kind, left - 1));
            }
        }
        self.since_setpoint += 1;
        if self.state.egm == Egm::Running && self.since_setpoint > self.cfg.comm_timeout_cycles {
            self.state.egm = Egm::Stopped;
        }
        let follows = self.state.motors == Motors::On
            && self.state.rapid == Rapid::Running
            && self.state.egm == Egm::Running;
        if !follows {
            // The brakes hold the axes where they are; a motion under way is over.
            if self.moving {
                self.moving = false;
                self.target = self.q;
                self.arrived = self.q;
            }
            return None;
        }
        let dt = self.cfg.cycle_s.get();
        let alpha = 1.0 - (-dt / self.cfg.time_constant_s).exp();
        for k in 0..6 {
            let step = (self.target[k] - self.q[k]) * alpha;
            let max = self.cfg.max_speed_deg_s[k] * dt;
            self.q[k] += step.clamp(-max, max);
        }
        let near = (0..6).all(|k| (self.target[k] - self.q[k]).abs() <= self.cfg.in_position_deg);
        if self.moving && self.repeats >= 2 && near {
            self.q = self.target;
            self.arrived = self.target;
            self.moving = false;
            return Some(self.q);
        }
        None
    }

    /// Starts each injected fault whose moment has come.
    fn trigger(&mut self) {
        for (i, f) in self.cfg.faults.iter().enumerate() {
            let now = match f.motion {
                0 => true,
                m => {
                    self.moving && self.counts.motions == m && self.motion_cycles >= f.after_cycles
                }
            };
            if self.fired[i] || !now {
                continue;
            }
            self.fired[i] = true;
            self.fault = Some((f.kind, f.cycles.max(1)));
            let s = &mut self.state;
            match f.kind {
                FaultKind::MotorsOff => s.motors = Motors::Off,
                FaultKind::EStop => {
                    s.motors = Motors::Off;
                    s.rapid = Rapid::Stopped;
                    s.egm = Egm::Stopped;
                }
                FaultKind::Collision => {
                    s.rapid = Rapid::Stopped;
                    s.egm = Egm::Error;
                }
                FaultKind::RapidStop => {
                    s.rapid = Rapid::Stopped;
                    s.egm = Egm::Stopped;
                }
                FaultKind::EgmStop => s.egm = Egm::Stopped,
                FaultKind::Lost | FaultKind::Late | FaultKind::Silent => {}
            }
        }
    }

    /// The operator has cleared `kind`: motors on and RAPID running again; EGM runs at the
    /// next setpoint.
    fn clear(&mut self, kind: FaultKind) {
        self.fault = None;
        if kind == FaultKind::Silent {
            // A silent controller stays silent.
            self.fault = Some((kind, u32::MAX));
            return;
        }
        let s = &mut self.state;
        s.motors = Motors::On;
        s.rapid = Rapid::Running;
        if s.egm != Egm::Running {
            s.egm = Egm::Stopped;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fault::ControllerFault;
    use crate::stream::{Follower, Next, StreamConfig};

    const HOME: JointsDeg = [0.0, 0.0, 0.0, 0.0, 90.0, 0.0];
    const GOAL: JointsDeg = [20.0, 10.0, -15.0, 5.0, 80.0, -30.0];

    /// Streams one motion from the sensor's side against `c`, as the backend does; returns
    /// the arrival the controller reported and the motion's end.
    fn drive(c: &mut Controller, to: JointsDeg) -> (Option<JointsDeg>, Result<JointsDeg, String>) {
        let cfg = StreamConfig::default();
        let mut f = Follower::new(to, &cfg);
        let mut arrival = None;
        let mut seq = 0;
        for _ in 0..5000 {
            for fb in c.feedback() {
                match f.on_feedback(&fb) {
                    Ok(Next::Send(q)) => {
                        seq += 1;
                        c.receive(&Setpoint {
                            seq,
                            time_ms: fb.time_ms,
                            joints_deg: q,
                        })
                    }
                    Ok(Next::Done(q)) => return (arrival, Ok(q)),
                    Ok(Next::Stale | Next::Wait) => {}
                    Err(e) => return (arrival, Err(e.to_string())),
                }
            }
            if let Some(q) = c.step() {
                arrival = Some(q);
            }
        }
        (arrival, Err("no end".into()))
    }

    #[test]
    fn the_axes_follow_with_a_lag_and_arrive_exactly_before_the_sensor_is_done() {
        let mut c = Controller::new(ControllerConfig::default());
        let (arrival, done) = drive(&mut c, GOAL);
        assert_eq!(arrival, Some(GOAL));
        assert_eq!(done, Ok(GOAL));
        assert!(!c.moving());
        assert_eq!(c.counts().motions, 1);
        let (arrival, done) = drive(&mut c, HOME);
        assert_eq!((arrival, done), (Some(HOME), Ok(HOME)));
    }

    #[test]
    fn the_axes_never_pass_their_speed_limit() {
        let cfg = ControllerConfig {
            time_constant_s: 1e-6,
            ..ControllerConfig::default()
        };
        let mut c = Controller::new(cfg.clone());
        c.receive(&Setpoint {
            seq: 1,
            time_ms: 0,
            joints_deg: GOAL,
        });
        let before = c.joints();
        c.step();
        for (k, b) in before.iter().enumerate() {
            let moved = (c.joints()[k] - b).abs();
            assert!(
                moved <= cfg.max_speed_deg_s[k] * 0.004 + 1e-12,
                "axis {k}: {moved}"
            );
        }
    }

    #[test]
    fn each_injected_fault_stops_the_motion_with_its_name_and_clears() {
        for (kind, expected) in [
            (FaultKind::MotorsOff, "the controller's motors are off"),
            (FaultKind::EStop, "emergency stop"),
            (FaultKind::Collision, "collision stop"),
            (
                FaultKind::RapidStop,
                "the controller's RAPID program has stopped",
            ),
            (FaultKind::EgmStop, "EGM is not running"),
        ] {
            let mut c = Controller::new(ControllerConfig {
                faults: vec![InjectedFault {
                    kind,
                    motion: 1,
                    after_cycles: 30,
                    cycles: 50,
                }],
                ..ControllerConfig::default()
            });
            let (arrival, done) = drive(&mut c, GOAL);
            assert_eq!(arrival, None, "{kind:?}");
            let e = done.unwrap_err();
            assert!(e.starts_with(expected), "{kind:?}: {e}");
            // The axes stopped on the way.
            assert!(c.joints() != GOAL && c.joints() != HOME);
            for _ in 0..60 {
                c.step();
            }
            // Cleared: the next motion (the rerun) gets there.
            let (arrival, done) = drive(&mut c, GOAL);
            assert_eq!((arrival, done), (Some(GOAL), Ok(GOAL)), "{kind:?}");
        }
    }

    #[test]
    fn lost_and_late_feedback_only_slow_a_motion_down() {
        for kind in [FaultKind::Lost, FaultKind::Late] {
            let mut c = Controller::new(ControllerConfig {
                faults: vec![InjectedFault {
                    kind,
                    motion: 1,
                    after_cycles: 20,
                    cycles: 5,
                }],
                ..ControllerConfig::default()
            });
            assert_eq!(drive(&mut c, GOAL), (Some(GOAL), Ok(GOAL)), "{kind:?}");
        }
    }

    #[test]
    fn a_silent_controller_sends_nothing_and_egm_stops_without_setpoints() {
        let mut c = Controller::new(ControllerConfig {
            faults: vec![InjectedFault {
                kind: FaultKind::Silent,
                motion: 0,
                after_cycles: 0,
                cycles: 1,
            }],
            ..ControllerConfig::default()
        });
        for _ in 0..10 {
            assert!(c.feedback().is_empty());
            c.step();
        }
        let mut c = Controller::new(ControllerConfig::default());
        for _ in 0..=250 {
            c.step();
        }
        assert_eq!(
            c.state().fault(),
            Some(ControllerFault::EgmNotRunning(crate::fault::EgmShown(
                Egm::Stopped
            )))
        );
        c.receive(&Setpoint {
            seq: 1,
            time_ms: 0,
            joints_deg: HOME,
        });
        assert_eq!(c.state().fault(), None);
    }
}
