//! [`info`]: what a recording holds, per channel, without keeping its messages.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use crate::error::RecordingError;
use crate::scan::scan;

/// One channel of a recording, summed over its messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// The topic.
    pub topic: String,
    /// The schema name (empty if none).
    pub schema_name: String,
    /// The message encoding.
    pub message_encoding: String,
    /// How many messages it has.
    pub messages: u64,
    /// Its earliest log time (ns), if it has messages.
    pub first_ns: Option<u64>,
    /// Its latest log time (ns), if it has messages.
    pub last_ns: Option<u64>,
    /// The sum of its messages' payload bytes.
    pub bytes: u64,
}

/// What a recording holds: channels in the order they were added, its span and metadata.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Info {
    /// Every channel, messages or not, in the order they were added.
    pub channels: Vec<ChannelInfo>,
    /// The earliest log time (ns) of any message.
    pub start_ns: Option<u64>,
    /// The latest log time (ns) of any message.
    pub end_ns: Option<u64>,
    /// Metadata records by name (the last record of a name wins).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// The file ends before its summary: readable up to the last complete chunk.
    pub truncated: bool,
    /// The file's size.
    pub file_bytes: u64,
}

/// Reads `path` once through and sums it up per channel (the same checks as [`read`](crate::read)).
pub fn info(path: &Path) -> Result<Info, RecordingError> {
    #[derive(Default)]
    struct Sums {
        messages: u64,
        first_ns: Option<u64>,
        last_ns: Option<u64>,
        bytes: u64,
    }
    let mut sums: BTreeMap<u16, Sums> = BTreeMap::new();
    let scan = scan(path, |_, header, data| {
        let s = sums.entry(header.channel_id).or_default();
        s.messages += 1;
        s.bytes += data.len() as u64;
        s.first_ns = Some(
            s.first_ns
                .map_or(header.log_time, |t| t.min(header.log_time)),
        );
        s.last_ns = Some(
            s.last_ns
                .map_or(header.log_time, |t| t.max(header.log_time)),
        );
    })?;
    let channels: Vec<ChannelInfo> = scan
        .channels
        .into_iter()
        .map(|(id, meta)| {
            let s = sums.remove(&id).unwrap_or_default();
            ChannelInfo {
                topic: meta.topic,
                schema_name: meta.schema_name,
                message_encoding: meta.message_encoding,
                messages: s.messages,
                first_ns: s.first_ns,
                last_ns: s.last_ns,
                bytes: s.bytes,
            }
        })
        .collect();
    Ok(Info {
        start_ns: channels.iter().filter_map(|c| c.first_ns).min(),
        end_ns: channels.iter().filter_map(|c| c.last_ns).max(),
        channels,
        metadata: scan.metadata,
        truncated: scan.truncated,
        file_bytes: scan.file_bytes,
    })
}

impl fmt::Display for Info {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let start = self.start_ns.unwrap_or(0);
        let seconds = |t: Option<u64>| match t {
            Some(t) => format!("{:.3}", t.saturating_sub(start) as f64 * 1e-9),
            None => "-".to_owned(),
        };
        let header = [
            "topic",
            "schema",
            "messages",
            "first (s)",
            "last (s)",
            "bytes",
        ];
        let rows: Vec<[String; 6]> = self
            .channels
            .iter()
            .map(|c| {
                [
                    c.topic.clone(),
                    c.schema_name.clone(),
                    c.messages.to_string(),
                    seconds(c.first_ns),
                    seconds(c.last_ns),
                    c.bytes.to_string(),
                ]
            })
            .collect();
        let mut widths = header.map(str::len);
        for row in &rows {
            for (w, cell) in widths.iter_mut().zip(row) {
                *w = (*w).max(cell.chars().count());
            }
        }
        let line = |f: &mut fmt::Formatter<'_>, cells: [&str; 6]| {
            // Names left-aligned, numbers right-aligned.
            writeln!(
                f,
                "{:<w0$}  {:<w1$}  {:>w2$}  {:>w3$}  {:>w4$}  {:>w5$}",
                cells[0],
                cells[1],
                cells[2],
                cells[3],
                cells[4],
                cells[5],
                w0 = widths[0],
                w1 = widths[1],
                w2 = widths[2],
                w3 = widths[3],
                w4 = widths[4],
                w5 = widths[5],
            )
        };
        line(f, header)?;
        for row in &rows {
            line(f, row.each_ref().map(String::as_str))?;
        }
        match (self.start_ns, self.end_ns) {
            (Some(s), Some(e)) => writeln!(
                f,
                "span: {:.3} s (log time {s} ns to {e} ns)",
                e.saturating_sub(s) as f64 * 1e-9
            )?,
            _ => writeln!(f, "span: no messages")?,
        }
        writeln!(f, "file: {} bytes", self.file_bytes)?;
        for (name, map) in &self.metadata {
            writeln!(f, "metadata {name}:")?;
            for (key, value) in map {
                writeln!(f, "  {key} = {value}")?;
            }
        }
        if self.truncated {
            writeln!(f, "truncated: readable up to the last complete chunk")?;
        }
        Ok(())
    }
}
