//! [`RecordingError`]: every way writing, reading or decoding a recording can fail, each message
//! naming the file, topic or field it is about.

use std::io;
use std::path::PathBuf;

/// What went wrong with a recording, naming the file, topic or field concerned.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The file (or its folder) could not be created, read, written or flushed.
    #[error("{action} {path}: {source}")]
    Io {
        /// What was being done ("creating", "reading", ...).
        action: &'static str,
        /// The recording.
        path: PathBuf,
        /// The operating system's error.
        source: io::Error,
    },
    /// The file does not start with the MCAP magic bytes, so it is not a recording at all.
    #[error("{path} is not an MCAP file (it does not start with the MCAP magic bytes)")]
    NotMcap {
        /// The file.
        path: PathBuf,
    },
    /// The mcap library refused a write (or failed underneath it).
    #[error("{action} in {path}: {source}")]
    Write {
        /// What was being written ("message on topic `raw/camera/depth`", ...).
        action: String,
        /// The recording.
        path: PathBuf,
        /// The mcap library's error.
        source: mcap::McapError,
    },
    /// A complete record of the file could not be decoded (not a cut-off end: damaged bytes).
    #[error("{path} is damaged ({place}): {problem}")]
    Corrupt {
        /// The recording.
        path: PathBuf,
        /// Where in the file ("chunk 3", "a record after chunk 2", ...).
        place: String,
        /// What is wrong.
        problem: String,
    },
    /// A chunk size the writer cannot buffer.
    #[error("chunk size {chunk_size} for {path} is over the {max}-byte limit")]
    ChunkSize {
        /// The recording.
        path: PathBuf,
        /// The size asked for.
        chunk_size: u64,
        /// The largest size allowed.
        max: u64,
    },
    /// A topic that breaks the naming rule: exact-bytes channels live under `raw/`, nothing else does.
    #[error("topic `{topic}` in {path}: {problem}")]
    Topic {
        /// The recording.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// What is wrong with it.
        problem: String,
    },
    /// Two channels use one schema name with different schema text.
    #[error("topic `{topic}` in {path}: schema `{schema}` was already added with different {what}")]
    SchemaConflict {
        /// The recording.
        path: PathBuf,
        /// The topic being added.
        topic: String,
        /// The schema name.
        schema: String,
        /// "encoding" or "schema text".
        what: &'static str,
    },
    /// A [`ChannelId`](crate::ChannelId) this writer never handed out.
    #[error("channel id {channel} was not added to {path}")]
    UnknownChannel {
        /// The recording.
        path: PathBuf,
        /// The id.
        channel: u16,
    },
    /// No message of the recording has this topic.
    #[error("no messages on topic `{topic}`; the recording's topics are: {known}")]
    UnknownTopic {
        /// The topic asked for.
        topic: String,
        /// The topics that do have messages, comma-separated.
        known: String,
    },
    /// The topic is not a JSON channel, so it has no fields to export.
    #[error(
        "topic `{topic}` is not a JSON channel (its encoding is `{encoding}`); the JSON channels are: {json_topics}"
    )]
    NotJson {
        /// The topic asked for.
        topic: String,
        /// Its message encoding.
        encoding: String,
        /// The JSON topics, comma-separated.
        json_topics: String,
    },
    /// A JSON message that does not parse, or lacks what its schema requires.
    #[error("{what}: {problem}")]
    Decode {
        /// The message ("foxglove.RawImage", "message 4 of topic `learner/q`", ...).
        what: String,
        /// What is wrong.
        problem: String,
    },
    /// Writing the CSV output failed.
    #[error("writing CSV of topic `{topic}`: {source}")]
    Csv {
        /// The topic being exported.
        topic: String,
        /// The csv crate's error (usually I/O underneath).
        source: csv::Error,
    },
}
