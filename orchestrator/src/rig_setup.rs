//! The configuration of each rig actor and learner, from the experiment file.

use std::net::{SocketAddr, UdpSocket};

use temper_protocol::control::ActorKind;

use crate::experiment::{CoinSettings, RigSpec, SmartCameraMode, Timeouts};
use crate::runs::RunSpec;

/// A free UDP port on loopback (bound, read, released: the actor binds it right after).
fn free_udp_port() -> anyhow::Result<SocketAddr> {
    Ok(UdpSocket::bind("127.0.0.1:0")?.local_addr()?)
}

/// The rig's actors in start order (the simulator first), each with its JSON configuration.
pub fn rig_actor_configs(rig: &RigSpec, t: &Timeouts) -> anyhow::Result<Vec<(ActorKind, String)>> {
    let smart_camera = match rig.smart_camera_bind {
        Some(a) => a,
        None => free_udp_port()?,
    };
    let camera_bind = match (rig.camera_bind, rig.smart_camera_mode) {
        (Some(a), _) => a,
        // A pushing camera needs a known destination.
        (None, SmartCameraMode::Cycle) => free_udp_port()?,
        (None, SmartCameraMode::OnRequest) => "127.0.0.1:0".parse()?,
    };

    let mut sim = temper_simulator::Config {
        realtime: rig.realtime,
        ..Default::default()
    };
    sim.smart_camera.bind = smart_camera.to_string();
    sim.smart_camera.cycle_s = rig.smart_camera_cycle_s;
    sim.smart_camera.mode = rig.smart_camera_mode;
    if rig.smart_camera_mode == SmartCameraMode::Cycle {
        sim.smart_camera.send_to = Some(camera_bind.to_string());
    }
    let gripper = temper_gripper_driver::Config {
        connect_timeout_s: t.connect_s,
        reply_timeout_s: t.reply_s,
        ..Default::default()
    };
    let arm = temper_arm_driver::Config {
        connect_timeout_s: t.connect_s,
        reply_timeout_s: t.reply_s,
        ..Default::default()
    };

    let mut camera = temper_camera::Config::default();
    camera.udp.bind = camera_bind.to_string();
    camera.udp.trigger = match rig.smart_camera_mode {
        SmartCameraMode::OnRequest => Some(smart_camera.to_string()),
        SmartCameraMode::Cycle => None,
    };
    // A fresh reading from a pushing camera takes up to two cycles, plus margin.
    camera.udp.answer_timeout_s = camera
        .udp
        .answer_timeout_s
        .max(rig.smart_camera_cycle_s * 2.5);

    Ok(vec![
        (ActorKind::Simulator, serde_json::to_string(&sim)?),
        (ActorKind::GripperDriver, serde_json::to_string(&gripper)?),
        (ActorKind::ArmDriver, serde_json::to_string(&arm)?),
        (ActorKind::Camera, serde_json::to_string(&camera)?),
    ])
}

/// The longest a camera of the pool may take to answer, s (see `rig_actor_configs`).
pub fn camera_wait_s(rigs: &[RigSpec]) -> f64 {
    rigs.iter()
        .map(|r| r.smart_camera_cycle_s * 2.5)
        .fold(3.0, f64::max)
}

/// The learner's JSON configuration for one run; its replies may take `camera_wait_s`.
pub fn learner_config(
    spec: &RunSpec,
    c: &CoinSettings,
    t: &Timeouts,
    camera_wait_s: f64,
) -> anyhow::Result<String> {
    let cfg = temper_learner::CoinLearnerConfig {
        run_id: spec.run_id.clone(),
        run_seed: spec.run_seed,
        episodes: c.episodes,
        epochs: c.epochs,
        alpha: c.alpha,
        gamma: c.gamma,
        epsilon: spec.epsilon,
        greedy_episodes: c.greedy_episodes,
        connect_timeout_s: t.connect_s,
        reply_timeout_s: t.reply_s.max(camera_wait_s + 1.0),
        spin_us: c.spin_us,
    };
    Ok(serde_json::to_string(&cfg)?)
}
