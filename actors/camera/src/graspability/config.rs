//! The S0 depth sources' configurations: the sim source's (`"depth"` in the camera's JSON) and
//! the PCD replay's (`"pcd"`), the latter validated once at start into [`ReplaySettings`].

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use temper_protocol::Seconds;
use temper_protocol::s0_scene::{pose_from_wire, pose_to_wire};
use temper_protocol::s0_world::{CAMERA, XTION};
use temper_sim_world::graspability::{DepthCamera, RenderConfig};

use super::pacing::{BadRate, Pacing};
use super::playlist::{Playlist, PlaylistError, list_dir};

/// Largest image side accepted, px (both sources' bound).
pub const MAX_SIDE: u32 = 4096;

/// The sim depth source's configuration (science §1.8, §1.9; sizes are configurable).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct DepthConfig {
    /// Image width, px (intrinsics scale with it).
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// What of the sensor to simulate.
    pub render: RenderConfig,
    /// How long to wait for the simulator at start.
    pub connect_timeout_s: Seconds,
    /// How long to wait for the world state.
    pub reply_timeout_s: Seconds,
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
            connect_timeout_s: Seconds::lit(20.0),
            reply_timeout_s: Seconds::lit(10.0),
            lens_cap: false,
        }
    }
}

/// The PCD replay depth source: recorded organized clouds served as depth frames.
///
/// A PCD file carries only a VIEWPOINT, so the frame header's intrinsics and camera pose come
/// from here. See the crate docs for the JSON and how to record clouds.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PcdReplayConfig {
    /// The files to play, in this order. Exactly one of `files` and `dir` is set.
    pub files: Vec<PathBuf>,
    /// A folder whose `.pcd` files are played in name order (listed once, at start).
    pub dir: Option<PathBuf>,
    /// After the last file, start again from the first (`"loop"` in JSON); off: a request after
    /// the last file is refused with an error saying the replay is over.
    #[serde(rename = "loop")]
    pub looping: bool,
    /// Frames per second, at most [`super::pacing::MAX_FPS`]; 0 = as fast as asked. Default
    /// 30, the Xtion's rate at VGA (science §1.8).
    pub fps: f64,
    /// Image width, px: every file must be an organized cloud of `width × height`.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// Pinhole intrinsics `[fx, fy, cx, cy]`, px, of the camera that recorded the clouds;
    /// `None` = the Xtion's (science §1.8) scaled to `width × height`.
    pub intrinsics: Option<[f64; 4]>,
    /// The camera's optical frame in the world (robot base) frame, as on the wire:
    /// `[tx, ty, tz, qx, qy, qz, qw]` (m, unit quaternion), the order hand-eye calibration
    /// tools print; `None` = the S0 rig's mount (`temper_protocol::s0_world::CAMERA`).
    pub camera_pose: Option<[f64; 7]>,
}

impl Default for PcdReplayConfig {
    fn default() -> Self {
        Self {
            files: Vec::new(),
            dir: None,
            looping: true,
            fps: 30.0,
            width: XTION.width,
            height: XTION.height,
            intrinsics: None,
            camera_pose: None,
        }
    }
}

/// A replay configuration that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ReplayConfigError {
    /// Both or neither of `files` and `dir`.
    #[error("`pcd` needs exactly one of `files` (a list) and `dir` (a folder)")]
    Source,
    /// The file list or folder is unusable.
    #[error(transparent)]
    Playlist(#[from] PlaylistError),
    /// The rate is out of range.
    #[error(transparent)]
    Rate(#[from] BadRate),
    /// The image size is out of range.
    #[error("`pcd.width` × `pcd.height` = {width}×{height}: each must be 1..={MAX_SIDE}")]
    Size {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// The intrinsics are not a pinhole camera.
    #[error("`pcd.intrinsics` = {0:?}: fx and fy must be positive, cx and cy finite")]
    Intrinsics([f64; 4]),
    /// The camera pose is not a rigid transform.
    #[error(
        "`pcd.camera_pose` = {0:?} is not [tx, ty, tz, qx, qy, qz, qw] with finite values and a unit quaternion (norm within {POSE_NORM_TOLERANCE} of 1)"
    )]
    Pose([f64; 7]),
}

/// A [`PcdReplayConfig`] after validation.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplaySettings {
    /// The files, in play order.
    pub playlist: Playlist,
    /// The rate.
    pub pacing: Pacing,
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// `[fx, fy, cx, cy]`, px, for the frame header.
    pub intrinsics: [f64; 4],
    /// The camera pose for the frame header (wire order).
    pub camera_pose: [f64; 7],
}

impl PcdReplayConfig {
    /// Checks every field and lists the folder (the only I/O: files are read frame by frame).
    pub fn validate(&self) -> Result<ReplaySettings, ReplayConfigError> {
        let (w, h) = (self.width, self.height);
        if !(1..=MAX_SIDE).contains(&w) || !(1..=MAX_SIDE).contains(&h) {
            return Err(ReplayConfigError::Size {
                width: w,
                height: h,
            });
        }
        let pacing = Pacing::new(self.fps)?;
        let intrinsics = match self.intrinsics {
            Some(i @ [fx, fy, cx, cy]) => {
                let ok = fx.is_finite() && fx > 0.0 && fy.is_finite() && fy > 0.0;
                if !(ok && cx.is_finite() && cy.is_finite()) {
                    return Err(ReplayConfigError::Intrinsics(i));
                }
                i
            }
            None => {
                let x = XTION.scaled(w, h);
                [x.fx, x.fy, x.cx, x.cy]
            }
        };
        let camera_pose = match self.camera_pose {
            Some(p) => normalized_pose(p).ok_or(ReplayConfigError::Pose(p))?,
            None => default_pose(),
        };
        let files = match (&self.dir, self.files.is_empty()) {
            (Some(dir), true) => list_dir(dir)?,
            (None, false) => self.files.clone(),
            (None, true) => return Err(PlaylistError::NoFiles.into()),
            (Some(_), false) => return Err(ReplayConfigError::Source),
        };
        Ok(ReplaySettings {
            playlist: Playlist::new(files, self.looping)?,
            pacing,
            width: w,
            height: h,
            intrinsics,
            camera_pose,
        })
    }
}

/// How far from 1 a configured quaternion's norm may be: calibration output printed with 4 to 6
/// digits is accepted and normalised; anything farther is a typo, not rounding.
pub const POSE_NORM_TOLERANCE: f64 = 1e-3;

/// `p` with its quaternion normalised, if every value is finite and the norm is near 1; the
/// result passes the wire's strict check (`pose_from_wire`).
fn normalized_pose(p: [f64; 7]) -> Option<[f64; 7]> {
    if !p.iter().all(|v| v.is_finite()) {
        return None;
    }
    let [tx, ty, tz, qx, qy, qz, qw] = p;
    let norm = (qx * qx + qy * qy + qz * qz + qw * qw).sqrt();
    if (norm - 1.0).abs() > POSE_NORM_TOLERANCE {
        return None;
    }
    let out = [tx, ty, tz, qx / norm, qy / norm, qz / norm, qw / norm];
    pose_from_wire(out).map(|_| out)
}

/// The S0 rig's camera mount, the sim source's pose: recordings of a sim rig replay with the
/// same header.
fn default_pose() -> [f64; 7] {
    // CAMERA is a constant that looks down at about 33°: look_at cannot fail on it.
    DepthCamera::look_at(&CAMERA, XTION)
        .map(|c| pose_to_wire(&c.pose))
        .unwrap_or([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sim_sources_timeouts_are_seconds_refused_at_parse_naming_the_bound() {
        assert_eq!(
            temper_protocol::seconds::out_of_bounds_accepted::<DepthConfig>(&[
                "connect_timeout_s",
                "reply_timeout_s"
            ]),
            Vec::<String>::new()
        );
        let c: DepthConfig = serde_json::from_str(r#"{"reply_timeout_s":2.5}"#).unwrap();
        assert_eq!(c.reply_timeout_s.get(), 2.5);
        assert_eq!(
            c.connect_timeout_s,
            DepthConfig::default().connect_timeout_s
        );
        assert_eq!(
            serde_json::to_value(DepthConfig::default()).unwrap()["connect_timeout_s"],
            20.0
        );
    }
}
