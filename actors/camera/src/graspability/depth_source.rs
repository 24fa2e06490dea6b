//! The camera's depth source, chosen by its configuration: rendered from the simulator's world
//! (`depth`, a sim rig) or replayed from PCD files (`pcd`, a real rig without a live driver, or
//! any rig fed with recorded clouds). Both answer the same frame requests on the same service.

use temper_protocol::frame::FrameRequest;
use temper_runtime::Actor;
use temper_runtime::frame_channel::FrameSender;

use super::pcd::PcdDepth;
use super::sim::SimDepth;
use crate::config::Config;

/// Why the depth source could not start.
#[derive(Debug, thiserror::Error)]
pub enum DepthSourceError {
    /// Both sources are configured.
    #[error(
        "camera configuration sets both `depth` (sim) and `pcd` (replay): a camera has one depth source"
    )]
    Both,
    /// The replay configuration is unusable.
    #[error(transparent)]
    Pcd(#[from] super::config::ReplayConfigError),
    /// The sim source could not start.
    #[error(transparent)]
    Sim(#[from] super::sim::DepthError),
}

/// Why a depth source did not answer a frame request.
#[derive(Debug, thiserror::Error)]
pub enum CaptureError {
    /// The sim source failed.
    #[error(transparent)]
    Sim(#[from] super::sim::DepthError),
    /// The replay failed.
    #[error(transparent)]
    Pcd(#[from] super::pcd::PcdDepthError),
}

/// One of the depth sources.
pub enum DepthSource {
    /// Rendered from the simulator's world.
    Sim(Box<SimDepth>),
    /// Replayed from PCD files.
    Pcd(Box<PcdDepth>),
}

impl DepthSource {
    /// Checks the configuration and opens its source; `None` when the camera has none. A bad
    /// `pcd` section fails here, before the frame service opens.
    pub fn open(actor: &Actor, cfg: &Config) -> Result<Option<Self>, DepthSourceError> {
        match (&cfg.depth, &cfg.pcd) {
            (Some(_), Some(_)) => Err(DepthSourceError::Both),
            (Some(d), None) => Ok(Some(Self::Sim(Box::new(SimDepth::connect(actor, d)?)))),
            (None, Some(p)) => {
                let settings = p.validate()?;
                let list = &settings.playlist;
                tracing::info!(
                    "pcd replay: {} files from {}, {}×{}, {}, {}",
                    list.files().len(),
                    list.files()
                        .first()
                        .map_or_else(String::new, |f| f.display().to_string()),
                    settings.width,
                    settings.height,
                    match settings.pacing.period_ns() {
                        Some(ns) => format!("one frame per {ns} ns"),
                        None => "as fast as asked".into(),
                    },
                    if list.looping() { "looping" } else { "once" },
                );
                Ok(Some(Self::Pcd(Box::new(PcdDepth::open(&settings)))))
            }
            (None, None) => Ok(None),
        }
    }

    /// Points per frame.
    pub fn points(&self) -> usize {
        match self {
            Self::Sim(s) => s.points(),
            Self::Pcd(p) => p.points(),
        }
    }

    /// Answers one frame request; returns the number of readers.
    pub fn capture(
        &mut self,
        actor: &Actor,
        req: &FrameRequest,
        out: &FrameSender,
    ) -> Result<usize, CaptureError> {
        Ok(match self {
            Self::Sim(s) => s.capture(actor, req, out)?,
            Self::Pcd(p) => p.capture(actor, req, out)?,
        })
    }
}
