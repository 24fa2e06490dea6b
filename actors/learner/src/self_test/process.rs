//! The self-test process (`{"kind": "self-test", …}`): connects to the rig's actors, asks them
//! in order ([`s0_checks`] over any [`TrialPorts`], [`coin_checks`] over any [`CoinRig`]),
//! judges each answer with [`super::checks`], and reports the result to the orchestrator.

use temper_coin::CoinRig;
use temper_graspability::GraspAction;
use temper_protocol::Header;
use temper_protocol::arm::ArmMotion;
use temper_protocol::control::{ActorKind, Report};
use temper_protocol::gripper::GripperOp;
use temper_protocol::s0_trial::S0Step;
use temper_protocol::s0_world::ObjectKind;
use temper_runtime::{Actor, ActorArgs};

use super::checks::{
    self, CheckFailed, SELF_TEST_TRACE, UNREACHABLE, UNREACHABLE_MM, coin_passed, s0_passed,
};
use super::config::{RigProblem, SelfTestConfig};
use crate::coin::ProcessRig;
use crate::graspability::trial::echoes;
use crate::graspability::{PairSourceSetting, ProcessTrialRig, TrialPorts};
use crate::link::Timing;
use crate::reporting::{Reports, interrupted_or, report, wait_for_release};
use crate::rig_error::RigError;

/// The S0 checks on a rig presenting `object`, whose grasp planning gave `pair` for it: the
/// camera sees the table, the arm goes home, reaches the grasp, comes back to the same home,
/// refuses a goal 3 m away, and the gripper opens. Returns what was checked, or the first
/// check that failed.
pub fn s0_checks<P: TrialPorts>(
    ports: &mut P,
    object: ObjectKind,
    pair: [f64; 6],
) -> Result<String, CheckFailed> {
    let mut seq = 0u64;
    let mut next = || {
        seq += 1;
        Header::new(seq, SELF_TEST_TRACE)
    };
    let h = next();
    echoes(ports.present(h, SELF_TEST_TRACE, object)?, &h, "simulator")?;
    let h = next();
    checks::table_seen(&echoes(ports.frame(h)?, &h, "perception")?)?;
    let mut arm = |step: S0Step, goal: [f64; 6]| {
        let h = next();
        let status = ports.arm(h, step, GraspAction::ALL[0], goal)?;
        Ok::<_, CheckFailed>(echoes(status, &h, "arm")?)
    };
    let home = arm(S0Step::Home, pair)?;
    checks::went_home(&home)?;
    let off = checks::reached_grasp(&arm(S0Step::Reach, pair)?, pair)?;
    let drift = checks::returned_home(&arm(S0Step::Home, pair)?, &home)?;
    checks::refused_far_grasp(&arm(S0Step::Reach, UNREACHABLE)?)?;
    let h = next();
    echoes(ports.gripper(h, GripperOp::Open)?, &h, "gripper")?;
    Ok(s0_passed(off, drift))
}

/// The coin (S1) checks over a rig: the camera sees the coin, the arm goes home and over it,
/// refuses a target 5 m away, and the gripper opens. Returns what was checked, or the first
/// check that failed.
pub fn coin_checks<R: CoinRig<Error = RigError>>(rig: &mut R) -> Result<String, CheckFailed> {
    rig.reset_scene(SELF_TEST_TRACE)?;
    let coin = checks::coin_seen(&rig.read_camera()?)?;
    rig.arm(ArmMotion::Home, coin.position_mm)?;
    rig.arm(ArmMotion::OverTarget, coin.position_mm)?;
    checks::refused_far_target(rig.arm(ArmMotion::OverTarget, UNREACHABLE_MM))?;
    checks::gripper_opened(&rig.open_gripper()?)?;
    rig.arm(ArmMotion::Home, coin.position_mm)?;
    Ok(coin_passed(&coin))
}

/// `text` cut to what a [`Report::SelfTest`] carries.
fn report_detail(text: String) -> String {
    crate::reporting::cut_to_report(text)
}

/// Runs the self-test process on rig `args.rig`: connects to its actors, runs the checks of
/// its kind, reports the result to the orchestrator and waits for its release. Exits with an
/// error when a check failed (after reporting which).
pub(crate) fn run(args: &ActorArgs, config: SelfTestConfig) -> anyhow::Result<()> {
    let timing = config.timing();
    let actor = Actor::start(ActorKind::Learner, args)?;
    let result = match config.rig {
        RigProblem::Graspability => s0_rig(&actor, timing, config.pair_source, config.object),
        RigProblem::Coin => ProcessRig::connect(&actor, timing)
            .map_err(|e| CheckFailed::Connect(e.to_string()))
            .and_then(|mut rig| coin_checks(&mut rig)),
    };
    if actor.shutdown_requested() {
        anyhow::bail!("interrupted");
    }
    let reports =
        Reports::open(&actor, timing.connect, args.config.as_deref()).map_err(interrupted_or)?;
    let (passed, detail) = match &result {
        Ok(what) => (true, report_detail(what.clone())),
        Err(why) => (false, report_detail(why.to_string())),
    };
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
) -> Result<String, CheckFailed> {
    let mut rig = ProcessTrialRig::connect(actor, timing, object, 0.04)
        .map_err(|e| CheckFailed::Connect(e.to_string()))?;
    rig.load_pairs(source, SELF_TEST_TRACE)?;
    let pair = *rig
        .pairs()
        .first()
        .ok_or(CheckFailed::NoPairs(object.name()))?;
    s0_checks(&mut rig, object, pair)
}

#[cfg(test)]
mod tests {
    use temper_coin::{CameraReading, CoinSighting, FingerState};
    use temper_protocol::gripper::FingerAction;

    use super::*;
    use crate::rig_error::{Declined, Device};

    /// A coin rig whose arm reaches `reach_mm` from the table's origin, and which remembers the
    /// arm's goals.
    struct CoinWorld {
        coin: bool,
        reach_mm: f32,
        arm_calls: Vec<ArmMotion>,
    }

    impl CoinWorld {
        fn new(coin: bool, reach_mm: f32) -> Self {
            Self {
                coin,
                reach_mm,
                arm_calls: Vec::new(),
            }
        }
    }

    const OPEN: FingerState = FingerState {
        step: [0, 0],
        closed: [false, false],
        clamped: [false, false],
        device_time_ns: 0,
    };

    impl CoinRig for CoinWorld {
        type Error = RigError;

        fn reset_scene(&mut self, _: u64) -> Result<(), RigError> {
            Ok(())
        }

        fn read_camera(&mut self) -> Result<CameraReading, RigError> {
            Ok(CameraReading {
                coin: self.coin.then_some(CoinSighting {
                    position_mm: [12.5, -40.0],
                    diameter_mm: 28.0,
                }),
                malformed_datagrams: 0,
            })
        }

        fn arm(&mut self, motion: ArmMotion, target_mm: [f32; 2]) -> Result<(), RigError> {
            self.arm_calls.push(motion);
            if target_mm[0].hypot(target_mm[1]) > self.reach_mm {
                return Err(RigError::Peer {
                    device: Device::Arm,
                    declined: Declined::Refused,
                    reason: "target outside the envelope".into(),
                });
            }
            Ok(())
        }

        fn open_gripper(&mut self) -> Result<FingerState, RigError> {
            Ok(OPEN)
        }

        fn step(&mut self, _: FingerAction) -> Result<FingerState, RigError> {
            Ok(OPEN)
        }
    }

    #[test]
    fn a_healthy_coin_rig_passes() {
        let ok = coin_checks(&mut CoinWorld::new(true, 500.0)).unwrap();
        assert!(ok.contains("refused a goal 5 m away"), "{ok}");
    }

    #[test]
    fn a_coin_rig_whose_arm_takes_any_goal_fails_and_says_so() {
        let why = coin_checks(&mut CoinWorld::new(true, f32::INFINITY)).unwrap_err();
        assert_eq!(why.to_string(), "the arm did not refuse a goal 5 m away");
    }

    #[test]
    fn a_coin_rig_that_sees_no_coin_fails_before_moving() {
        let mut rig = CoinWorld::new(false, 500.0);
        let why = coin_checks(&mut rig).unwrap_err();
        assert!(matches!(why, CheckFailed::CoinNotSeen), "{why}");
        assert!(rig.arm_calls.is_empty());
    }

    #[test]
    fn a_long_detail_is_cut_at_a_character_boundary() {
        assert_eq!(report_detail("short".into()), "short");
        let long = "é".repeat(400);
        let cut = report_detail(long);
        assert!(
            cut.len() <= crate::reporting::MAX_REPORT_TEXT
                && cut.len() >= crate::reporting::MAX_REPORT_TEXT - 1
        );
        assert!(cut.chars().all(|c| c == 'é'));
    }
}
