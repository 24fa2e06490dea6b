//! `temper replay FILE --into <rig> --domain <domain>`: a recorded camera stream played into a
//! live rig in place of its camera. Each frame request the rig's learner sends is answered
//! with the next recorded frame (its points, intrinsics, mount and device time as recorded; the
//! header echoing the request, as the camera does), like PCD replay with every recorded frame.

use std::time::Duration;

use temper_protocol::control::ActorKind;
use temper_protocol::frame::{FRAME_PATH, FrameRequestTopic};
use temper_recording::RAW_PREFIX;
use temper_runtime::channel::Role;
use temper_runtime::frame_channel::FrameSender;
use temper_runtime::{Actor, ActorArgs, Receiver};

use super::ReplayError;
use super::ports::split_slice;

/// What a camera replay did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Played {
    /// Frames sent.
    pub frames: usize,
    /// Requests refused because the recording was used up (without `--loop`).
    pub refused: usize,
}

/// Serves the recorded frames of `file` as rig `rig`'s camera in `domain` until Ctrl-C;
/// `repeat`: start over when they are used up.
pub fn into_rig(
    file: &std::path::Path,
    rig: &str,
    domain: &str,
    repeat: bool,
) -> Result<Played, ReplayError> {
    let rec = temper_recording::read(file).map_err(|e| ReplayError::Recording(e.to_string()))?;
    let topic = format!("{RAW_PREFIX}{FRAME_PATH}");
    super::script::no_gap(&rec, &topic)?;
    let frames = rec
        .messages
        .iter()
        .filter(|m| m.topic == topic)
        .map(|m| split_slice(FRAME_PATH, &m.data))
        .collect::<Result<Vec<_>, _>>()?;
    if frames.is_empty() {
        return Err(ReplayError::Unsupported(format!(
            "{} holds no depth frame",
            file.display()
        )));
    }
    let max_points = frames.iter().map(|(_, p)| p.len()).max().unwrap_or(1);
    let ipc = |e: temper_runtime::RuntimeError| ReplayError::Ipc(e.to_string());
    let actor = Actor::start(ActorKind::Camera, &ActorArgs::new(domain, rig)).map_err(ipc)?;
    let requests = Receiver::<FrameRequestTopic>::open(&actor, Role::Serve).map_err(ipc)?;
    let out = FrameSender::open(&actor, max_points).map_err(ipc)?;
    tracing::info!(
        "{}: {} frames for rig {rig} in {domain}",
        file.display(),
        frames.len()
    );
    let mut played = Played {
        frames: 0,
        refused: 0,
    };
    let mut next = 0;
    while !actor.shutdown_requested() {
        let Some(req) = requests.try_recv().map_err(ipc)? else {
            actor.heartbeat();
            std::thread::sleep(Duration::from_micros(200));
            continue;
        };
        if next == frames.len() && repeat {
            next = 0;
        }
        let Some((recorded, points)) = frames.get(next) else {
            tracing::warn!(
                "frame request {} refused: the recording's {} frames are used up (--loop plays them again)",
                req.header.seq,
                frames.len()
            );
            played.refused += 1;
            continue;
        };
        let mut header = *recorded;
        header.header = req.header.reply();
        out.send_with(header, |i| points[i]).map_err(ipc)?;
        played.frames += 1;
        next += 1;
    }
    Ok(played)
}
