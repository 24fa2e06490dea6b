//! The JSON shapes of Foxglove's messages and their parts, shared by encoders and decoders.

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD;
use serde::{Deserialize, Serialize};

use crate::error::RecordingError;

const NS_PER_S: u64 = 1_000_000_000;

/// `{"sec", "nsec"}`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub(super) struct Timestamp {
    sec: u32,
    nsec: u32,
}

impl Timestamp {
    /// Splits a stamp in ns (saturating at `u32::MAX` s, the year 2106 on a Unix clock).
    pub fn from_ns(ns: u64) -> Timestamp {
        match u32::try_from(ns / NS_PER_S) {
            Ok(sec) => Timestamp {
                sec,
                nsec: (ns % NS_PER_S) as u32,
            },
            Err(_) => Timestamp {
                sec: u32::MAX,
                nsec: (NS_PER_S - 1) as u32,
            },
        }
    }

    /// Back to ns; `what` names the message in the error.
    pub fn to_ns(self, what: &str) -> Result<u64, RecordingError> {
        if u64::from(self.nsec) >= NS_PER_S {
            return Err(decode_error(
                what,
                format!("timestamp.nsec {} is not below 10^9", self.nsec),
            ));
        }
        Ok(u64::from(self.sec) * NS_PER_S + u64::from(self.nsec))
    }
}

/// `{"x", "y", "z"}`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub(super) struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `{"x", "y", "z", "w"}`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub(super) struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

/// `{"position", "orientation"}`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub(super) struct Pose {
    pub position: Vector3,
    pub orientation: Quaternion,
}

impl Pose {
    /// From `[x, y, z, qx, qy, qz, qw]`.
    pub fn from_array([x, y, z, qx, qy, qz, qw]: [f64; 7]) -> Pose {
        Pose {
            position: Vector3 { x, y, z },
            orientation: Quaternion {
                x: qx,
                y: qy,
                z: qz,
                w: qw,
            },
        }
    }

    /// To `[x, y, z, qx, qy, qz, qw]`.
    pub fn to_array(self) -> [f64; 7] {
        let Pose {
            position: p,
            orientation: q,
        } = self;
        [p.x, p.y, p.z, q.x, q.y, q.z, q.w]
    }
}

/// `foxglove.RawImage`.
#[derive(Debug, Serialize, Deserialize)]
pub(super) struct RawImage {
    pub timestamp: Timestamp,
    pub frame_id: String,
    pub width: u32,
    pub height: u32,
    pub encoding: String,
    pub step: u32,
    /// base64.
    pub data: String,
}

/// `foxglove.PackedElementField`.
#[derive(Debug, Serialize, Deserialize)]
pub(super) struct PackedElementField {
    pub name: String,
    pub offset: u32,
    /// A `foxglove.NumericType` value.
    #[serde(rename = "type")]
    pub numeric_type: u8,
}

/// `foxglove.PointCloud`.
#[derive(Debug, Serialize, Deserialize)]
pub(super) struct PointCloud {
    pub timestamp: Timestamp,
    pub frame_id: String,
    pub pose: Pose,
    pub point_stride: u32,
    pub fields: Vec<PackedElementField>,
    /// base64.
    pub data: String,
}

/// `foxglove.PoseInFrame`.
#[derive(Debug, Serialize, Deserialize)]
pub(super) struct PoseInFrame {
    pub timestamp: Timestamp,
    pub frame_id: String,
    pub pose: Pose,
}

/// `foxglove.FrameTransform`.
#[derive(Debug, Serialize, Deserialize)]
pub(super) struct FrameTransform {
    pub timestamp: Timestamp,
    pub parent_frame_id: String,
    pub child_frame_id: String,
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// The JSON bytes of `message`.
pub(super) fn to_json(message: &impl Serialize) -> Vec<u8> {
    // These structs hold only strings, numbers and arrays (no maps, no fallible Serialize
    // impls), for which serde_json cannot fail; NaN becomes `null`.
    serde_json::to_vec(message).unwrap_or_default()
}

/// Parses `json` as `T`, naming `what` in the error.
pub(super) fn from_json<'a, T: Deserialize<'a>>(
    json: &'a [u8],
    what: &str,
) -> Result<T, RecordingError> {
    serde_json::from_slice(json).map_err(|e| decode_error(what, e.to_string()))
}

/// base64 of `bytes`.
pub(super) fn base64(bytes: &[u8]) -> String {
    STANDARD.encode(bytes)
}

/// The bytes of base64 `text`, naming `what` in the error.
pub(super) fn unbase64(text: &str, what: &str) -> Result<Vec<u8>, RecordingError> {
    STANDARD
        .decode(text)
        .map_err(|e| decode_error(what, format!("data is not base64: {e}")))
}

/// A [`RecordingError::Decode`] about `what`.
pub(super) fn decode_error(what: &str, problem: String) -> RecordingError {
    RecordingError::Decode {
        what: what.to_owned(),
        problem,
    }
}
