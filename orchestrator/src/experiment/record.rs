//! `[record]`: record every message between each rig's actors into MCAP
//! (`<out>/recordings/<rig>/<run>.mcap`; `temper run --record` is `[record]` with defaults).

use std::path::Path;

use serde::{Deserialize, Serialize};
use temper_recorder::RecorderConfig;
use temper_recording::Compression;

use super::Invalid;

/// The recordings folder of an experiment's output folder.
pub const RECORDINGS_DIR: &str = "recordings";

/// What to record (every field optional; an empty `[record]` records everything).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RecordSettings {
    /// Services to keep, below the rig: `"camera/*"`, `"perception/scene"`; none = all.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub topics: Vec<String>,
    /// Runs to keep, by run id (as in `trials.csv` and the journal); none = all.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub runs: Vec<String>,
    /// Trials (S1: episodes of a phase) to keep, `[first, last]`, 1-based; none = all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trials: Option<[u32; 2]>,
    /// Chunk compression: `zstd` (default), `lz4` or `none`.
    #[serde(default)]
    pub compression: Compression,
}

impl RecordSettings {
    /// The recorder configuration of `rig` with the experiment's output in `out`.
    pub fn recorder(&self, rig: &str, out: &Path) -> std::io::Result<RecorderConfig> {
        Ok(RecorderConfig {
            dir: std::path::absolute(out)?.join(RECORDINGS_DIR).join(rig),
            topics: self.topics.clone(),
            runs: self.runs.clone(),
            trials: self.trials,
            compression: self.compression,
            ..RecorderConfig::default()
        })
    }

    /// Checks the patterns and the trial range.
    pub fn validate(&self) -> Result<(), Invalid> {
        self.recorder("rig", Path::new("."))
            .map_err(|e| Invalid::section("record", e.to_string()))?
            .validate()
            .map_err(|e| Invalid::section("record", e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_pattern_or_range_is_refused_in_the_record_section() {
        let s: RecordSettings = toml::from_str(r#"topics = ["camera/*", "grasp/pair"]"#).unwrap();
        let e = s.validate().unwrap_err().to_string();
        assert!(
            e.starts_with("[record] record topic `grasp/pair` matches no service"),
            "{e}"
        );
        let s: RecordSettings = toml::from_str("trials = [3, 2]").unwrap();
        assert!(s.validate().unwrap_err().to_string().contains("[3, 2]"));
        let e = toml::from_str::<RecordSettings>("topic = []")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `topic`"), "{e}");
        let s: RecordSettings = toml::from_str(r#"compression = "lz4""#).unwrap();
        s.validate().unwrap();
        let c = s.recorder("rig0", Path::new("/tmp/out")).unwrap();
        assert_eq!(c.dir, Path::new("/tmp/out/recordings/rig0"));
        assert_eq!(c.compression, Compression::Lz4);
    }
}
