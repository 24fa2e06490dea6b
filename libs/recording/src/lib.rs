//! temper-recording: temper's MCAP recordings, written and read back, as a pure library.
//!
//! One file per rig and learning run holds every message between the rig's actors, as exact
//! bytes for replay, plus channels Foxglove can show (depth frames, clouds, poses, and JSON
//! time series for its Plot panel). This crate knows nothing of IPC or of temper's message
//! types: callers hand it bytes and names.
//!
//! # Why MCAP
//! MCAP is the container of ROS 2 bags (rosbag2's default storage), and Foxglove opens it
//! with no ROS install. It is chunked, compressed (zstd or lz4) and indexed, and stays
//! readable up to its last complete chunk when the writer dies mid-file. Times are u64 ns of
//! any clock the writer picks (temper uses its monotonic clock); `sequence` is a u32.
//!
//! # Why the Foxglove schemas are JSON + JSON Schema here
//! Foxglove reads `jsonschema`-encoded channels as well as protobuf ones. Writing its four
//! well-known schemas as JSON Schema text in [`foxglove`] needs only serde_json and base64,
//! where protobuf would need prost and a descriptor set, and the `foxglove` SDK crate pulls in
//! about 128 crates (tokio, tungstenite, prost) for a live server temper does not use.
//!
//! # Channels
//! | kind | topic | message encoding | schema name | schema encoding | schema data |
//! |---|---|---|---|---|---|
//! | [`ChannelKind::Raw`] exact bytes | `raw/<path>`, e.g. `raw/camera/depth` | `temper-wire` | the payload type, e.g. `temper::ScenePercept` | `temper-wire` | the caller's field list (UTF-8) |
//! | [`ChannelKind::Json`] | anything not under `raw/` | `json` | the caller's | `jsonschema` | the caller's JSON Schema |
//! | [`ChannelKind::Foxglove`] | anything not under `raw/` | `json` | `foxglove.RawImage`, `foxglove.PointCloud`, `foxglove.PoseInFrame`, `foxglove.FrameTransform` | `jsonschema` | [`foxglove::json_schema`] |
//!
//! Exact bytes are opaque here: temper's header travels inside them. Channels of one schema
//! name share one Schema record. Metadata records: `temper` (written by [`Writer::create`]),
//! and whatever the caller adds (e.g. `temper.lost` at the end).
//!
//! # Modules
//! - [`Writer`] (`writer.rs`): create, add channels, write, flush, finish.
//! - [`read()`] (`reader.rs`) and [`info()`] (`info.rs`): everything back in file order, or
//!   a per-channel summary, both from one streaming pass (`scan.rs`) that reads cut-off files
//!   up to their last complete chunk.
//! - [`export_csv`] (`export.rs`): a JSON channel's numbers as CSV.
//! - [`foxglove`]: the four schemas, their encoders, and decoders for depth frames and clouds.
//!
//! # Example
//! ```
//! use std::collections::BTreeMap;
//! use temper_recording::{ChannelKind, Compression, Writer, foxglove, read};
//!
//! # fn main() -> Result<(), temper_recording::RecordingError> {
//! let path = std::env::temp_dir().join(format!("temper-recording-doc-{}.mcap", std::process::id()));
//! let run = BTreeMap::from([("run".to_owned(), "s0-m1-seed3".to_owned())]);
//! let mut writer = Writer::create(&path, Compression::Zstd, 1 << 20, &run)?;
//! let raw = writer.channel("raw/learner/q", ChannelKind::Raw { type_name: "temper::Q", fields: "q: [f32]" })?;
//! let pose = writer.channel("arm/tool", ChannelKind::Foxglove(foxglove::FoxgloveSchema::PoseInFrame))?;
//! writer.write(raw, 0, 1_000, 1_000, &[1, 2, 3])?;
//! writer.write(pose, 0, 2_000, 2_000, &foxglove::pose_in_frame(2_000, "base", [0.1, 0.0, 0.3, 0.0, 0.0, 0.0, 1.0]))?;
//! writer.finish()?;
//!
//! let recording = read(&path)?;
//! assert_eq!(recording.messages[0].data, [1, 2, 3]);
//! assert_eq!(recording.metadata["temper"]["run"], "s0-m1-seed3");
//! assert!(!recording.truncated);
//! # std::fs::remove_file(&path).ok();
//! # Ok(())
//! # }
//! ```
//!
//! # Dependencies
//! - `mcap` (default features zstd + lz4, whose C sources build in-crate): the container.
//! - `serde`, `serde_json`, `base64`: the JSON channels and the Foxglove messages.
//! - `csv`: [`export_csv`]. `thiserror`: [`RecordingError`].

#![warn(missing_docs)]

mod channel;
mod error;
mod export;
pub mod foxglove;
mod info;
mod reader;
mod scan;
mod writer;

pub use channel::{
    ChannelId, ChannelKind, Compression, JSON_ENCODING, JSON_SCHEMA_ENCODING, RAW_PREFIX,
    WIRE_ENCODING,
};
pub use error::RecordingError;
pub use export::export_csv;
pub use foxglove::FoxgloveSchema;
pub use info::{ChannelInfo, Info, info};
pub use reader::{Message, Recording, read};
pub use writer::{MAX_CHUNK_SIZE, TEMPER_METADATA, Writer};
