//! The arm-driver actor: serves arm goals over iceoryx2 on the configured backend.

use anyhow::Context as _;
use temper_protocol::arm::{ArmGoalTopic, ArmStatusTopic};
use temper_protocol::control::ActorKind;
use temper_runtime::channel::Role;
use temper_runtime::{Actor, ActorArgs, Flow, Receiver, RuntimeError, Sender};

use crate::backend::ArmBackend;
use crate::config::{Backend, Config};
use crate::driver::Driver;
use crate::sim::SimArm;

/// Runs the arm driver until shutdown: connects its backend, then answers every
/// [`ArmGoalTopic`] goal with an [`ArmStatusTopic`] status.
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    let cfg: Config = args.parse_config()?;
    let s = cfg.validate().context("arm-driver configuration")?;
    let actor = Actor::start(ActorKind::ArmDriver, args)?;
    match s.backend {
        Backend::Sim => {
            let arm = match SimArm::connect(&actor, s.connect_timeout, s.reply_timeout) {
                // Stopped before the simulator appeared: a clean exit, not a failure.
                Err(RuntimeError::Shutdown) => return Ok(()),
                r => r.context("connecting the sim arm backend to the rig's simulator")?,
            };
            serve(&actor, Driver::new(s.planner, arm, s.reach_tolerance_m))
        }
    }
}

fn serve<B: ArmBackend>(actor: &Actor, mut driver: Driver<B>) -> anyhow::Result<()> {
    let rx = Receiver::<ArmGoalTopic>::open(actor, Role::Serve)?;
    let tx = Sender::<ArmStatusTopic>::open(actor, Role::Serve)?;
    tracing::info!("arm driver serving `{}`", rx.name());
    actor.serve(&[&rx], || {
        while let Some(goal) = rx.try_recv()? {
            tx.send(driver.handle(&goal))?;
        }
        Ok::<_, anyhow::Error>(Flow::Continue)
    })?;
    Ok(())
}
