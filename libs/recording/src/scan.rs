//! One pass over a recording in file order, shared by [`read`](crate::read) and
//! [`info`](crate::info): streams the file (one chunk in memory at a time), links messages
//! to their channels, and tells a cut-off end from damage.
//!
//! Chunk CRCs are checked before any message of the chunk is handed on (mcap's
//! `prevalidate_chunk_crcs`), so a chunk cut off by a crash yields nothing, and a damaged one
//! is an error rather than wrong bytes.

use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;

use mcap::records::{MessageHeader, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::{MAGIC, McapError};

use crate::error::RecordingError;

/// The longest record, or decompressed chunk, read: 4 × [`MAX_CHUNK_SIZE`](crate::MAX_CHUNK_SIZE),
/// room for a full chunk plus the message that overfilled it. A damaged length field then costs
/// at most this much memory before it is refused.
const RECORD_LIMIT: usize = 1 << 30;

/// A channel as its Channel record (and Schema record) describe it.
#[derive(Debug, Clone)]
pub(crate) struct ChannelMeta {
    pub topic: String,
    pub schema_name: String,
    pub message_encoding: String,
}

/// What a pass found besides the messages.
#[derive(Debug, Default)]
pub(crate) struct Scan {
    /// Every channel, by id.
    pub channels: BTreeMap<u16, ChannelMeta>,
    /// Metadata records by name (the last of a name wins).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// The file ends before its footer and end magic.
    pub truncated: bool,
    /// The file's length.
    pub file_bytes: u64,
}

/// Reads `path` from start to end, calling `on_message` for every message in file order.
pub(crate) fn scan(
    path: &Path,
    mut on_message: impl FnMut(&ChannelMeta, &MessageHeader, Cow<'_, [u8]>),
) -> Result<Scan, RecordingError> {
    let io_error = |source| RecordingError::Io {
        action: "reading",
        path: path.to_owned(),
        source,
    };
    let mut file = File::open(path).map_err(io_error)?;
    let file_bytes = file.metadata().map_err(io_error)?.len();
    let (starts_well, ends_well) = check_magic(&mut file, file_bytes).map_err(io_error)?;
    let mut scan = Scan {
        file_bytes,
        ..Scan::default()
    };
    match starts_well {
        Start::Magic => {}
        // Cut off before the writer's first flush: an empty recording, not a foreign file.
        Start::PartOfMagic => {
            scan.truncated = true;
            return Ok(scan);
        }
        Start::Other => {
            return Err(RecordingError::NotMcap {
                path: path.to_owned(),
            });
        }
    }

    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(RECORD_LIMIT),
    );
    let mut input = BufReader::new(file);
    let mut unread = file_bytes;
    let mut schemas: HashMap<u16, String> = HashMap::new();
    let mut messages = 0u64;
    let mut in_summary = false;
    let mut footer = false;
    while let Some(event) = reader.next_event() {
        let (opcode, data) = match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                // Never buffer more than the file still holds, whatever a length field claims.
                let want = need.min(usize::try_from(unread).unwrap_or(usize::MAX));
                let got = input.read(reader.insert(want)).map_err(io_error)?;
                unread = unread.saturating_sub(got as u64);
                reader.notify_read(got);
                continue;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => (opcode, data),
            Err(McapError::UnexpectedEof | McapError::RecordTooLarge { .. }) => {
                // The end of the file is cut off (or a length claims more than any record
                // holds, which reads the same): what came before stands.
                scan.truncated = true;
                break;
            }
            Err(e) => return Err(corrupt(path, messages, &e.to_string())),
        };
        let record = mcap::parse_record(opcode, data)
            .map_err(|e| corrupt(path, messages, &e.to_string()))?;
        match record {
            Record::DataEnd(_) => in_summary = true,
            Record::Footer(_) => footer = true,
            // The summary repeats schemas and channels; the data section already had them.
            _ if in_summary => {}
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            Record::Channel(channel) => {
                let schema_name = if channel.schema_id == 0 {
                    String::new()
                } else {
                    match schemas.get(&channel.schema_id) {
                        Some(name) => name.clone(),
                        None => {
                            let problem = format!(
                                "channel `{}` names schema {} before any Schema record of it",
                                channel.topic, channel.schema_id
                            );
                            return Err(corrupt(path, messages, &problem));
                        }
                    }
                };
                scan.channels.insert(
                    channel.id,
                    ChannelMeta {
                        topic: channel.topic,
                        schema_name,
                        message_encoding: channel.message_encoding,
                    },
                );
            }
            Record::Message { header, data } => {
                let Some(channel) = scan.channels.get(&header.channel_id) else {
                    let problem = format!(
                        "a message on channel {} comes before that channel's record",
                        header.channel_id
                    );
                    return Err(corrupt(path, messages, &problem));
                };
                messages += 1;
                on_message(channel, &header, data);
            }
            Record::Metadata(metadata) => {
                scan.metadata.insert(metadata.name, metadata.metadata);
            }
            _ => {}
        }
    }
    scan.truncated |= !(footer && ends_well);
    Ok(scan)
}

/// How the file starts.
enum Start {
    /// With the MCAP magic.
    Magic,
    /// With a strict prefix of it (including nothing at all), and then ends.
    PartOfMagic,
    /// With anything else.
    Other,
}

/// How the file starts, and whether it ends with the magic; leaves the file at its start.
fn check_magic(file: &mut File, len: u64) -> std::io::Result<(Start, bool)> {
    let mut head = Vec::with_capacity(MAGIC.len());
    (&mut *file)
        .take(MAGIC.len() as u64)
        .read_to_end(&mut head)?;
    let start = if head == MAGIC {
        Start::Magic
    } else if MAGIC.starts_with(&head) && len < MAGIC.len() as u64 {
        Start::PartOfMagic
    } else {
        Start::Other
    };
    let mut ends_well = false;
    if len >= 2 * MAGIC.len() as u64 {
        let mut tail = vec![0u8; MAGIC.len()];
        file.seek(SeekFrom::End(-(MAGIC.len() as i64)))?;
        file.read_exact(&mut tail)?;
        ends_well = tail == MAGIC;
    }
    file.seek(SeekFrom::Start(0))?;
    Ok((start, ends_well))
}

fn corrupt(path: &Path, messages: u64, problem: &str) -> RecordingError {
    RecordingError::Corrupt {
        path: path.to_owned(),
        place: format!("after its first {messages} messages"),
        problem: problem.to_owned(),
    }
}
