//! `temper capture`: take one depth frame from a running rig's camera and save it as a
//! PCL-compatible PCD file (open it in PCL or CloudCompare).

use std::path::Path;
use std::time::Duration;

use temper_perception::CloudView;
use temper_perception::pcd::{DataEncoding, write_pcd};
use temper_protocol::Header;
use temper_protocol::control::ActorKind;
use temper_protocol::frame::{FrameRequest, FrameRequestTopic};
use temper_protocol::s0_scene::{ObjectReset, ObjectResetTopic};
use temper_protocol::s0_world::ObjectKind;
use temper_protocol::scene::SceneReadyTopic;
use temper_runtime::channel::Role;
use temper_runtime::frame_channel::FrameReceiver;
use temper_runtime::{Actor, ActorArgs, Receiver, Sender, SpinBudget};

/// What to capture.
pub struct CaptureRequest<'a> {
    /// The deployment's iceoryx2 domain.
    pub domain: &'a str,
    /// The rig.
    pub rig: &'a str,
    /// On a sim rig: present this object first (trial seed `seed`).
    pub present: Option<(ObjectKind, u64)>,
    /// The PCD encoding to write.
    pub encoding: DataEncoding,
    /// How long to wait for each peer.
    pub timeout: Duration,
}

/// Captures one frame into `out`; returns its width and height.
pub fn capture(req: &CaptureRequest<'_>, out: &Path) -> anyhow::Result<(u32, u32)> {
    let actor = Actor::start(
        ActorKind::Orchestrator,
        &ActorArgs::new(req.domain, req.rig),
    )?;
    let wait = Role::Connect(req.timeout);
    if let Some((object, trial_seed)) = req.present {
        let reset = Sender::<ObjectResetTopic>::open(&actor, wait)?;
        let ready = Receiver::<SceneReadyTopic>::open(&actor, wait)?;
        reset.wait_for_receiver(&actor, req.timeout)?;
        reset.request(ObjectReset {
            header: Header::new(1, trial_seed),
            trial_seed,
            object: object.to_wire(),
        })?;
        ready.recv_reply(&actor, 1, req.timeout, SpinBudget::default())?;
    }
    let ask = Sender::<FrameRequestTopic>::open(&actor, wait)?;
    let frames = FrameReceiver::open(&actor, wait)?;
    ask.wait_for_receiver(&actor, req.timeout)?;
    ask.request(FrameRequest {
        header: Header::new(2, req.present.map_or(0, |p| p.1)),
    })?;
    let frame = frames.recv_frame(&actor, 2, req.timeout)?;
    let (w, h) = (frame.header().width, frame.header().height);
    let view = CloudView::new(frame.points(), w as usize, h as usize)
        .map_err(|e| anyhow::anyhow!("the camera sent a malformed frame: {e}"))?;
    let bytes = write_pcd(view, req.encoding)?;
    std::fs::write(out, bytes)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", out.display()))?;
    Ok((w, h))
}
