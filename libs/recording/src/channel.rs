//! What a channel is: its kind (exact bytes, JSON, or a Foxglove schema), the encodings and
//! topic rule each kind implies, and the chunk [`Compression`].

use serde::{Deserialize, Serialize};

use crate::foxglove::FoxgloveSchema;

/// The prefix of every exact-bytes topic, and of no other topic.
pub const RAW_PREFIX: &str = "raw/";
/// Message and schema encoding of exact-bytes channels: temper's own wire format, opaque here.
pub const WIRE_ENCODING: &str = "temper-wire";
/// Message encoding of JSON and Foxglove channels.
pub const JSON_ENCODING: &str = "json";
/// Schema encoding of JSON and Foxglove channels.
pub const JSON_SCHEMA_ENCODING: &str = "jsonschema";

/// How chunks are compressed (`none`, `lz4` or `zstd` in configuration files).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Compression {
    /// Chunks stored as written.
    None,
    /// LZ4 frames: fast, larger files.
    Lz4,
    /// Zstandard: smaller files at a little more CPU (the default).
    #[default]
    Zstd,
}

/// A channel added to a [`Writer`](crate::Writer), to write its messages with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ChannelId(pub u16);

/// What a channel carries, which fixes its encodings and schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelKind<'a> {
    /// Exact bytes of a temper payload (`temper-wire`); the topic must start with `raw/`.
    Raw {
        /// The payload type, the schema name (e.g. `temper::ScenePercept`).
        type_name: &'a str,
        /// The field list, stored as the schema text.
        fields: &'a str,
    },
    /// JSON messages described by a JSON Schema.
    Json {
        /// The schema name.
        schema_name: &'a str,
        /// The JSON Schema text (`{"type":"object"}` will do).
        json_schema: &'a str,
    },
    /// JSON messages of one of Foxglove's well-known schemas, viewable in its panels.
    Foxglove(FoxgloveSchema),
}

/// A kind resolved to what goes into the MCAP Schema and Channel records.
pub(crate) struct ChannelLayout<'a> {
    /// Schema record name.
    pub schema_name: &'a str,
    /// Schema record encoding.
    pub schema_encoding: &'static str,
    /// Schema record data.
    pub schema_data: &'a [u8],
    /// Channel record message encoding.
    pub message_encoding: &'static str,
}

impl<'a> ChannelKind<'a> {
    /// The schema and encodings this kind writes.
    pub(crate) fn layout(&self) -> ChannelLayout<'a> {
        match *self {
            ChannelKind::Raw { type_name, fields } => ChannelLayout {
                schema_name: type_name,
                schema_encoding: WIRE_ENCODING,
                schema_data: fields.as_bytes(),
                message_encoding: WIRE_ENCODING,
            },
            ChannelKind::Json {
                schema_name,
                json_schema,
            } => ChannelLayout {
                schema_name,
                schema_encoding: JSON_SCHEMA_ENCODING,
                schema_data: json_schema.as_bytes(),
                message_encoding: JSON_ENCODING,
            },
            ChannelKind::Foxglove(schema) => ChannelLayout {
                schema_name: schema.name(),
                schema_encoding: JSON_SCHEMA_ENCODING,
                schema_data: crate::foxglove::json_schema(schema).as_bytes(),
                message_encoding: JSON_ENCODING,
            },
        }
    }

    /// Why `topic` does not suit this kind, if it does not.
    pub(crate) fn topic_problem(&self, topic: &str) -> Option<String> {
        let raw_topic = topic.starts_with(RAW_PREFIX);
        let raw_kind = matches!(self, ChannelKind::Raw { .. });
        if topic.is_empty() {
            Some("a topic must not be empty".to_owned())
        } else if raw_kind && (!raw_topic || topic.len() == RAW_PREFIX.len()) {
            Some(format!(
                "an exact-bytes channel's topic must be `{RAW_PREFIX}<path>`"
            ))
        } else if !raw_kind && raw_topic {
            Some(format!(
                "topics under `{RAW_PREFIX}` are for exact-bytes channels only"
            ))
        } else {
            None
        }
    }
}
