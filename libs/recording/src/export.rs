//! [`export_csv`]: one JSON channel's numbers as a CSV table, one row per message, for
//! plotting outside Foxglove.
//!
//! Leaves are walked in document order with a serde visitor (not through `serde_json::Value`,
//! whose key order depends on a cargo feature another crate may turn on), so the columns come
//! out in the order the writer serialised its fields.

use std::collections::{BTreeSet, HashMap};
use std::fmt;
use std::io::Write;

use serde::de::{DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};

use crate::channel::JSON_ENCODING;
use crate::error::RecordingError;
use crate::reader::Recording;

/// Writes the numeric fields of JSON channel `topic` as CSV to `out`: a `log_time_ns` column, then one column per numeric leaf (nested keys joined with '.', array items by index, e.g. `position.0`), booleans as 0/1; columns from the first message, a later message missing a column gets an empty cell. Error naming the topic if it does not exist (listing the topics that do), or if it is not a JSON channel (say which channels are).
///
/// Strings and nulls are not columns; a leaf a later message adds is dropped. Returns the
/// number of rows written.
pub fn export_csv(
    recording: &Recording,
    topic: &str,
    out: impl Write,
) -> Result<u64, RecordingError> {
    let mut messages = recording
        .messages
        .iter()
        .filter(|m| m.topic == topic)
        .peekable();
    let Some(first) = messages.peek() else {
        let known: BTreeSet<&str> = recording
            .messages
            .iter()
            .map(|m| m.topic.as_str())
            .collect();
        return Err(RecordingError::UnknownTopic {
            topic: topic.to_owned(),
            known: list(known),
        });
    };
    if first.message_encoding != JSON_ENCODING {
        let json_topics: BTreeSet<&str> = recording
            .messages
            .iter()
            .filter(|m| m.message_encoding == JSON_ENCODING)
            .map(|m| m.topic.as_str())
            .collect();
        return Err(RecordingError::NotJson {
            topic: topic.to_owned(),
            encoding: first.message_encoding.clone(),
            json_topics: list(json_topics),
        });
    }

    let csv_error = |source| RecordingError::Csv {
        topic: topic.to_owned(),
        source,
    };
    let mut csv = csv::Writer::from_writer(out);
    let mut columns: Vec<String> = Vec::new();
    let mut rows = 0u64;
    for (index, message) in messages.enumerate() {
        let leaves = numeric_leaves(&message.data).map_err(|problem| RecordingError::Decode {
            what: format!(
                "message {index} (sequence {}) of topic `{topic}`",
                message.sequence
            ),
            problem,
        })?;
        if index == 0 {
            for (path, _) in &leaves {
                if !columns.contains(path) {
                    columns.push(path.clone());
                }
            }
            let header = std::iter::once("log_time_ns").chain(columns.iter().map(String::as_str));
            csv.write_record(header).map_err(csv_error)?;
        }
        // The last value of a repeated key wins, as in most JSON readers.
        let values: HashMap<&str, &str> = leaves
            .iter()
            .map(|(path, value)| (path.as_str(), value.as_str()))
            .collect();
        let time = message.log_time_ns.to_string();
        let cells = columns
            .iter()
            .map(|column| values.get(column.as_str()).copied().unwrap_or(""));
        csv.write_record(std::iter::once(time.as_str()).chain(cells))
            .map_err(csv_error)?;
        rows += 1;
    }
    csv.flush().map_err(|e| csv_error(e.into()))?;
    Ok(rows)
}

fn list(topics: BTreeSet<&str>) -> String {
    if topics.is_empty() {
        "(none)".to_owned()
    } else {
        topics.into_iter().collect::<Vec<_>>().join(", ")
    }
}

/// The numeric (and boolean, as 0/1) leaves of a JSON document, as (path, text), in document order.
fn numeric_leaves(json: &[u8]) -> Result<Vec<(String, String)>, String> {
    let mut leaves = Vec::new();
    let mut path = String::new();
    let mut de = serde_json::Deserializer::from_slice(json);
    Leaf {
        path: &mut path,
        leaves: &mut leaves,
    }
    .deserialize(&mut de)
    .and_then(|()| de.end())
    .map_err(|e| e.to_string())?;
    Ok(leaves)
}

/// Visits one JSON value at `path`, pushing its numeric leaves.
struct Leaf<'a> {
    path: &'a mut String,
    leaves: &'a mut Vec<(String, String)>,
}

impl Leaf<'_> {
    fn push(self, text: String) {
        let name = if self.path.is_empty() {
            "value".to_owned()
        } else {
            self.path.clone()
        };
        self.leaves.push((name, text));
    }

    /// The path with `.part` appended (or `part` at the top), and the length to cut back to.
    fn descend(path: &mut String, part: &str) -> usize {
        let len = path.len();
        if len > 0 {
            path.push('.');
        }
        path.push_str(part);
        len
    }
}

impl<'de> DeserializeSeed<'de> for Leaf<'_> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Leaf<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, v: bool) -> Result<(), E> {
        self.push(if v { "1" } else { "0" }.to_owned());
        Ok(())
    }

    fn visit_i64<E>(self, v: i64) -> Result<(), E> {
        self.push(v.to_string());
        Ok(())
    }

    fn visit_u64<E>(self, v: u64) -> Result<(), E> {
        self.push(v.to_string());
        Ok(())
    }

    fn visit_f64<E>(self, v: f64) -> Result<(), E> {
        // serde_json's own shortest round-trip text (JSON numbers are always finite).
        let text = serde_json::Number::from_f64(v).map_or_else(|| v.to_string(), |n| n.to_string());
        self.push(text);
        Ok(())
    }

    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }

    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }

    fn visit_none<E>(self) -> Result<(), E> {
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let mut index = 0usize;
        loop {
            let len = Leaf::descend(self.path, &index.to_string());
            let more = seq.next_element_seed(Leaf {
                path: &mut *self.path,
                leaves: &mut *self.leaves,
            })?;
            self.path.truncate(len);
            if more.is_none() {
                return Ok(());
            }
            index += 1;
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        while let Some(key) = map.next_key::<String>()? {
            let len = Leaf::descend(self.path, &key);
            map.next_value_seed(Leaf {
                path: &mut *self.path,
                leaves: &mut *self.leaves,
            })?;
            self.path.truncate(len);
        }
        Ok(())
    }
}
