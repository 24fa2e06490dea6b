//! The actor shell: wires [`GripperService`] to iceoryx2 through temper-runtime.

use anyhow::Context;
use temper_protocol::control::ActorKind;
use temper_protocol::gripper::{GripperCommandTopic, GripperStatusTopic};
use temper_runtime::channel::{Receiver, Role, Sender};
use temper_runtime::{Actor, ActorArgs, Flow};

use crate::{BackendKind, Config, GripperBackend, GripperService, SimBackend};

/// Runs the gripper driver: serves `gripper/command` → `gripper/status` until shutdown.
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    let cfg: Config = args.parse_config()?;
    cfg.validate().context("gripper-driver configuration")?;
    let actor = Actor::start(ActorKind::GripperDriver, args)?;
    let _span = tracing::info_span!("gripper-driver", rig = actor.rig()).entered();
    // The backend first: once our command service exists, we can serve it.
    let backend = match cfg.backend {
        BackendKind::Sim => SimBackend::connect(
            &actor,
            cfg.servo_ids,
            cfg.connect_timeout()?,
            cfg.reply_timeout()?,
        )
        .context("connecting to the simulator's gripper bus")?,
    };
    serve(&actor, GripperService::new(cfg.fingers(), backend))
}

fn serve<B: GripperBackend>(actor: &Actor, mut service: GripperService<B>) -> anyhow::Result<()> {
    // One read at start, so the first status already carries real positions.
    match service.backend_mut().read() {
        Ok(r) => tracing::info!(?r, "gripper backend ready"),
        Err(e) => tracing::warn!("initial gripper read failed: {e}"),
    }
    let rx = Receiver::<GripperCommandTopic>::open(actor, Role::Serve)?;
    let tx = Sender::<GripperStatusTopic>::open(actor, Role::Serve)?;
    actor.serve(&[&rx], || {
        while let Some(cmd) = rx.try_recv()? {
            let status = service.handle(&cmd);
            if tx.send(status)? == 0 {
                tracing::warn!("gripper status {} reached no receiver", cmd.header.seq);
            }
        }
        Ok::<_, anyhow::Error>(Flow::Continue)
    })
}
