//! The files a PCD replay plays, in order, once or in a loop.

use std::path::{Path, PathBuf};

/// Why a folder gives no files to replay.
#[derive(Debug, thiserror::Error)]
pub enum PlaylistError {
    /// The folder cannot be listed.
    #[error("`pcd.dir` {}: cannot list it: {error}", path.display())]
    ListDir {
        /// The folder.
        path: PathBuf,
        /// Why (in the message, so not a separate error source).
        error: std::io::Error,
    },
    /// The folder holds no `.pcd` file.
    #[error("`pcd.dir` {} holds no .pcd file", path.display())]
    EmptyDir {
        /// The folder.
        path: PathBuf,
    },
    /// The list of files is empty.
    #[error("`pcd.files` is empty: name at least one file, or a folder in `pcd.dir`")]
    NoFiles,
}

/// The `.pcd` files (extension in any case) directly in `dir`, in name order (byte order of
/// the file names: zero-pad frame numbers, `0009.pcd` before `0010.pcd`).
pub fn list_dir(dir: &Path) -> Result<Vec<PathBuf>, PlaylistError> {
    let list_err = |error| PlaylistError::ListDir {
        path: dir.to_path_buf(),
        error,
    };
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(list_err)? {
        let path = entry.map_err(list_err)?.path();
        let is_pcd = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("pcd"));
        if is_pcd && path.is_file() {
            files.push(path);
        }
    }
    // Same folder, so comparing paths compares file names.
    files.sort();
    if files.is_empty() {
        return Err(PlaylistError::EmptyDir {
            path: dir.to_path_buf(),
        });
    }
    Ok(files)
}

/// An ordered list of files with a cursor: each [`Playlist::advance`] gives the next one.
#[derive(Debug, Clone, PartialEq)]
pub struct Playlist {
    files: Vec<PathBuf>,
    looping: bool,
    next: usize,
}

impl Playlist {
    /// Plays `files` in the given order; after the last, from the first again if `looping`.
    pub fn new(files: Vec<PathBuf>, looping: bool) -> Result<Self, PlaylistError> {
        if files.is_empty() {
            return Err(PlaylistError::NoFiles);
        }
        Ok(Self {
            files,
            looping,
            next: 0,
        })
    }

    /// The files, in play order.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// True when the list starts over after its last file.
    pub fn looping(&self) -> bool {
        self.looping
    }

    /// The next file, or `None` once every file was given and the list does not loop.
    pub fn advance(&mut self) -> Option<&Path> {
        if self.next >= self.files.len() {
            if !self.looping {
                return None;
            }
            self.next = 0;
        }
        let file = self.files.get(self.next)?;
        self.next += 1;
        Some(file)
    }
}
