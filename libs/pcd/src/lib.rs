//! temper-pcd: PCL's PCD v0.7 point-cloud files for organized clouds, as a pure library.
//!
//! Two actors need them: the camera replays recorded clouds as depth frames (its `pcd`
//! source) and perception reads and writes them (`temper perceive`, `temper capture`). So the
//! format lives here, in a crate of its own that both depend on, instead of in one actor crate
//! the other would have to depend on (DESIGN.md: actor crates do not depend on each other).
//!
//! - [`cloud`]: the organized cloud ([`OrganizedCloud`], borrowed as [`CloudView`]): row-major
//!   `[f32; 3]` in the camera optical frame, NaN for invalid pixels.
//! - [`format`]: reading ([`read_pcd`]) and writing ([`write_pcd`]) ascii, binary and
//!   binary_compressed files, strict and panic-free on malformed input.
//! - [`lzf`]: the LZF codec of `binary_compressed`.
//!
//! # Dependencies
//! - `thiserror`: the error enums ([`PcdError`], [`ShapeError`], [`lzf::LzfError`]).
//! - `serde`: [`DataEncoding`] is named in configuration files (snake_case).
//!
//! No LZF crate: the crates.io `lzf` crate is deprecated, and the format is small (see [`lzf`]).

#![warn(missing_docs)]

pub mod cloud;
pub mod format;
pub mod lzf;

pub use cloud::{CloudView, OrganizedCloud, ShapeError, is_valid};
pub use format::{
    DataEncoding, PcdCloud, PcdError, read_pcd, read_pcd_file, write_pcd, write_pcd_file,
};
