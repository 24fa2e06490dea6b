//! The sim depth source: renders the simulator's world (ray casting, science §1.9's Xtion model)
//! and publishes the organized frame through the zero-copy frame service.
//!
//! The world model and the renderer are `temper-sim-world`'s, the library the simulator serves
//! too (no actor crate depends on another). The world's state comes from the simulator
//! *process* over iceoryx2 at every frame, as a real camera sees the real table.

use std::time::Duration;

use temper_protocol::frame::{FrameHeader, FrameRequest};
use temper_protocol::s0_scene::{
    WorldRequest, WorldRequestTopic, WorldStateTopic, pose_from_wire, pose_to_wire,
};
use temper_protocol::s0_world::{CAMERA, ObjectKind, XTION};
use temper_protocol::seed::mix64;
use temper_runtime::channel::Role;
use temper_runtime::frame_channel::FrameSender;
use temper_runtime::{Actor, Receiver, Sender};
use temper_sim_world::graspability::{
    Bodies, CameraError, DepthCamera, Frame, RenderConfig, SceneObject, ShapeError, TABLE,
    render_into,
};

use super::config::{DepthConfig, MAX_SIDE};

/// A depth request that could not be answered.
#[derive(Debug, thiserror::Error)]
pub enum DepthError {
    /// The image size is out of range.
    #[error("depth camera configuration: image size {width}×{height} must be 1..={MAX_SIDE} each")]
    Size {
        /// Width, px.
        width: u32,
        /// Height, px.
        height: u32,
    },
    /// The camera model cannot be placed at the rig's mount.
    #[error("depth camera configuration: {0}")]
    Camera(#[from] CameraError),
    /// The objects' shapes could not be built.
    #[error("depth camera configuration: {0}")]
    Shapes(#[from] ShapeError),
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
        let (width, height) = (cfg.width, cfg.height);
        if !(1..=MAX_SIDE).contains(&width) || !(1..=MAX_SIDE).contains(&height) {
            return Err(DepthError::Size { width, height });
        }
        let camera = DepthCamera::look_at(&CAMERA, XTION.scaled(width, height))?;
        let bodies = Bodies::new()?;
        let wait = Role::Connect(cfg.connect_timeout_s.duration());
        let world_tx = Sender::<WorldRequestTopic>::open(actor, wait)?;
        let world_rx = Receiver::<WorldStateTopic>::open(actor, wait)?;
        world_tx.wait_for_receiver(actor, cfg.connect_timeout_s.duration())?;
        Ok(Self {
            camera,
            render: cfg.render,
            bodies,
            frame: Frame::default(),
            world_tx,
            world_rx,
            reply_timeout: cfg.reply_timeout_s.duration(),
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
