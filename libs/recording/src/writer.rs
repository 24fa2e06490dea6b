//! [`Writer`]: one recording file, written append-only, chunk by chunk.
//!
//! Chunks are built in memory and written whole (mcap's `disable_seeking`), so the file only
//! ever grows: a crash leaves complete chunks followed at most by one cut-off record, which
//! [`read`](crate::read) recognises. zstd compresses on the caller's thread
//! (`compression_threads(0)`): a rig's recorder must not start worker threads of its own.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use mcap::records::{MessageHeader, Metadata};
use mcap::{McapError, WriteOptions};

use crate::channel::{ChannelId, ChannelKind, Compression};

/// zstd's level: 1, its fastest standard level (rosbag2's zstd default too). Against the
/// library's default of 3 it compresses a recorded depth frame about twice as fast, into a
/// file some 10 % larger: a recorder shares its cores with the rig it records.
const ZSTD_LEVEL: u32 = 1;
use crate::error::RecordingError;

/// The largest chunk size [`Writer::create`] accepts: a chunk is buffered whole in memory,
/// and a reader decompresses chunks of up to 4 × this (so a message must stay below 768 MiB).
pub const MAX_CHUNK_SIZE: u64 = 1 << 28;

/// The name of the Metadata record [`Writer::create`] writes.
pub const TEMPER_METADATA: &str = "temper";

/// Writes one MCAP recording to a buffered file.
///
/// Dropping a `Writer` without [`finish`](Writer::finish) still tries to complete the file
/// (mcap's writer does so on drop) but cannot report a failure: call `finish`.
pub struct Writer {
    path: PathBuf,
    mcap: mcap::Writer<CountingFile>,
    written: Arc<AtomicU64>,
    /// Schema name → (encoding, data, id): one Schema record per name.
    schemas: HashMap<String, (&'static str, Vec<u8>, u16)>,
    /// Topic → its channel and the schema name it was added with.
    topics: HashMap<String, (ChannelId, String)>,
    /// Channel id → topic, to name the topic in errors.
    channel_topics: HashMap<u16, String>,
}

impl std::fmt::Debug for Writer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Writer")
            .field("path", &self.path)
            .field("bytes_written", &self.bytes_written())
            .field("channels", &self.channel_topics.len())
            .finish_non_exhaustive()
    }
}

impl Writer {
    /// Creates `path` (and its parent folders); `metadata` goes into an MCAP Metadata record named "temper".
    ///
    /// An existing file at `path` is replaced. `chunk_size` is the uncompressed size after which
    /// a chunk is closed (at most [`MAX_CHUNK_SIZE`]). The header and the metadata are flushed
    /// before this returns, so the file is a readable (empty) recording from the start.
    pub fn create(
        path: &Path,
        compression: Compression,
        chunk_size: u64,
        metadata: &BTreeMap<String, String>,
    ) -> Result<Writer, RecordingError> {
        if chunk_size > MAX_CHUNK_SIZE {
            return Err(RecordingError::ChunkSize {
                path: path.to_owned(),
                chunk_size,
                max: MAX_CHUNK_SIZE,
            });
        }
        let io_error = |action, source| RecordingError::Io {
            action,
            path: path.to_owned(),
            source,
        };
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| io_error("creating the folder of", e))?;
        }
        let file = File::create(path).map_err(|e| io_error("creating", e))?;
        let written = Arc::new(AtomicU64::new(0));
        let sink = CountingFile {
            file: BufWriter::new(file),
            position: 0,
            written: Arc::clone(&written),
        };
        let options = WriteOptions::new()
            .compression(match compression {
                Compression::None => None,
                Compression::Lz4 => Some(mcap::Compression::Lz4),
                Compression::Zstd => Some(mcap::Compression::Zstd),
            })
            .compression_level(match compression {
                Compression::Zstd => ZSTD_LEVEL,
                Compression::None | Compression::Lz4 => 0,
            })
            .chunk_size(Some(chunk_size))
            .disable_seeking(true)
            .compression_threads(0)
            .library(format!(
                "temper-recording/{} {}",
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ));
        let mcap = options
            .create(sink)
            .map_err(|source| write_error("starting the file", path, source))?;
        let mut writer = Writer {
            path: path.to_owned(),
            mcap,
            written,
            schemas: HashMap::new(),
            topics: HashMap::new(),
            channel_topics: HashMap::new(),
        };
        writer.metadata(TEMPER_METADATA, metadata)?;
        writer.flush()?;
        Ok(writer)
    }

    /// Adds a channel (schemas are shared between channels of the same schema name).
    ///
    /// Adding a topic again with the same kind returns its first id; with another kind, or a
    /// schema name already used with other schema text, it is an error. Exact-bytes topics are
    /// `raw/<path>`, and no other kind may use `raw/`.
    pub fn channel(
        &mut self,
        topic: &str,
        kind: ChannelKind<'_>,
    ) -> Result<ChannelId, RecordingError> {
        if let Some(problem) = kind.topic_problem(topic) {
            return Err(RecordingError::Topic {
                path: self.path.clone(),
                topic: topic.to_owned(),
                problem,
            });
        }
        let layout = kind.layout();
        let known_schema = self.schemas.get(layout.schema_name);
        if let Some((encoding, data, _)) = known_schema {
            let what = if *encoding != layout.schema_encoding {
                Some("encoding")
            } else if data.as_slice() != layout.schema_data {
                Some("schema text")
            } else {
                None
            };
            if let Some(what) = what {
                return Err(RecordingError::SchemaConflict {
                    path: self.path.clone(),
                    topic: topic.to_owned(),
                    schema: layout.schema_name.to_owned(),
                    what,
                });
            }
        }
        if let Some((id, schema_name)) = self.topics.get(topic) {
            // Same schema name means same schema (checked above), and the schema fixes the kind.
            if schema_name == layout.schema_name {
                return Ok(*id);
            }
            return Err(RecordingError::Topic {
                path: self.path.clone(),
                topic: topic.to_owned(),
                problem: format!(
                    "it was already added with schema `{schema_name}`, not `{}`",
                    layout.schema_name
                ),
            });
        }
        let schema_id = match known_schema {
            Some((_, _, id)) => *id,
            None => {
                let id = self
                    .mcap
                    .add_schema(
                        layout.schema_name,
                        layout.schema_encoding,
                        layout.schema_data,
                    )
                    .map_err(|source| {
                        write_error(
                            &format!("adding schema `{}`", layout.schema_name),
                            &self.path,
                            source,
                        )
                    })?;
                self.schemas.insert(
                    layout.schema_name.to_owned(),
                    (layout.schema_encoding, layout.schema_data.to_vec(), id),
                );
                id
            }
        };
        let id = self
            .mcap
            .add_channel(schema_id, topic, layout.message_encoding, &BTreeMap::new())
            .map_err(|source| {
                write_error(&format!("adding topic `{topic}`"), &self.path, source)
            })?;
        self.topics.insert(
            topic.to_owned(),
            (ChannelId(id), layout.schema_name.to_owned()),
        );
        self.channel_topics.insert(id, topic.to_owned());
        Ok(ChannelId(id))
    }

    /// Writes one message on `channel`: `data` is stored exactly as given.
    pub fn write(
        &mut self,
        channel: ChannelId,
        sequence: u32,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &[u8],
    ) -> Result<(), RecordingError> {
        let Some(topic) = self.channel_topics.get(&channel.0) else {
            return Err(RecordingError::UnknownChannel {
                path: self.path.clone(),
                channel: channel.0,
            });
        };
        let header = MessageHeader {
            channel_id: channel.0,
            sequence,
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        self.mcap
            .write_to_known_channel(&header, data)
            .map_err(|source| {
                write_error(
                    &format!("writing message {sequence} on topic `{topic}`"),
                    &self.path,
                    source,
                )
            })
    }

    /// Ends the current chunk and flushes it to the file (so a crash after this loses nothing before it).
    ///
    /// The bytes reach the operating system, which keeps them through a crash of this
    /// process; [`finish`](Writer::finish) also syncs them to the disk.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        self.mcap
            .flush()
            .map_err(|source| write_error("flushing", &self.path, source))
    }

    /// Bytes written to the file so far (approximate is fine, but monotone).
    ///
    /// Counts bytes handed to the file's buffer: the chunk being built is not counted until it
    /// is closed.
    pub fn bytes_written(&self) -> u64 {
        self.written.load(Ordering::Relaxed)
    }

    /// Adds a Metadata record (e.g. "temper.lost" with per-topic lost counts at the end).
    ///
    /// This closes the current chunk. A reader keeps the last record of each name.
    pub fn metadata(
        &mut self,
        name: &str,
        map: &BTreeMap<String, String>,
    ) -> Result<(), RecordingError> {
        let record = Metadata {
            name: name.to_owned(),
            metadata: map.clone(),
        };
        self.mcap.write_metadata(&record).map_err(|source| {
            write_error(&format!("writing metadata `{name}`"), &self.path, source)
        })
    }

    /// Writes the summary and index and closes the file.
    pub fn finish(mut self) -> Result<(), RecordingError> {
        self.mcap
            .finish()
            .map_err(|source| write_error("writing the summary", &self.path, source))?;
        let io_error = |action, source| RecordingError::Io {
            action,
            path: self.path.clone(),
            source,
        };
        let file = self
            .mcap
            .into_inner()
            .file
            .into_inner()
            .map_err(|e| io_error("flushing", e.into_error()))?;
        file.sync_all().map_err(|e| io_error("syncing", e))
    }
}

fn write_error(action: &str, path: &Path, source: McapError) -> RecordingError {
    RecordingError::Write {
        action: action.to_owned(),
        path: path.to_owned(),
        source,
    }
}

/// The file under the mcap writer: counts what is written, and answers `stream_position`
/// itself so that asking for it does not flush the buffer.
struct CountingFile {
    file: BufWriter<File>,
    position: u64,
    written: Arc<AtomicU64>,
}

impl Write for CountingFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.file.write(buf)?;
        self.position += n as u64;
        self.written.fetch_max(self.position, Ordering::Relaxed);
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl Seek for CountingFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.position = self.file.seek(pos)?;
        Ok(self.position)
    }

    fn stream_position(&mut self) -> io::Result<u64> {
        Ok(self.position)
    }
}
