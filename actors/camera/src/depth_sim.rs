//! The sim depth source: renders the simulator's world (ray casting, SPEC §1's Xtion model) and
//! publishes the organized frame through the zero-copy frame service.
//!
//! The camera depends on the simulator crate for the world model and the renderer: the one
//! sharing DESIGN.md allows between the simulator and the sim backends. The world's state comes
//! from the simulator *process* over iceoryx2 at every frame, as a real camera sees the real
//! table.

use std::time::Duration;

use serde::{Deserialize, Serialize};
use temper_protocol::frame::{FrameHeader, FrameRequest};
use temper_protocol::s0_scene::{
    WorldRequest, WorldRequestTopic, WorldStateTopic, pose_from_wire, pose_to_wire,
};
use temper_protocol::s0_world::{ObjectKind, XTION};
use temper_protocol::seed::mix64;
use temper_runtime::channel::Role;
use temper_runtime::frame_channel::FrameSender;
use temper_runtime::{Actor, Receiver, Sender};
use temper_simulator::s0::{
    Bodies, DepthCamera, Frame, RenderConfig, SceneObject, TABLE, render_into,
};

/// The sim depth source's configuration (SPEC §1 camera model; sizes are configurable).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct DepthConfig {
    /// Image width, px (intrinsics scale with it).
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// What of the sensor to simulate.
    pub render: RenderConfig,
    /// How long to wait for the simulator at start, s.
    pub connect_timeout_s: f64,
    /// How long to wait for the world state, s.
    pub reply_timeout_s: f64,
    /// Rehearse a capped lens: every frame has no returns (NaN everywhere), as a real depth
    /// camera with its cap on gives; the rig's self-test must then fail.
    pub lens_cap: bool,
}

impl Default for DepthConfig {
    fn default() -> Self {
        Self {
            width: XTION.width,
            height: XTION.height,
            render: RenderConfig::default(),
            connect_timeout_s: 20.0,
            reply_timeout_s: 10.0,
            lens_cap: false,
        }
    }
}

/// A depth request that could not be answered.
#[derive(Debug, thiserror::Error)]
pub enum DepthError {
    /// The configuration is unusable.
    #[error("depth camera configuration: {0}")]
    Config(String),
    /// The simulator sent a pose that is not a rigid transform.
    #[error("the simulator's world state has a corrupt object pose {0:?}")]
    BadPose([f64; 7]),
    /// The runtime failed (no simulator, no reply).
    #[error(transparent)]
    Runtime(#[from] temper_runtime::RuntimeError),
}

/// The sim depth source of one rig.
pub struct SimDepth {
    camera: DepthCamera,
    render: RenderConfig,
    bodies: Bodies,
    frame: Frame,
    world_tx: Sender<WorldRequestTopic>,
    world_rx: Receiver<WorldStateTopic>,
    reply_timeout: Duration,
    lens_cap: bool,
}

impl SimDepth {
    /// Connects to the rig's simulator.
    pub fn connect(actor: &Actor, cfg: &DepthConfig) -> Result<Self, DepthError> {
        if cfg.width == 0 || cfg.height == 0 || cfg.width > 4096 || cfg.height > 4096 {
            return Err(DepthError::Config(format!(
                "image size {}×{} must be 1..=4096 each",
                cfg.width, cfg.height
            )));
        }
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(cfg.connect_timeout_s) || !positive(cfg.reply_timeout_s) {
            return Err(DepthError::Config(
                "timeouts must be positive seconds".into(),
            ));
        }
        let camera = DepthCamera::look_at(
            &temper_protocol::s0_world::CAMERA,
            XTION.scaled(cfg.width, cfg.height),
        )
        .map_err(|e| DepthError::Config(e.to_string()))?;
        let bodies = Bodies::new().map_err(|e| DepthError::Config(e.to_string()))?;
        let wait = Role::Connect(Duration::from_secs_f64(cfg.connect_timeout_s));
        let world_tx = Sender::<WorldRequestTopic>::open(actor, wait)?;
        let world_rx = Receiver::<WorldStateTopic>::open(actor, wait)?;
        world_tx.wait_for_receiver(actor, Duration::from_secs_f64(cfg.connect_timeout_s))?;
        Ok(Self {
            camera,
            render: cfg.render,
            bodies,
            frame: Frame::default(),
            world_tx,
            world_rx,
            reply_timeout: Duration::from_secs_f64(cfg.reply_timeout_s),
            lens_cap: cfg.lens_cap,
        })
    }

    /// Points per frame.
    pub fn points(&self) -> usize {
        self.camera.intrinsics.width as usize * self.camera.intrinsics.height as usize
    }

    /// Answers one frame request: asks the simulator for the world, renders it, and publishes
    /// the frame (the reply header echoes the request). Returns the number of readers.
    pub fn capture(
        &mut self,
        actor: &Actor,
        req: &FrameRequest,
        out: &FrameSender,
    ) -> Result<usize, DepthError> {
        let h = req.header;
        self.world_tx.request(WorldRequest { header: h })?;
        let world = self
            .world_rx
            .recv_reply(actor, h.seq, self.reply_timeout, actor.spin())?;
        let objects: Vec<SceneObject> = match ObjectKind::from_wire(world.object) {
            Some(kind) => {
                let pose = pose_from_wire(world.pose).ok_or(DepthError::BadPose(world.pose))?;
                vec![SceneObject {
                    body: self.bodies.get(kind),
                    pose,
                }]
            }
            None => Vec::new(),
        };
        // The sensor noise of a frame depends on the request alone: the same trial gives the
        // same frames on any rig.
        let noise_seed = mix64(h.trace_id ^ mix64(h.seq));
        render_into(
            &mut self.frame,
            &objects,
            &TABLE,
            &self.camera,
            &self.render,
            noise_seed,
        );
        if self.lens_cap {
            self.frame.points.fill([f32::NAN; 3]);
        }
        let i = self.camera.intrinsics;
        let header = FrameHeader {
            header: h.reply(),
            width: self.frame.width,
            height: self.frame.height,
            intrinsics: [i.fx, i.fy, i.cx, i.cy],
            camera_pose: pose_to_wire(&self.camera.pose),
            device_time_ns: world.sim_time_ns,
        };
        // The renderer fills its own buffer (it needs neighbouring rays for shadows); the frame
        // is then written once into the loaned shared memory.
        let points = &self.frame.points;
        Ok(out.send_with(header, |k| points[k])?)
    }
}
