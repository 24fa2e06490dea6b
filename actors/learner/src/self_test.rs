//! A rig's self-test (DESIGN "Rigs, leases and scheduling"): the orchestrator runs it when a
//! rig starts, after a restart and after a fault, before the rig's next lease. It drives the
//! arm to reachable goals and checks where it went, checks that an unreachable goal is
//! refused, and checks that the camera sees the table. A rig that fails is quarantined.
//!
//! The checks are pure over the rig's ports ([`TrialPorts`] for S0, [`CoinRig`] for S1); the
//! process (`{"kind": "self-test", …}`) connects them to the rig's actors.

use std::time::Duration;

use serde::{Deserialize, Serialize};
use temper_protocol::Header;
use temper_protocol::arm::{ArmMotion, ArmOutcome};
use temper_protocol::gripper::GripperOp;
use temper_protocol::percept::PerceptOutcome;
use temper_protocol::s0_trial::S0Step;
use temper_protocol::s0_world::ObjectKind;

use temper_protocol::control::{ActorKind, Report, ReportTopic};
use temper_runtime::channel::Role;
use temper_runtime::{Actor, ActorArgs, ControlSender};

use crate::process_rig::{ProcessRig, Timing};
use crate::reporting::{interrupted_or, report, wait_for_release};
use crate::rig::{CoinRig, RigError, Verdict};
use crate::s0::{GraspAction, TrialError};
use crate::s0_config::PairSourceSetting;
use crate::s0_process_rig::ProcessTrialRig;
use crate::s0_trial::{TrialPorts, echoes};

/// Which rig the self-test checks, and how long it waits for it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SelfTestConfig {
    /// The rig's experiment kind: `"graspability"` (S0) or `"coin"` (S1).
    pub rig: RigProblem,
    /// How long to wait for the rig's actors at start, s.
    pub connect_timeout_s: f64,
    /// How long to wait for each reply, s.
    pub reply_timeout_s: f64,
    /// Where an S0 rig's grasp planning takes its pairs from (the experiment's source).
    pub pair_source: PairSourceSetting,
    /// The object an S0 rig's checks plan and reach for: a real rig's own (the one on its
    /// table), else the cube.
    pub object: ObjectKind,
}

impl Default for SelfTestConfig {
    fn default() -> Self {
        Self {
            rig: RigProblem::Graspability,
            connect_timeout_s: 20.0,
            reply_timeout_s: 10.0,
            pair_source: PairSourceSetting::Fixture,
            object: ObjectKind::Cube,
        }
    }
}

/// The kinds of rig.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RigProblem {
    /// An S0 rig: arm, gripper, depth camera, perception, grasp planning.
    Graspability,
    /// An S1 rig: gripper, arm, coin camera.
    Coin,
}

/// The trace id of the self-test's requests, so its traffic is easy to find in a trace.
pub const SELF_TEST_TRACE: u64 = 0x5e1f_7e57;

/// How far a reached pose may lie from the goal pair's midpoint, m: the arm closes 1.5 cm below
/// a pair (never below 2 cm), so a healthy arm ends within a few centimetres of it.
pub const REACH_TOLERANCE_M: f64 = 0.05;

/// How far the home pose may differ between two homings, m.
pub const HOME_TOLERANCE_M: f64 = 0.001;

/// A goal pair no Cyton reaches: 3 m from the table's origin.
pub const UNREACHABLE: [f64; 6] = [3.0, 0.0, 0.05, 3.0, 0.06, 0.05];

fn failed<T>(why: String) -> Result<T, String> {
    Err(why)
}

fn trial(e: TrialError) -> String {
    match e {
        TrialError::Aborted(why) => why,
        TrialError::Interrupted => "interrupted".into(),
    }
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The S0 checks on a rig presenting `object`, whose grasp planning gave `pair` for it. Returns
/// what was checked, or the first check that failed and why.
pub fn s0_checks<P: TrialPorts>(
    ports: &mut P,
    object: ObjectKind,
    pair: [f64; 6],
) -> Result<String, String> {
    let mut seq = 0u64;
    let mut next = || {
        seq += 1;
        Header::new(seq, SELF_TEST_TRACE)
    };
    let h = next();
    echoes(
        ports.present(h, SELF_TEST_TRACE, object).map_err(trial)?,
        &h,
        "simulator",
    )
    .map_err(trial)?;
    let h = next();
    let seen = echoes(ports.frame(h).map_err(trial)?, &h, "perception").map_err(trial)?;
    if PerceptOutcome::from_wire(seen.outcome) != Some(PerceptOutcome::Seen) {
        return failed(format!(
            "the camera does not see the table: {}",
            seen.reason.as_str()
        ));
    }
    let mut arm = |step: S0Step, goal: [f64; 6]| {
        let h = next();
        let status = echoes(
            ports
                .arm(h, step, GraspAction::ALL[0], goal)
                .map_err(trial)?,
            &h,
            "arm",
        )
        .map_err(trial)?;
        Ok::<_, String>((ArmOutcome::from_wire(status.outcome), status))
    };
    let (outcome, home) = arm(S0Step::Home, pair)?;
    if outcome != Some(ArmOutcome::Reached) {
        return failed(format!(
            "the arm does not go home: {}",
            home.reason.as_str()
        ));
    }
    let (outcome, reach) = arm(S0Step::Reach, pair)?;
    if outcome != Some(ArmOutcome::Reached) {
        return failed(format!(
            "the arm does not reach a planned grasp: {}",
            reach.reason.as_str()
        ));
    }
    let mid = [
        (pair[0] + pair[3]) / 2.0,
        (pair[1] + pair[4]) / 2.0,
        (pair[2] + pair[5]) / 2.0,
    ];
    let off = distance(&reach.tool_pose[..3], &mid);
    if off > REACH_TOLERANCE_M {
        return failed(format!(
            "the arm reports {:.3} m from the grasp it reached (more than {REACH_TOLERANCE_M} m)",
            off
        ));
    }
    let (outcome, back) = arm(S0Step::Home, pair)?;
    let drift = distance(&back.tool_pose[..3], &home.tool_pose[..3]);
    if outcome != Some(ArmOutcome::Reached) || drift > HOME_TOLERANCE_M {
        return failed(format!(
            "the arm does not return home ({:?}, {drift:.4} m off): {}",
            outcome,
            back.reason.as_str()
        ));
    }
    let (outcome, far) = arm(S0Step::Reach, UNREACHABLE)?;
    if outcome != Some(ArmOutcome::Refused) {
        return failed(format!(
            "the arm did not refuse a goal 3 m away (outcome {outcome:?}: {})",
            far.reason.as_str()
        ));
    }
    let h = next();
    echoes(
        ports.gripper(h, GripperOp::Open).map_err(trial)?,
        &h,
        "gripper",
    )
    .map_err(trial)?;
    Ok(format!(
        "camera sees the table; arm reached a grasp ({off:.3} m off) and home twice \
         ({drift:.4} m apart), refused a goal 3 m away; gripper opens"
    ))
}

/// The coin (S1) checks over a rig. Returns what was checked, or the first failure and why.
pub fn coin_checks<R: CoinRig>(rig: &mut R) -> Result<String, String> {
    let peer = |e: RigError| e.to_string();
    rig.reset_scene(SELF_TEST_TRACE).map_err(peer)?;
    let Some(coin) = rig.read_camera().map_err(peer)?.coin else {
        return failed("the camera does not see the coin on the table".into());
    };
    rig.arm(ArmMotion::Home, coin.position_mm).map_err(peer)?;
    rig.arm(ArmMotion::OverTarget, coin.position_mm)
        .map_err(peer)?;
    match rig.arm(ArmMotion::OverTarget, [5000.0, 5000.0]) {
        Err(RigError::Peer {
            verdict: Verdict::Refused,
            ..
        }) => {}
        Err(e) => return failed(format!("the arm failed on a goal 5 m away: {e}")),
        Ok(()) => return failed("the arm did not refuse a goal 5 m away".into()),
    }
    let open = rig.open_gripper().map_err(peer)?;
    if open.step != [0, 0] || open.closed.iter().any(|&c| c) {
        return failed(format!(
            "the gripper does not open: steps {:?}, closed {:?}",
            open.step, open.closed
        ));
    }
    rig.arm(ArmMotion::Home, coin.position_mm).map_err(peer)?;
    Ok(format!(
        "camera sees the coin at {:?} mm; arm went home and over it, refused a goal 5 m away; \
         gripper opens",
        coin.position_mm
    ))
}

/// The longest `detail` a [`Report::SelfTest`] carries (the report topic's messages are small).
const MAX_DETAIL: usize = 600;

/// Runs the self-test process on rig `args.rig`: connects to its actors, runs the checks of
/// its kind, reports the result to the orchestrator and waits for its release. Exits with an
/// error when a check failed (after reporting which).
pub(crate) fn run(args: &ActorArgs, config: SelfTestConfig) -> anyhow::Result<()> {
    let positive = |v: f64| Duration::try_from_secs_f64(v).ok().filter(|d| !d.is_zero());
    let (Some(connect), Some(reply)) = (
        positive(config.connect_timeout_s),
        positive(config.reply_timeout_s),
    ) else {
        anyhow::bail!("self-test timeouts must be positive, finite seconds");
    };
    let timing = Timing {
        connect,
        reply,
        spin: Duration::ZERO,
    };
    let actor = Actor::start(ActorKind::Learner, args)?;
    let result = match config.rig {
        RigProblem::Graspability => s0_rig(&actor, timing, config.pair_source, config.object),
        RigProblem::Coin => ProcessRig::connect(&actor, timing)
            .map_err(|e| format!("cannot connect to the rig: {e}"))
            .and_then(|mut rig| coin_checks(&mut rig)),
    };
    if actor.shutdown_requested() {
        anyhow::bail!("interrupted");
    }
    let reports = ControlSender::<ReportTopic>::open(&actor, Role::Connect(timing.connect))
        .map_err(interrupted_or)?;
    let (passed, mut detail) = match &result {
        Ok(what) => (true, what.clone()),
        Err(why) => (false, why.clone()),
    };
    if detail.len() > MAX_DETAIL {
        let mut cut = MAX_DETAIL;
        while !detail.is_char_boundary(cut) {
            cut -= 1;
        }
        detail.truncate(cut);
    }
    tracing::info!(rig = actor.rig(), passed, detail, "self-test done");
    report(
        &reports,
        &Report::SelfTest {
            rig: actor.rig().to_string(),
            passed,
            detail,
        },
    )?;
    wait_for_release(&actor);
    result
        .map(|_| ())
        .map_err(|why| anyhow::anyhow!("self-test failed: {why}"))
}

/// The S0 checks over the rig's processes, on `object` and its first planned pair.
fn s0_rig(
    actor: &Actor,
    timing: Timing,
    source: PairSourceSetting,
    object: ObjectKind,
) -> Result<String, String> {
    let mut rig = ProcessTrialRig::connect(actor, timing, object, 0.04)
        .map_err(|e| format!("cannot connect to the rig: {e}"))?;
    rig.load_pairs(source, SELF_TEST_TRACE)
        .map_err(|e| format!("grasp planning: {e}"))?;
    let pair = *rig
        .pairs()
        .first()
        .ok_or_else(|| format!("grasp planning gave no pairs for the {}", object.name()))?;
    s0_checks(&mut rig, object, pair)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fake_rig::{FakeRig, Pick};

    #[test]
    fn a_healthy_coin_rig_passes() {
        let mut rig = FakeRig::new(Pick::Never);
        rig.reach_mm = 500.0;
        let ok = coin_checks(&mut rig).unwrap();
        assert!(ok.contains("refused a goal 5 m away"), "{ok}");
    }

    #[test]
    fn a_coin_rig_whose_arm_takes_any_goal_fails_and_says_so() {
        let mut rig = FakeRig::new(Pick::Never);
        let why = coin_checks(&mut rig).unwrap_err();
        assert_eq!(why, "the arm did not refuse a goal 5 m away");
    }

    #[test]
    fn a_coin_rig_that_sees_no_coin_fails_before_moving() {
        let mut rig = FakeRig::new(Pick::Never);
        rig.coin_at_start = false;
        let why = coin_checks(&mut rig).unwrap_err();
        assert!(why.contains("does not see the coin"), "{why}");
        assert!(
            !rig.calls
                .iter()
                .any(|c| matches!(c, crate::fake_rig::Call::Arm(..)))
        );
    }
}
