//! [`read`]: a whole recording back in memory, message by message in file order.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::RecordingError;
use crate::scan::scan;

/// One message read back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    /// Its channel's topic.
    pub topic: String,
    /// Its channel's schema name (empty if the channel has none).
    pub schema_name: String,
    /// Its channel's message encoding (`temper-wire`, `json`).
    pub message_encoding: String,
    /// The sequence number it was written with.
    pub sequence: u32,
    /// When it was logged (ns, the writer's clock).
    pub log_time_ns: u64,
    /// When it was published (ns, the writer's clock).
    pub publish_time_ns: u64,
    /// Its bytes, exactly as written.
    pub data: Vec<u8>,
}

/// Reads every message of a recording in file order; a file cut off mid-write (no summary, a truncated last chunk) yields every message of its complete chunks and sets `truncated`.
///
/// A chunk is all or nothing: its messages are kept only once all of its records are in the
/// file and its CRC checks out (which can be before the last bytes of its compressed frame,
/// such as lz4's 4-byte end mark).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Recording {
    /// Every message, in file order.
    pub messages: Vec<Message>,
    /// Metadata records by name (the last record of a name wins), "temper" among them.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// The file ends before its summary: readable up to the last complete chunk.
    pub truncated: bool,
}

/// Reads the recording at `path`; an error if it is not an MCAP file at all, or is damaged.
///
/// A file no longer than part of the MCAP magic (cut off before the writer's first flush)
/// reads as an empty, truncated recording.
pub fn read(path: &Path) -> Result<Recording, RecordingError> {
    let mut messages = Vec::new();
    let scan = scan(path, |channel, header, data| {
        messages.push(Message {
            topic: channel.topic.clone(),
            schema_name: channel.schema_name.clone(),
            message_encoding: channel.message_encoding.clone(),
            sequence: header.sequence,
            log_time_ns: header.log_time,
            publish_time_ns: header.publish_time,
            data: data.into_owned(),
        });
    })?;
    Ok(Recording {
        messages,
        metadata: scan.metadata,
        truncated: scan.truncated,
    })
}
