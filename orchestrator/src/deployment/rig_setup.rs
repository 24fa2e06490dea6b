//! The configuration of each rig actor and learner, from the experiment file.

use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};

use serde_json::json;
use temper_protocol::control::ActorKind;
use temper_protocol::s0_world::ObjectKind;

use crate::experiment::graspability::PairSourceSetting;
use crate::experiment::real_rig::Present;
use crate::experiment::{
    ArmBusKind, CoinSettings, Experiment, GraspabilitySettings, RigFault, RigSpec, SimRig,
    SmartCameraMode, Timeouts,
};
use crate::record::runs::{RunSpec, S0RunSpec};

/// The reproduction fixtures built into temper (`fixtures/`, made by `temper fixtures`).
const BUILT_IN_FIXTURES: [(ObjectKind, &str); 3] = [
    (
        ObjectKind::Cube,
        include_str!("../../../fixtures/cube.pairs.json"),
    ),
    (
        ObjectKind::Pin,
        include_str!("../../../fixtures/pin.pairs.json"),
    ),
    (
        ObjectKind::Ball,
        include_str!("../../../fixtures/ball.pairs.json"),
    ),
];

/// The folder grasp planning reads its fixtures from: the experiment's `fixtures_dir`, or the
/// built-in fixtures written to `<out>/fixtures` (so the output records the pairs it used;
/// nothing is written for live pairs).
pub fn fixtures_dir(g: &GraspabilitySettings, out: &Path) -> anyhow::Result<PathBuf> {
    if let Some(d) = &g.fixtures_dir {
        return Ok(d.clone());
    }
    let dir = std::path::absolute(out.join("fixtures"))?;
    if g.pair_source == PairSourceSetting::Live {
        // Live runs plan their own pairs: no fixture is used, none is copied.
        return Ok(dir);
    }
    std::fs::create_dir_all(&dir)?;
    for (object, text) in BUILT_IN_FIXTURES {
        std::fs::write(dir.join(format!("{}.pairs.json", object.name())), text)?;
    }
    Ok(dir)
}

/// An S0 rig's actors in start order, each with its JSON configuration: a sim rig's simulator
/// and sim backends, or a real rig's Dynamixel drivers and PCD replay; then perception and
/// grasp planning.
pub fn s0_rig_actor_configs(
    rig: &RigSpec,
    t: &Timeouts,
    g: &GraspabilitySettings,
    fixtures: &Path,
) -> anyhow::Result<Vec<(ActorKind, String)>> {
    let timeouts = json!({ "connect_timeout_s": t.connect_s, "reply_timeout_s": t.reply_s });
    let with = |mut v: serde_json::Value| -> serde_json::Value {
        if let (Some(o), Some(extra)) = (v.as_object_mut(), timeouts.as_object()) {
            o.extend(extra.clone());
        }
        v
    };
    let [width, height] = g.resolution;
    let mut actors = match rig {
        RigSpec::Real(real) => crate::deployment::real_rig::s0_device_configs(real, t)?,
        RigSpec::Sim(rig) => vec![
            (
                ActorKind::Simulator,
                serde_json::to_string(&temper_simulator::Config {
                    realtime: rig.realtime,
                    ..Default::default()
                })?,
            ),
            (
                ActorKind::GripperDriver,
                with(json!({ "model": "cyton" })).to_string(),
            ),
            (
                ActorKind::ArmDriver,
                with(json!({ "mode": "graspability" })).to_string(),
            ),
            (
                ActorKind::Camera,
                json!({ "depth": with(json!({
                    "width": width,
                    "height": height,
                    "lens_cap": rig.fault == Some(RigFault::LensCap),
                })) })
                .to_string(),
            ),
        ],
    };
    actors.extend([
        (
            ActorKind::Perception,
            json!({
                "scene": { "clusters": { "min_cluster_points": g.min_cluster_points } },
                "connect_timeout_s": t.connect_s,
            })
            .to_string(),
        ),
        (
            ActorKind::GraspPlanning,
            // Below the learner's reply timeout: the learner hears the planner's reason, not a
            // timeout of its own.
            json!({
                "fixtures_dir": fixtures,
                "connect_timeout_s": t.connect_s,
                "reply_timeout_s": t.reply_s.get() / 2.0,
            })
            .to_string(),
        ),
    ]);
    Ok(actors)
}

/// How long a learner may wait for the operator of a real rig, s: `[timeouts] operator_s`
/// when a rig of the pool presents by operator, else 0.
pub fn operator_wait_s(exp: &Experiment) -> f64 {
    let by_operator = exp
        .rigs
        .iter()
        .any(|r| r.presenter() == Some(Present::Operator));
    if by_operator {
        exp.timeouts.operator_s.get()
    } else {
        0.0
    }
}

/// The S0 learner's JSON configuration for one run; its replies may take `operator_wait_s`.
pub fn s0_learner_config(
    spec: &S0RunSpec,
    g: &GraspabilitySettings,
    t: &Timeouts,
    operator_wait_s: f64,
) -> anyhow::Result<String> {
    let learner = temper_graspability::S0LearnerConfig {
        run_seed: spec.run_seed,
        method: spec.method,
        ..g.learner.clone()
    };
    Ok(json!({
        "kind": "graspability",
        "run_id": spec.run_id,
        "object": spec.object,
        "pair_source": match g.pair_source {
            PairSourceSetting::Fixture => "fixture",
            PairSourceSetting::Live => "live",
        },
        "learner": learner,
        "max_trials": g.max_trials,
        "connect_timeout_s": t.connect_s,
        "reply_timeout_s": t.reply_s.get().max(operator_wait_s),
    })
    .to_string())
}

/// A free UDP port on loopback (bound, read, released: the actor binds it right after).
fn free_udp_port() -> anyhow::Result<SocketAddr> {
    Ok(UdpSocket::bind("127.0.0.1:0")?.local_addr()?)
}

/// The S1 rig's actors in start order (a sim rig's simulator first; a real rig has none), each
/// with its JSON configuration.
pub fn rig_actor_configs(rig: &RigSpec, t: &Timeouts) -> anyhow::Result<Vec<(ActorKind, String)>> {
    match rig {
        RigSpec::Real(real) => crate::deployment::real_rig::coin_device_configs(real, t),
        RigSpec::Sim(sim) => sim_rig_actor_configs(sim, t),
    }
}

/// A sim S1 rig's actors: the simulator, its drivers' sim backends and the camera.
fn sim_rig_actor_configs(rig: &SimRig, t: &Timeouts) -> anyhow::Result<Vec<(ActorKind, String)>> {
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
    // The timing model's pace: every simulated duration (finger steps, arm moves) × the scale.
    sim.gripper.seconds_per_step *= rig.timing_scale;
    sim.arm.speed_m_s /= rig.timing_scale;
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
    let mut arm = temper_arm_driver::Config {
        connect_timeout_s: t.connect_s,
        reply_timeout_s: t.reply_s,
        ..Default::default()
    };
    if rig.arm_bus == ArmBusKind::EmulatedEgm {
        // The driver's EGM port, which the emulated controller streams to (from any port of
        // loopback's, as a controller on the lab network does from its own address).
        let sensor = free_udp_port()?;
        arm.backend = temper_arm_driver::Backend::AbbEgm;
        arm.egm.bind = sensor.to_string();
        arm.egm.controller = "127.0.0.1".into();
        sim.egm = Some(temper_simulator::coin::EgmEmulatorConfig {
            bind: "127.0.0.1:0".into(),
            sensor: sensor.to_string(),
            tcp_m: arm.tool.tcp_m,
            controller: temper_egm::ControllerConfig {
                faults: rig.egm_faults.clone(),
                ..Default::default()
            },
        });
    }

    let mut camera = temper_camera::Config::default();
    camera.udp.bind = camera_bind.to_string();
    camera.udp.trigger = match rig.smart_camera_mode {
        SmartCameraMode::OnRequest => Some(smart_camera.to_string()),
        SmartCameraMode::Cycle => None,
    };
    // A fresh reading from a pushing camera takes up to two cycles, plus margin.
    camera.udp.answer_timeout_s = temper_protocol::Seconds::new(
        camera
            .udp
            .answer_timeout_s
            .get()
            .max(rig.smart_camera_cycle_s.get() * 2.5),
    )?;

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
        .map(|r| match r {
            // A real smart camera's own answer timeout.
            RigSpec::Real(real) => real
                .camera
                .udp
                .as_ref()
                .map_or(0.0, |udp| udp.answer_timeout_s.get()),
            RigSpec::Sim(sim) => sim.smart_camera_cycle_s.get() * 2.5,
        })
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
        reply_timeout_s: temper_protocol::Seconds::new(t.reply_s.get().max(camera_wait_s + 1.0))?,
        spin_us: c.spin_us,
        lease: Default::default(),
    };
    let mut v = serde_json::to_value(&cfg)?;
    if let Some(o) = v.as_object_mut() {
        o.insert("kind".into(), "coin".into());
    }
    Ok(v.to_string())
}
