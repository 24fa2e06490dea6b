use temper_protocol::percept::PerceptOutcome;
use temper_protocol::{Header, Reason};

use super::*;
use crate::graspability::measure::tests::{object, seen};
use temper_graspability::Approach;

const SEED: u64 = 0xfeed;
const AT: [f64; 3] = [0.1, 0.0, 1.0];
const PAIR: [f64; 6] = [0.3, -0.025, 0.02, 0.3, 0.025, 0.02];

fn plan() -> TrialPlan {
    TrialPlan {
        index: 3,
        seed: SEED,
        object: ObjectKind::Pin,
        pair: PAIR,
        action: GraspAction::new(1, Approach::Side).unwrap(),
        on_table_max_m: 0.02,
    }
}

/// A rig that answers from a script and remembers every request.
struct Script {
    calls: Vec<(&'static str, Header)>,
    arm_calls: Vec<(S0Step, GraspAction, [f64; 6])>,
    reach: (u32, &'static str),
    lift: u32,
    close: u32,
    before: ScenePercept,
    after: ScenePercept,
    release: ScenePercept,
    /// This request's reply carries another trace.
    stray: Option<&'static str>,
    /// This request fails in transport.
    lost: Option<(&'static str, TrialError)>,
}

impl Script {
    fn new() -> Self {
        Self {
            calls: Vec::new(),
            arm_calls: Vec::new(),
            reach: (0, ""),
            lift: 0,
            close: 0,
            before: seen(&[object(AT, 0.0)]),
            // Held above the table, then put back 0.5 cm away.
            after: seen(&[object(AT, 0.09)]),
            release: seen(&[object([0.1, 0.003, 1.004], 0.0)]),
            stray: None,
            lost: None,
        }
    }

    fn answer(&mut self, name: &'static str, mut h: Header) -> Result<Header, TrialError> {
        self.calls.push((name, h));
        if let Some((lost, e)) = &self.lost
            && *lost == name
        {
            return Err(e.clone());
        }
        if self.stray == Some(name) {
            h.trace_id ^= 1;
        }
        Ok(h)
    }

    fn names(&self) -> Vec<&'static str> {
        self.calls.iter().map(|c| c.0).collect()
    }
}

fn arm_status(header: Header, outcome: u32, reason: &str) -> S0ArmStatus {
    S0ArmStatus {
        header,
        outcome,
        tool_pose: [0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 1.0],
        joints: [0.0; 7],
        duration_s: 1.0,
        reason: Reason::new(reason),
    }
}

impl TrialPorts for Script {
    fn present(
        &mut self,
        h: Header,
        seed: u64,
        object: ObjectKind,
    ) -> Result<SceneReady, TrialError> {
        assert_eq!((seed, object), (SEED, ObjectKind::Pin));
        let header = self.answer("present", h)?;
        Ok(SceneReady {
            header,
            sim_time_ns: 0,
        })
    }

    fn frame(&mut self, h: Header) -> Result<ScenePercept, TrialError> {
        let (name, mut p) = match h.seq % SEQS_PER_TRIAL {
            1 => ("before", self.before),
            5 => ("after", self.after),
            8 => ("release", self.release),
            k => panic!("frame request with k = {k}"),
        };
        p.header = self.answer(name, h)?;
        Ok(p)
    }

    fn arm(
        &mut self,
        h: Header,
        step: S0Step,
        action: GraspAction,
        pair: [f64; 6],
    ) -> Result<S0ArmStatus, TrialError> {
        self.arm_calls.push((step, action, pair));
        let (name, (outcome, reason)) = match step {
            S0Step::Reach => ("reach", self.reach),
            S0Step::Lift => ("lift", (self.lift, "no reach plan is pending")),
            S0Step::Home => ("home", (0, "")),
        };
        let header = self.answer(name, h)?;
        Ok(arm_status(header, outcome, reason))
    }

    fn gripper(&mut self, h: Header, op: GripperOp) -> Result<GripperStatus, TrialError> {
        let (name, outcome) = match op {
            GripperOp::Close => ("close", self.close),
            GripperOp::Open => ("open", 0),
            other => panic!("unexpected gripper op {other:?}"),
        };
        let header = self.answer(name, h)?;
        Ok(GripperStatus {
            header,
            outcome,
            position: [0; 2],
            load: [0; 2],
            step: [0; 2],
            closed: [0; 2],
            clamped: [0; 2],
            device_time_ns: 0,
            reason: Reason::new("servo 7 overload"),
        })
    }
}

fn aborted_with(r: Result<TrialOutcome, TrialError>, want: &str) {
    match r {
        Err(TrialError::Aborted(why)) => assert!(why.contains(want), "{why}"),
        other => panic!("expected an abort with `{want}`, got {other:?}"),
    }
}

#[test]
fn seqs_are_index_times_16_plus_k_and_the_trace_is_the_seed() {
    assert_eq!(TrialMessage::Present.header(0, 9), Header::new(0, 9));
    assert_eq!(TrialMessage::AfterRelease.header(3, 9), Header::new(56, 9));
    assert_eq!(TrialMessage::Home.header(1000, 1).seq, 16_007);
}

#[test]
fn a_lift_runs_all_eight_steps_and_is_measured_after_the_release() {
    let mut s = Script::new();
    let o = run_trial(&mut s, &plan()).unwrap();
    assert!(o.success);
    assert!((o.ov_cm - 0.5).abs() < 1e-9, "{}", o.ov_cm);
    assert_eq!(
        s.names(),
        [
            "present", "before", "reach", "close", "lift", "after", "open", "home", "release"
        ]
    );
    let seqs: Vec<u64> = s.calls.iter().map(|c| c.1.seq).collect();
    assert_eq!(seqs, [48, 49, 50, 51, 52, 53, 54, 55, 56]);
    assert!(s.calls.iter().all(|c| c.1.trace_id == SEED));
    let action = plan().action;
    assert_eq!(
        s.arm_calls,
        [
            (S0Step::Reach, action, PAIR),
            (S0Step::Lift, action, PAIR),
            (S0Step::Home, action, PAIR)
        ]
    );
}

#[test]
fn an_object_left_on_the_table_is_a_failure_with_no_release_frame() {
    let mut s = Script::new();
    s.after = seen(&[object([0.1, 0.06, 1.0], 0.0)]);
    let o = run_trial(&mut s, &plan()).unwrap();
    assert!(!o.success);
    assert!((o.ov_cm - 6.0).abs() < 1e-9, "{}", o.ov_cm);
    assert_eq!(
        s.names(),
        [
            "present", "before", "reach", "close", "lift", "after", "open", "home"
        ]
    );
}

#[test]
fn a_refused_reach_skips_close_and_lift_but_is_measured_and_homed() {
    let mut s = Script::new();
    s.reach = (1, "no IK solution for the side approach");
    s.after = seen(&[object(AT, 0.0)]);
    let o = run_trial(&mut s, &plan()).unwrap();
    assert_eq!(
        o,
        TrialOutcome {
            success: false,
            ov_cm: 0.0
        }
    );
    assert_eq!(
        s.names(),
        ["present", "before", "reach", "after", "open", "home"]
    );
    // The after frame keeps its k: the same camera noise as in a reached trial.
    assert_eq!(s.calls[3].1.seq, 53);
}

#[test]
fn a_before_frame_without_exactly_one_object_aborts_before_the_arm_moves() {
    let mut s = Script::new();
    s.before = seen(&[object(AT, 0.0), object([0.3, 0.0, 1.0], 0.0)]);
    aborted_with(run_trial(&mut s, &plan()), "2 object(s) on the table");
    assert_eq!(s.names(), ["present", "before"]);
}

#[test]
fn a_failed_percept_aborts_with_its_reason() {
    let mut s = Script::new();
    s.after.outcome = PerceptOutcome::Failed as u32;
    s.after.reason = Reason::new("RANSAC found no plane");
    aborted_with(
        run_trial(&mut s, &plan()),
        "perception failed on the after-lift frame: RANSAC found no plane",
    );
}

#[test]
fn rig_faults_abort_naming_the_device() {
    let mut s = Script::new();
    s.lift = 1;
    aborted_with(
        run_trial(&mut s, &plan()),
        "arm refused the lift goal: no reach plan is pending",
    );
    let mut s = Script::new();
    s.reach = (2, "joint 2 stalled");
    aborted_with(
        run_trial(&mut s, &plan()),
        "arm faulted on the reach goal: joint 2 stalled",
    );
    let mut s = Script::new();
    s.close = 2;
    aborted_with(
        run_trial(&mut s, &plan()),
        "gripper faulted on the close command: servo 7 overload",
    );
    assert_eq!(s.names(), ["present", "before", "reach", "close"]);
    let mut s = Script::new();
    s.release = seen(&[]);
    aborted_with(
        run_trial(&mut s, &plan()),
        "not on the table after the release",
    );
}

#[test]
fn a_lost_reply_and_shutdown_pass_through_unchanged() {
    let mut s = Script::new();
    let timeout = TrialError::Aborted("gripper: no reply on `…/gripper/status`".into());
    s.lost = Some(("open", timeout.clone()));
    assert_eq!(run_trial(&mut s, &plan()), Err(timeout));
    let mut s = Script::new();
    s.lost = Some(("before", TrialError::Interrupted));
    assert_eq!(run_trial(&mut s, &plan()), Err(TrialError::Interrupted));
}

#[test]
fn a_reply_of_another_trace_is_refused() {
    for device in ["present", "before", "reach", "close", "home", "release"] {
        let mut s = Script::new();
        s.stray = Some(device);
        aborted_with(run_trial(&mut s, &plan()), "of trace 65261 with seq");
    }
}
