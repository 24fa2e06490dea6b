//! The PCD replay depth source: the thin shell that serves [`super::replay`]'s frames through
//! the same frame requests and zero-copy frame service as the sim source.

use std::time::{Duration, Instant};

use temper_protocol::frame::{FrameHeader, FrameRequest};
use temper_runtime::frame_channel::FrameSender;
use temper_runtime::{Actor, RuntimeError};

use super::config::ReplaySettings;
use super::replay::{Replay, ReplayError};

/// Longest single sleep while waiting for a tick, so heartbeats and shutdown are not starved.
const WAIT_STEP: Duration = Duration::from_millis(20);

/// A replay request that could not be answered.
#[derive(Debug, thiserror::Error)]
pub enum PcdDepthError {
    /// The replay has no frame for it (a bad file, the end of the replay).
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// Shutdown arrived while the frame waited for its tick.
    #[error("shutdown while the frame waited for its tick")]
    Shutdown,
    /// The frame service failed.
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
}

/// The PCD replay source of one camera.
pub struct PcdDepth {
    replay: Replay,
    intrinsics: [f64; 4],
    camera_pose: [f64; 7],
    width: u32,
    height: u32,
    /// Time 0 of the replay clock.
    start: Instant,
}

impl PcdDepth {
    /// A replay from the start of its playlist; its clock starts now.
    pub fn open(settings: &ReplaySettings) -> Self {
        Self {
            replay: Replay::new(settings),
            intrinsics: settings.intrinsics,
            camera_pose: settings.camera_pose,
            width: settings.width,
            height: settings.height,
            start: Instant::now(),
        }
    }

    /// Points per frame.
    pub fn points(&self) -> usize {
        self.replay.points()
    }

    /// Answers one frame request with the next recorded cloud at its tick (the reply header
    /// echoes the request). Returns the number of readers.
    pub fn capture(
        &mut self,
        actor: &Actor,
        req: &FrameRequest,
        out: &FrameSender,
    ) -> Result<usize, PcdDepthError> {
        let now = nanos(self.start.elapsed());
        let frame = self.replay.next(now)?;
        tracing::debug!(
            "pcd replay: {} (tick {})",
            frame.file.display(),
            frame.slot.tick
        );
        let due = self.start + Duration::from_nanos(frame.slot.at_ns);
        loop {
            actor.heartbeat();
            if actor.shutdown_requested() {
                return Err(PcdDepthError::Shutdown);
            }
            let left = due.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            std::thread::sleep(left.min(WAIT_STEP));
        }
        let header = FrameHeader {
            header: req.header.reply(),
            width: self.width,
            height: self.height,
            intrinsics: self.intrinsics,
            camera_pose: self.camera_pose,
            // The replay clock: the tick's time since the replay opened.
            device_time_ns: frame.slot.at_ns,
        };
        let points = frame.points;
        // The replay checked the cloud is width × height: every index is in range.
        Ok(out.send_with(header, |k| points.get(k).copied().unwrap_or([f32::NAN; 3]))?)
    }
}

fn nanos(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}
