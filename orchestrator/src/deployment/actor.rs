//! One actor process, whatever starts it (`temper actor`, or the Python package's
//! `python -m temper._actor`): the stop handlers first, then its kind's `run`.

use temper_protocol::control::ActorKind;
use temper_runtime::ActorArgs;
use temper_runtime::shutdown::Shutdown;

/// Runs an actor of `kind` with `args` until it ends. Its SIGINT/SIGTERM handlers (and its
/// parent-death signal) are installed before anything else, so a stop request is seen however
/// early it comes; an actor stopped by one, even in the middle of starting, stops cleanly.
pub fn serve_actor(kind: ActorKind, args: &ActorArgs) -> anyhow::Result<()> {
    let _ = Shutdown::install();
    match run_actor(kind, args) {
        Err(e) if Shutdown::signalled() => {
            tracing::info!("{kind} of {} stopped: {e:#}", args.rig);
            Ok(())
        }
        result => result.map_err(|e| e.context(format!("actor {kind} of {}", args.rig))),
    }
}

/// The `run` of `kind`'s crate.
fn run_actor(kind: ActorKind, args: &ActorArgs) -> anyhow::Result<()> {
    match kind {
        ActorKind::Simulator => temper_simulator::run(args),
        ActorKind::GripperDriver => temper_gripper_driver::run(args),
        ActorKind::ArmDriver => temper_arm_driver::run(args),
        ActorKind::Camera => temper_camera::run(args),
        ActorKind::Learner => temper_learner::run(args),
        ActorKind::Perception => temper_perception::run(args),
        ActorKind::GraspPlanning => temper_grasp_planning::run(args),
        ActorKind::Presenter => crate::deployment::presenter::run(args),
        ActorKind::Recorder => temper_recorder::run(args),
        ActorKind::Orchestrator => {
            anyhow::bail!("`orchestrator` is the control plane, not an actor: use `temper run`")
        }
    }
}
