//! The arm-driver actor: serves arm goals over iceoryx2 on the configured backend, S1 coin
//! goals or S0 trial steps by the configured [`Mode`].

use anyhow::Context as _;
use temper_protocol::arm::{ArmGoalTopic, ArmStatusTopic};
use temper_protocol::control::ActorKind;
use temper_protocol::s0_trial::{S0ArmGoalTopic, S0ArmStatusTopic};
use temper_runtime::channel::Role;
use temper_runtime::{Actor, ActorArgs, Flow, Receiver, RuntimeError, Sender};

use crate::coin::backend::ArmBackend;
use crate::coin::driver::Driver;
use crate::coin::egm::EgmArm;
use crate::coin::sim::SimArm;
use crate::config::{Backend, Config, Mode};
use crate::graspability::backend::ToolBackend;
use crate::graspability::driver::S0Driver;
use crate::graspability::dynamixel::DynamixelJoints;
use crate::graspability::sim::SimTool;

/// Runs the arm driver until shutdown: connects its backend, then answers every goal of its
/// mode — [`ArmGoalTopic`] with [`ArmStatusTopic`] (`coin`), [`S0ArmGoalTopic`] with
/// [`S0ArmStatusTopic`] (`graspability`).
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    let cfg: Config = args.parse_config()?;
    let s = cfg.validate().context("arm-driver configuration")?;
    let actor = Actor::start(ActorKind::ArmDriver, args)?;
    match (s.mode, s.backend) {
        (Mode::Coin, Backend::Sim) => {
            let arm = match SimArm::connect(&actor, s.connect_timeout, s.reply_timeout) {
                // Stopped before the simulator appeared: a clean exit, not a failure.
                Err(RuntimeError::Shutdown) => return Ok(()),
                r => r.context("connecting the sim arm backend to the rig's simulator")?,
            };
            serve(&actor, Driver::new(s.planner, arm, s.reach_tolerance_m))
        }
        (Mode::Coin, Backend::AbbEgm) => {
            let watch = Box::new(|| {
                actor.heartbeat();
                actor.shutdown_requested()
            });
            let arm = EgmArm::open(&s.egm, s.planner.tool.tcp_m, s.reply_timeout, watch)
                .with_context(|| format!("opening the IRB 140's EGM link on {}", s.egm.bind))?;
            tracing::info!(
                "EGM link on {}, controller {}",
                s.egm.bind,
                s.egm.controller
            );
            serve(&actor, Driver::new(s.planner, arm, s.reach_tolerance_m))
        }
        (Mode::Graspability, Backend::Sim) => {
            let tool = match SimTool::connect(&actor, s.connect_timeout, s.reply_timeout) {
                Err(RuntimeError::Shutdown) => return Ok(()),
                r => r.context("connecting the S0 sim arm backend to the rig's simulator")?,
            };
            // The Dynamixel arm's joint grid on the sim rig too: the same goals either way.
            let driver = S0Driver::new(
                s.motion,
                tool,
                f64::from(s.reach_tolerance_m),
                s.orientation_tolerance_rad,
            )
            .with_joint_grid(s.dynamixel.grid());
            serve_s0(&actor, driver)
        }
        (Mode::Graspability, Backend::Dynamixel) => {
            let joints = DynamixelJoints::open(&s.dynamixel).with_context(|| {
                format!("opening the arm's Dynamixel bus {}", s.dynamixel.bus.port)
            })?;
            let driver = S0Driver::new(
                s.motion,
                joints,
                f64::from(s.reach_tolerance_m),
                s.orientation_tolerance_rad,
            )
            .with_joint_grid(s.dynamixel.grid());
            serve_s0(&actor, driver)
        }
        // Refused by `Config::validate`.
        (Mode::Coin, Backend::Dynamixel) => {
            anyhow::bail!("the dynamixel arm backend drives S0's Cyton (mode `graspability`)")
        }
        (Mode::Graspability, Backend::AbbEgm) => {
            anyhow::bail!("the abb-egm arm backend drives S1's IRB 140 (mode `coin`)")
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

fn serve_s0<B: ToolBackend>(actor: &Actor, mut driver: S0Driver<B>) -> anyhow::Result<()> {
    let rx = Receiver::<S0ArmGoalTopic>::open(actor, Role::Serve)?;
    let tx = Sender::<S0ArmStatusTopic>::open(actor, Role::Serve)?;
    tracing::info!("arm driver serving S0 goals on `{}`", rx.name());
    actor.serve(&[&rx], || {
        while let Some(goal) = rx.try_recv()? {
            if tx.send(driver.handle(&goal))? == 0 {
                tracing::warn!("S0 arm status {} reached no receiver", goal.header.seq);
            }
        }
        Ok::<_, anyhow::Error>(Flow::Continue)
    })?;
    Ok(())
}
