//! The actor shell: the world behind iceoryx2 services, the smart camera's UDP socket and, in
//! emulator mode, the servo buses on pseudo-terminals ([`crate::SharedRig`] says why they
//! share the state through locks).

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use temper_protocol::arm::{SimArmCommandTopic, SimArmStateTopic};
use temper_protocol::control::ActorKind;
use temper_protocol::s0_scene::{ObjectResetTopic, WorldRequestTopic, WorldStateTopic};
use temper_protocol::s0_trial::{SimToolCommandTopic, SimToolStateTopic};
use temper_protocol::scene::{SceneReady, SceneReadyTopic, SceneResetTopic};
use temper_protocol::servo::{GripperBusStateTopic, GripperBusWriteTopic};
use temper_runtime::channel::{Receiver, Role, Sender};
use temper_runtime::{Actor, ActorArgs, Flow};

use temper_sim_world::coin::{Motion, World};
use temper_sim_world::graspability::RigState;

use crate::coin::{SmartCamera, serve_arm};
use crate::config::Config;
use crate::emulated_bus::EmulatedBuses;
use crate::graspability::{serve_object_reset, serve_tool, serve_world};
use crate::rig_bus::serve_rig_bus;
use crate::shared_rig::{RigGuard, SharedRig};

/// Runs the simulator of one rig: serves scene resets (S1 coin and S0 object), the gripper's
/// servo bus (S1 fingers and the S0 Cyton gripper), the arm's sim links (S1 moves and the S0
/// tool) and the world state over iceoryx2, the smart camera over UDP and, with `servo_bus`,
/// the servos as Dynamixels on pseudo-terminals, until shutdown.
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    let cfg: Config = args.parse_config()?;
    cfg.validate()?;
    let actor = Actor::start(ActorKind::Simulator, args)?;
    let _span = tracing::info_span!("simulator", rig = actor.rig()).entered();
    let rig = RigState::new(&cfg.s0_rig, &cfg.present).context("S0 object shapes")?;
    let shared = SharedRig::new(World::new(&cfg.world()), rig);
    let camera = SmartCamera::spawn(&cfg.smart_camera, Arc::clone(shared.world()))?;
    tracing::info!(
        addr = %camera.local_addr(),
        mode = ?cfg.smart_camera.mode,
        "smart camera bound"
    );
    // Before the services: a driver started once they appear finds its pty path written.
    let buses = match &cfg.servo_bus {
        Some(b) => Some(
            EmulatedBuses::spawn(b, cfg.gripper.servo_ids, &shared)
                .context("emulated servo bus")?,
        ),
        None => None,
    };

    let egm = match &cfg.egm {
        Some(e) => Some(
            e.spawn(&cfg.arm, !cfg.realtime, &shared)
                .context("emulated EGM controller")?,
        ),
        None => None,
    };

    let scene_rx = Receiver::<SceneResetTopic>::open(&actor, Role::Serve)?;
    let scene_tx = Sender::<SceneReadyTopic>::open(&actor, Role::Serve)?;
    // The bus's write side first: a driver that sees the state service can already be heard.
    let bus_rx = Receiver::<GripperBusWriteTopic>::open(&actor, Role::Serve)?;
    let bus_tx = Sender::<GripperBusStateTopic>::open(&actor, Role::Serve)?;
    let arm_rx = Receiver::<SimArmCommandTopic>::open(&actor, Role::Serve)?;
    let arm_tx = Sender::<SimArmStateTopic>::open(&actor, Role::Serve)?;
    let object_rx = Receiver::<ObjectResetTopic>::open(&actor, Role::Serve)?;
    let world_rx = Receiver::<WorldRequestTopic>::open(&actor, Role::Serve)?;
    let world_tx = Sender::<WorldStateTopic>::open(&actor, Role::Serve)?;
    let tool_rx = Receiver::<SimToolCommandTopic>::open(&actor, Role::Serve)?;
    let tool_tx = Sender::<SimToolStateTopic>::open(&actor, Role::Serve)?;
    let servo_ids = cfg.gripper.servo_ids;

    let result = actor.serve(
        &[&scene_rx, &bus_rx, &arm_rx, &object_rx, &world_rx, &tool_rx],
        || {
            while let Some(req) = object_rx.try_recv()? {
                let _s = tracing::debug_span!("object", trace = req.header.trace_id).entered();
                let ready = {
                    let mut g = lock(&shared)?;
                    serve_object_reset(&g.world, &mut g.s0, &req)
                };
                scene_tx.send(ready)?;
            }
            while let Some(req) = world_rx.try_recv()? {
                let state = {
                    let g = lock(&shared)?;
                    serve_world(&g.world, &g.s0, &req)
                };
                world_tx.send(state)?;
            }
            while let Some(req) = tool_rx.try_recv()? {
                let _s = tracing::debug_span!("tool", trace = req.header.trace_id).entered();
                let (state, motion) = {
                    let mut g = lock(&shared)?;
                    serve_tool(&mut g.world, &mut g.s0, &req)
                };
                pace(&actor, cfg.realtime, motion.duration);
                tool_tx.send(state)?;
            }
            while let Some(req) = scene_rx.try_recv()? {
                let _s = tracing::debug_span!("scene", trace = req.header.trace_id).entered();
                let mut g = lock(&shared)?;
                let w = &mut g.world;
                w.reset(req.episode_seed);
                tracing::debug!(seed = req.episode_seed, coin = ?w.coin(), "scene reset");
                let ready = SceneReady {
                    header: req.header.reply(),
                    sim_time_ns: w.sim_time_ns(),
                };
                drop(g);
                scene_tx.send(ready)?;
            }
            while let Some(req) = bus_rx.try_recv()? {
                let _s = tracing::debug_span!("gripper_bus", trace = req.header.trace_id).entered();
                let (state, motion) = {
                    let mut g = lock(&shared)?;
                    serve_rig_bus(&mut g.world, &mut g.s0, servo_ids, &req)
                };
                report(&motion);
                pace(&actor, cfg.realtime, motion.duration);
                bus_tx.send(state)?;
            }
            while let Some(req) = arm_rx.try_recv()? {
                let _s = tracing::debug_span!("arm", trace = req.header.trace_id).entered();
                let (state, motion) = serve_arm(&mut lock(&shared)?.world, &req);
                report(&motion);
                pace(&actor, cfg.realtime, motion.duration);
                arm_tx.send(state)?;
            }
            if buses.as_ref().is_some_and(|b| !b.are_running()) {
                anyhow::bail!("an emulated servo bus stopped serving");
            }
            if egm.as_ref().is_some_and(|e| !e.is_running()) {
                anyhow::bail!("the emulated EGM controller stopped serving");
            }
            Ok::<_, anyhow::Error>(Flow::Continue)
        },
    );
    drop(buses);
    drop(egm);
    camera.stop();
    result
}

fn lock(shared: &SharedRig) -> anyhow::Result<RigGuard<'_>> {
    shared.lock().context("simulator world")
}

/// Logs the episode's extraction attempt when `motion` made it.
pub(crate) fn report(motion: &Motion) {
    if let Some(e) = motion.extraction {
        tracing::debug!(
            picked = e.picked,
            asynchrony = e.asynchrony,
            p = e.probability,
            "extraction attempt"
        );
    }
}

/// With `realtime`, waits out the simulated duration, in slices that keep the heartbeat going
/// and give way to shutdown.
fn pace(actor: &Actor, realtime: bool, duration: Duration) {
    if !realtime {
        return;
    }
    let end = Instant::now() + duration;
    loop {
        let left = end.saturating_duration_since(Instant::now());
        if left.is_zero() || actor.shutdown_requested() {
            return;
        }
        std::thread::sleep(left.min(Duration::from_millis(100)));
        actor.heartbeat();
    }
}
