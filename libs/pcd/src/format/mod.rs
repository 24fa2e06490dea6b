//! PCL's PCD v0.7 file format for organized clouds of x y z (FLOAT 4): the camera's replay
//! source and the way frames are saved for inspection with PCL tools.
//!
//! # What is read
//! - Header lines VERSION (0.7), FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS,
//!   DATA, in any order; `#` comments and blank lines are skipped. COUNT and VIEWPOINT may be
//!   missing (PCL's defaults: 1 per field, identity); every other line is required.
//! - x, y and z must each appear once as `TYPE F`, `SIZE 4`, `COUNT 1`. Other fields (rgb,
//!   rgba, normals, PCL's `_` padding, …) of any valid type are skipped by SIZE × COUNT.
//! - `DATA ascii`: one point per line (blank lines skipped), `nan`/`NaN` for invalid values;
//!   `DATA binary`: little-endian points one after the other (array of structs);
//!   `DATA binary_compressed`: u32 compressed size, u32 uncompressed size, then an LZF stream
//!   ([`crate::lzf`]) of the data in **field-major** order (all x, then all y, then all z, then
//!   each other field), which is what PCL writes for organized clouds.
//! - Strictness: POINTS must equal WIDTH × HEIGHT, the uncompressed size must equal
//!   POINTS × point size, and nothing may follow the data except whitespace (ascii) or zero
//!   bytes (binary: older PCL writers pad files with up to a page of zeros). Every violation is a [`PcdError`] naming it; malformed input never panics
//!   and never makes the reader allocate more than the file's content justifies.
//!
//! # What is written
//! [`write_pcd`] writes PCL's exact header for `pcl::PointXYZ` (identity VIEWPOINT) and the
//! chosen encoding. ASCII values use Rust's shortest round-trip formatting, so a write/read
//! cycle is bit-exact for every finite value; NaN is written as `nan` and read back as the
//! canonical `f32::NAN` (binary encodings keep every NaN's exact bits).

mod body;
mod header;

use std::path::Path;

use thiserror::Error;

use crate::cloud::{CloudView, OrganizedCloud};
use crate::lzf::LzfError;

/// The three DATA encodings of PCD v0.7.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DataEncoding {
    /// Text, one point per line.
    Ascii,
    /// Raw little-endian points.
    Binary,
    /// LZF-compressed field-major data.
    BinaryCompressed,
}

impl DataEncoding {
    /// The word after `DATA` in the header.
    pub fn keyword(self) -> &'static str {
        match self {
            Self::Ascii => "ascii",
            Self::Binary => "binary",
            Self::BinaryCompressed => "binary_compressed",
        }
    }
}

/// A PCD file's cloud and metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct PcdCloud {
    /// The organized cloud (x y z only).
    pub cloud: OrganizedCloud,
    /// VIEWPOINT as in the file: tx ty tz qw qx qy qz.
    pub viewpoint: [f64; 7],
    /// How the data was stored.
    pub encoding: DataEncoding,
}

/// Why a PCD file could not be read or written.
#[derive(Debug, Error)]
pub enum PcdError {
    /// A header line is not valid UTF-8 text.
    #[error("PCD header line {line} is not text")]
    NotText {
        /// 1-based line number.
        line: usize,
    },
    /// A header line starts with an unknown keyword.
    #[error("PCD header line {line} is not a header field: {text:?}")]
    UnexpectedLine {
        /// 1-based line number.
        line: usize,
        /// The line (clipped).
        text: String,
    },
    /// A required header field is absent (or x, y or z is not among FIELDS).
    #[error("PCD header is missing {0}")]
    MissingField(&'static str),
    /// A header keyword appears twice.
    #[error("PCD header line {line} repeats {keyword}")]
    DuplicateField {
        /// 1-based line number.
        line: usize,
        /// The keyword.
        keyword: String,
    },
    /// FIELDS names x, y or z twice.
    #[error("PCD FIELDS names {0} twice")]
    DuplicateFieldName(&'static str),
    /// A header value does not parse.
    #[error("PCD header line {line}: bad {keyword} value {value:?}")]
    BadValue {
        /// 1-based line number.
        line: usize,
        /// The keyword.
        keyword: String,
        /// The offending value (clipped).
        value: String,
    },
    /// SIZE, TYPE or COUNT has a different number of entries than FIELDS.
    #[error("PCD {keyword} has {got} entries, FIELDS has {fields}")]
    FieldCountMismatch {
        /// SIZE, TYPE or COUNT.
        keyword: &'static str,
        /// Entries in FIELDS.
        fields: usize,
        /// Entries in this line.
        got: usize,
    },
    /// VERSION is not 0.7.
    #[error("PCD VERSION {0:?} is not supported (only 0.7)")]
    UnsupportedVersion(String),
    /// DATA is not ascii, binary or binary_compressed.
    #[error("PCD DATA {0:?} is not supported (ascii, binary, binary_compressed)")]
    UnsupportedData(String),
    /// A field's TYPE/SIZE/COUNT combination is not a PCD type.
    #[error("PCD field {field}: TYPE {ty} SIZE {size} COUNT {count} is not a supported type")]
    UnsupportedType {
        /// The field's name.
        field: String,
        /// I, U or F.
        ty: char,
        /// Bytes per element.
        size: usize,
        /// Elements.
        count: usize,
    },
    /// x, y or z is not one 4-byte float.
    #[error(
        "PCD field {field} must be TYPE F SIZE 4 COUNT 1, found TYPE {ty} SIZE {size} COUNT {count}"
    )]
    XyzNotFloat32 {
        /// x, y or z.
        field: &'static str,
        /// Its TYPE.
        ty: char,
        /// Its SIZE.
        size: usize,
        /// Its COUNT.
        count: usize,
    },
    /// POINTS disagrees with WIDTH × HEIGHT.
    #[error("PCD POINTS {points} is not WIDTH {width} × HEIGHT {height}")]
    PointsMismatch {
        /// POINTS.
        points: usize,
        /// WIDTH.
        width: usize,
        /// HEIGHT.
        height: usize,
    },
    /// The sizes overflow (or exceed the u32 sizes of binary_compressed).
    #[error("PCD data size overflows")]
    TooLarge,
    /// The data section ends early.
    #[error("PCD data truncated: needs {expected} {section}, file has {got}")]
    Truncated {
        /// What was being read.
        section: &'static str,
        /// Bytes needed.
        expected: usize,
        /// Bytes present.
        got: usize,
    },
    /// Bytes other than padding follow the data section.
    #[error("PCD file has {extra} bytes after its data")]
    TrailingData {
        /// How many.
        extra: usize,
    },
    /// An ascii data line has the wrong number of values.
    #[error("PCD ascii point {point} (line {line}) has {got} values, expected {expected}")]
    AsciiValueCount {
        /// 0-based point index.
        point: usize,
        /// 1-based line number in the file.
        line: usize,
        /// Values per point (Σ COUNT).
        expected: usize,
        /// Values on the line.
        got: usize,
    },
    /// An ascii x, y or z value is not a number.
    #[error("PCD ascii point {point} (line {line}): {value:?} is not a float")]
    AsciiNotFloat {
        /// 0-based point index.
        point: usize,
        /// 1-based line number in the file.
        line: usize,
        /// The token (clipped).
        value: String,
    },
    /// The binary_compressed uncompressed size disagrees with the header.
    #[error(
        "PCD binary_compressed stores {stored} uncompressed bytes, the header implies {expected}"
    )]
    UncompressedSize {
        /// The stored uint32.
        stored: usize,
        /// POINTS × point size.
        expected: usize,
    },
    /// The LZF stream is corrupt.
    #[error("PCD binary_compressed data: {0}")]
    Lzf(#[from] LzfError),
    /// Reading or writing the file failed.
    #[error("PCD file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// Parses a whole PCD file held in memory.
pub fn read_pcd(bytes: &[u8]) -> Result<PcdCloud, PcdError> {
    let (header, start) = header::parse(bytes)?;
    let body = &bytes[start..];
    let points = match header.data {
        DataEncoding::Ascii => body::read_ascii(&header, body, line_count(&bytes[..start]))?,
        DataEncoding::Binary => body::read_binary(&header, body)?,
        DataEncoding::BinaryCompressed => body::read_compressed(&header, body)?,
    };
    let cloud = OrganizedCloud::new(header.width, header.height, points).map_err(|_| {
        PcdError::PointsMismatch {
            points: header.points,
            width: header.width,
            height: header.height,
        }
    })?;
    Ok(PcdCloud {
        cloud,
        viewpoint: header.viewpoint,
        encoding: header.data,
    })
}

/// Reads and parses a PCD file.
pub fn read_pcd_file(path: &Path) -> Result<PcdCloud, PcdError> {
    let bytes = std::fs::read(path).map_err(|source| PcdError::Io {
        path: path.display().to_string(),
        source,
    })?;
    read_pcd(&bytes)
}

/// Encodes `cloud` as a PCD file in `encoding`, in PCL's style.
///
/// Errors only with [`PcdError::TooLarge`] when binary_compressed's u32 sizes cannot hold the
/// data (PCL's own limit: 1.5 × the data must fit in a u32).
pub fn write_pcd(cloud: CloudView<'_>, encoding: DataEncoding) -> Result<Vec<u8>, PcdError> {
    let mut out = header::write(cloud.width(), cloud.height(), encoding).into_bytes();
    match encoding {
        DataEncoding::Ascii => body::write_ascii(cloud.points(), &mut out),
        DataEncoding::Binary => body::write_binary(cloud.points(), &mut out),
        DataEncoding::BinaryCompressed => body::write_compressed(cloud.points(), &mut out)?,
    }
    Ok(out)
}

/// Writes `cloud` to a PCD file.
pub fn write_pcd_file(
    path: &Path,
    cloud: CloudView<'_>,
    encoding: DataEncoding,
) -> Result<(), PcdError> {
    let bytes = write_pcd(cloud, encoding)?;
    std::fs::write(path, bytes).map_err(|source| PcdError::Io {
        path: path.display().to_string(),
        source,
    })
}

fn line_count(bytes: &[u8]) -> usize {
    bytes.iter().filter(|&&b| b == b'\n').count()
}

#[cfg(test)]
mod tests;
