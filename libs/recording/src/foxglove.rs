//! Foxglove's well-known schemas as JSON messages, so a recording opens in Foxglove's 3D and
//! Image panels with no ROS install and no Foxglove SDK.
//!
//! Each schema is a JSON Schema written here ([`json_schema`], the files in
//! `src/foxglove/schemas/`), and each message is JSON written with serde_json. Bytes fields
//! (`data`) are base64 strings, so a depth frame's NaN pixels survive bit for bit; a
//! timestamp is `{"sec": u32, "nsec": u32}` (stamps in ns, saturating at `u32::MAX` seconds);
//! a pose is `[x, y, z, qx, qy, qz, qw]` in metres, and must be finite (JSON has no NaN:
//! serde_json writes it as `null`, which the decoders refuse). All packed numbers are
//! little-endian, as Foxglove reads them.

mod cloud;
mod image;
mod messages;
mod pose;

pub use cloud::{DecodedCloud, decode_point_cloud, point_cloud};
pub use image::{DecodedImage, decode_raw_image, raw_image};
pub use pose::{frame_transform, pose_in_frame};

/// Foxglove's `NumericType` of a 16-bit unsigned field.
pub const UINT16: u8 = 3;
/// Foxglove's `NumericType` of a 32-bit float field.
pub const FLOAT32: u8 = 7;
/// Foxglove's `NumericType` of a 64-bit float field.
pub const FLOAT64: u8 = 8;

/// The Foxglove schemas temper writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FoxgloveSchema {
    /// A depth frame (`32FC1` in m, or `16UC1` in mm).
    RawImage,
    /// A point cloud (perceived and edge clouds).
    PointCloud,
    /// A pose in a frame (the tool pose).
    PoseInFrame,
    /// A transform between frames (the camera mount).
    FrameTransform,
}

impl FoxgloveSchema {
    /// Every schema, in declaration order.
    pub const ALL: [FoxgloveSchema; 4] = [
        FoxgloveSchema::RawImage,
        FoxgloveSchema::PointCloud,
        FoxgloveSchema::PoseInFrame,
        FoxgloveSchema::FrameTransform,
    ];

    /// Its schema name, e.g. `foxglove.RawImage`.
    pub fn name(self) -> &'static str {
        match self {
            FoxgloveSchema::RawImage => "foxglove.RawImage",
            FoxgloveSchema::PointCloud => "foxglove.PointCloud",
            FoxgloveSchema::PoseInFrame => "foxglove.PoseInFrame",
            FoxgloveSchema::FrameTransform => "foxglove.FrameTransform",
        }
    }
}

/// The JSON Schema text of `s` (schema encoding `jsonschema`).
pub fn json_schema(s: FoxgloveSchema) -> &'static str {
    match s {
        FoxgloveSchema::RawImage => include_str!("foxglove/schemas/RawImage.json"),
        FoxgloveSchema::PointCloud => include_str!("foxglove/schemas/PointCloud.json"),
        FoxgloveSchema::PoseInFrame => include_str!("foxglove/schemas/PoseInFrame.json"),
        FoxgloveSchema::FrameTransform => include_str!("foxglove/schemas/FrameTransform.json"),
    }
}
