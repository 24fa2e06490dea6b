//! The PCD replay logic, without IPC: which file answers the next request, its cloud checked
//! against the configured image, and when it goes out ([`super::pacing`]).

use std::path::{Path, PathBuf};

use temper_pcd::{OrganizedCloud, PcdError, is_valid, read_pcd_file};

use super::config::ReplaySettings;
use super::pacing::{Pacing, Slot};
use super::playlist::Playlist;

/// Why the replay could not give a frame; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The file cannot be read, or is not a valid PCD file (truncated, malformed, …).
    #[error("PCD replay {}: {problem}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// What is wrong with it (in the message, so not a separate error source).
        problem: PcdError,
    },
    /// The cloud is not an organized cloud of the configured image size.
    #[error(
        "PCD replay {}: the cloud is {width}×{height}, the camera is configured for {want_width}×{want_height}{}",
        file.display(),
        if *height == 1 && *want_height > 1 { " (an unorganized cloud: only organized clouds replay as images)" } else { "" }
    )]
    Size {
        /// The file.
        file: PathBuf,
        /// The file's WIDTH.
        width: usize,
        /// The file's HEIGHT.
        height: usize,
        /// `pcd.width`.
        want_width: u32,
        /// `pcd.height`.
        want_height: u32,
    },
    /// Every point is NaN or infinite: the camera saw nothing (a lens cap, a failed recording).
    #[error("PCD replay {}: no valid point, all {points} points are NaN or infinite", file.display())]
    NoValidPoints {
        /// The file.
        file: PathBuf,
        /// Points in the cloud.
        points: usize,
    },
    /// Every file was played and `loop` is off.
    #[error("PCD replay is over: all {files} files were played and `pcd.loop` is off (last: {})", last.display())]
    Ended {
        /// How many files the replay had.
        files: usize,
        /// The last of them.
        last: PathBuf,
    },
}

/// Reads `file` and checks it is a `width × height` organized cloud with a valid point.
pub fn load_frame(file: &Path, width: u32, height: u32) -> Result<OrganizedCloud, ReplayError> {
    let pcd = read_pcd_file(file).map_err(|problem| ReplayError::Read {
        file: file.to_path_buf(),
        problem,
    })?;
    let cloud = pcd.cloud;
    if (cloud.width(), cloud.height()) != (width as usize, height as usize) {
        return Err(ReplayError::Size {
            file: file.to_path_buf(),
            width: cloud.width(),
            height: cloud.height(),
            want_width: width,
            want_height: height,
        });
    }
    if !cloud.points().iter().any(is_valid) {
        return Err(ReplayError::NoValidPoints {
            file: file.to_path_buf(),
            points: cloud.points().len(),
        });
    }
    Ok(cloud)
}

/// One frame of the replay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplayFrame<'a> {
    /// The file it came from.
    pub file: &'a Path,
    /// `width × height` points, row-major, camera optical frame.
    pub points: &'a [[f32; 3]],
    /// When it goes out.
    pub slot: Slot,
}

/// A replay in progress: the playlist's cursor, the last delivery and the last cloud read.
pub struct Replay {
    playlist: Playlist,
    pacing: Pacing,
    width: u32,
    height: u32,
    last_slot: Option<Slot>,
    /// The last cloud read, kept so a one-file loop reads its file once.
    cached: Option<(PathBuf, OrganizedCloud)>,
}

impl Replay {
    /// A replay from the start of its playlist.
    pub fn new(settings: &ReplaySettings) -> Self {
        Self {
            playlist: settings.playlist.clone(),
            pacing: settings.pacing,
            width: settings.width,
            height: settings.height,
            last_slot: None,
            cached: None,
        }
    }

    /// Points per frame.
    pub fn points(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The frame for a request at `now_ns` on the replay clock: the next file, read and
    /// checked, and its delivery slot. A file that fails is passed over: the next request gets
    /// the file after it. Only a delivered frame takes a slot.
    pub fn next(&mut self, now_ns: u64) -> Result<ReplayFrame<'_>, ReplayError> {
        let Some(file) = self.playlist.advance().map(Path::to_path_buf) else {
            let files = self.playlist.files();
            return Err(ReplayError::Ended {
                files: files.len(),
                last: files.last().cloned().unwrap_or_default(),
            });
        };
        // Taken out first: a failed read leaves no cloud to answer for this file.
        let cloud = match self.cached.take() {
            Some((cached, cloud)) if cached == file => cloud,
            _ => load_frame(&file, self.width, self.height)?,
        };
        let slot = self.pacing.slot(now_ns, self.last_slot);
        self.last_slot = Some(slot);
        let (file, cloud) = self.cached.insert((file, cloud));
        Ok(ReplayFrame {
            file,
            points: cloud.points(),
            slot,
        })
    }
}

#[cfg(test)]
mod tests;
