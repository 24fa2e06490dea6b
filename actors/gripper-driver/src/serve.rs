//! The actor shell: wires [`GripperService`] or [`CytonGripper`] to iceoryx2 through
//! temper-runtime.

use anyhow::Context;
use temper_protocol::Header;
use temper_protocol::control::ActorKind;
use temper_protocol::gripper::{
    GripperCommand, GripperCommandTopic, GripperOp, GripperStatus, GripperStatusTopic,
};
use temper_runtime::channel::{Receiver, Role, Sender};
use temper_runtime::{Actor, ActorArgs, Flow};

use crate::{
    BackendKind, Config, CytonGripper, DynamixelCyton, DynamixelFingers, GripperBackend,
    GripperModel, GripperService, ServoBackend, SimBackend, SimCytonBackend,
};

/// Runs the gripper driver: serves `gripper/command` → `gripper/status` until shutdown, with
/// the configured [`GripperModel`].
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    let cfg: Config = args.parse_config()?;
    cfg.validate().context("gripper-driver configuration")?;
    let actor = Actor::start(ActorKind::GripperDriver, args)?;
    let _span = tracing::info_span!("gripper-driver", rig = actor.rig()).entered();
    // The backend first: once our command service exists, we can serve it.
    match (cfg.model, cfg.backend) {
        (GripperModel::TwoFinger, BackendKind::Sim) => {
            let backend = SimBackend::connect(
                &actor,
                cfg.servo_ids,
                cfg.connect_timeout(),
                cfg.reply_timeout(),
            )
            .context("connecting to the simulator's gripper bus")?;
            serve_two_finger(&actor, GripperService::new(cfg.fingers(), backend))
        }
        (GripperModel::Cyton, BackendKind::Sim) => {
            let backend =
                SimCytonBackend::connect(&actor, cfg.connect_timeout(), cfg.reply_timeout())
                    .context("connecting to the simulator's gripper bus")?;
            serve_cyton(&actor, CytonGripper::new(backend))
        }
        (GripperModel::TwoFinger, BackendKind::Dynamixel) => {
            let backend = DynamixelFingers::open(&cfg.dynamixel, cfg.servo_ids, &cfg.fingers)
                .with_context(|| format!("opening the Dynamixel bus {}", cfg.dynamixel.port))?;
            serve_two_finger(&actor, GripperService::new(cfg.fingers(), backend))
        }
        (GripperModel::Cyton, BackendKind::Dynamixel) => {
            let backend = DynamixelCyton::open(&cfg.dynamixel)
                .with_context(|| format!("opening the Dynamixel bus {}", cfg.dynamixel.port))?;
            serve_cyton(&actor, CytonGripper::new(backend))
        }
    }
}

fn serve_cyton<B: ServoBackend>(actor: &Actor, mut gripper: CytonGripper<B>) -> anyhow::Result<()> {
    // One query at start, so the first status already carries real positions.
    let first = GripperCommand {
        header: Header::new(0, 0),
        op: GripperOp::Query as u32,
        action: 0,
    };
    let st = gripper.handle(&first);
    tracing::info!(position = st.position[0], reason = ?st.reason, "cyton gripper ready");
    serve(actor, |cmd| gripper.handle(cmd))
}

fn serve_two_finger<B: GripperBackend>(
    actor: &Actor,
    mut service: GripperService<B>,
) -> anyhow::Result<()> {
    // One read at start, so the first status already carries real positions.
    match service.backend_mut().read() {
        Ok(r) => tracing::info!(?r, "gripper backend ready"),
        Err(e) => tracing::warn!("initial gripper read failed: {e}"),
    }
    serve(actor, |cmd| service.handle(cmd))
}

fn serve(
    actor: &Actor,
    mut handle: impl FnMut(&GripperCommand) -> GripperStatus,
) -> anyhow::Result<()> {
    let rx = Receiver::<GripperCommandTopic>::open(actor, Role::Serve)?;
    let tx = Sender::<GripperStatusTopic>::open(actor, Role::Serve)?;
    actor.serve(&[&rx], || {
        while let Some(cmd) = rx.try_recv()? {
            let status = handle(&cmd);
            if tx.send(status)? == 0 {
                tracing::warn!("gripper status {} reached no receiver", cmd.header.seq);
            }
        }
        Ok::<_, anyhow::Error>(Flow::Continue)
    })
}
