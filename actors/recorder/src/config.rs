//! The recorder's configuration: where it writes, and what it keeps.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use temper_recording::Compression;

use crate::topics;

/// The recorder's configuration (JSON from `--config`; the experiment's `[record]`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RecorderConfig {
    /// The rig's recordings folder (`<out>/recordings/<rig>`); one `<run>.mcap` per run.
    pub dir: PathBuf,
    /// Which services to keep: paths below the rig (`perception/scene`), or a prefix and `*`
    /// (`camera/*`); empty keeps all.
    pub topics: Vec<String>,
    /// Which runs to keep, by run id; empty keeps all.
    pub runs: Vec<String>,
    /// Which trials (episodes) of a run to keep, 1-based and inclusive; none keeps all.
    pub trials: Option<[u32; 2]>,
    /// Chunk compression.
    pub compression: Compression,
    /// Chunk size before compression, bytes.
    pub chunk_bytes: u64,
    /// The configuration of each of the rig's actors (by kind name, `--config` JSON), kept in
    /// every recording so a replay starts the actor as it ran.
    pub actors: std::collections::BTreeMap<String, String>,
    /// The CPUs the rig's actors run on (`[[rigs]] cpus`): the recorder runs on the others,
    /// if this host has any, so it never takes a core from the loop; empty: any CPU.
    pub rig_cpus: Vec<usize>,
}

impl Default for RecorderConfig {
    fn default() -> Self {
        Self {
            dir: PathBuf::from("recordings"),
            topics: Vec::new(),
            runs: Vec::new(),
            trials: None,
            compression: Compression::default(),
            chunk_bytes: 1 << 20,
            actors: Default::default(),
            rig_cpus: Vec::new(),
        }
    }
}

/// A recorder setting that cannot be used.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ConfigError {
    /// A topic pattern that matches no service of a rig.
    #[error("record topic `{pattern}` matches no service of a rig; they are: {known}")]
    UnknownTopic {
        /// The pattern.
        pattern: String,
        /// Every recordable path, comma-separated.
        known: String,
    },
    /// A trial range that is empty or starts at 0.
    #[error("record trials [{0}, {1}]: the first trial is 1 and the range must not be empty")]
    Trials(u32, u32),
    /// A chunk size of zero.
    #[error("record chunk_bytes must be more than 0")]
    Chunk,
}

/// Whether `path` matches `pattern` (`*` alone, a prefix ending in `*`, or the path itself).
pub fn matches(pattern: &str, path: &str) -> bool {
    match pattern.strip_suffix('*') {
        Some(prefix) => path.starts_with(prefix),
        None => pattern == path,
    }
}

impl RecorderConfig {
    /// Checks every pattern and the trial range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for p in &self.topics {
            if !topics::PATHS.iter().any(|t| matches(p, t)) {
                return Err(ConfigError::UnknownTopic {
                    pattern: p.clone(),
                    known: topics::PATHS.join(", "),
                });
            }
        }
        if let Some([a, b]) = self.trials
            && (a == 0 || b < a)
        {
            return Err(ConfigError::Trials(a, b));
        }
        if self.chunk_bytes == 0 {
            return Err(ConfigError::Chunk);
        }
        Ok(())
    }

    /// Whether the service at `path` is kept.
    pub fn keeps_topic(&self, path: &str) -> bool {
        self.topics.is_empty() || self.topics.iter().any(|p| matches(p, path))
    }

    /// Whether run `run_id` is kept.
    pub fn keeps_run(&self, run_id: &str) -> bool {
        self.runs.is_empty() || self.runs.iter().any(|r| r == run_id)
    }

    /// Whether trial `n` (1-based) is kept.
    pub fn keeps_trial(&self, n: u32) -> bool {
        self.trials.is_none_or(|[a, b]| (a..=b).contains(&n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_match_paths_and_an_unknown_one_is_refused_naming_the_known() {
        assert!(matches("camera/*", "camera/depth"));
        assert!(matches("*", "arm/goal"));
        assert!(!matches("camera/*", "perception/scene"));
        assert!(matches("perception/scene", "perception/scene"));
        let cfg = RecorderConfig {
            topics: vec!["camera/*".into(), "cmaera/depth".into()],
            ..RecorderConfig::default()
        };
        let e = cfg.validate().unwrap_err().to_string();
        assert!(
            e.contains("`cmaera/depth`") && e.contains("camera/depth"),
            "{e}"
        );
        let cfg = RecorderConfig {
            topics: vec!["camera/*".into()],
            trials: Some([2, 4]),
            ..RecorderConfig::default()
        };
        cfg.validate().unwrap();
        assert!(cfg.keeps_topic("camera/coin") && !cfg.keeps_topic("arm/goal"));
        assert!(!cfg.keeps_trial(1) && cfg.keeps_trial(2) && cfg.keeps_trial(4));
        assert!(!cfg.keeps_trial(5));
        let bad = RecorderConfig {
            trials: Some([0, 3]),
            ..RecorderConfig::default()
        };
        assert_eq!(bad.validate(), Err(ConfigError::Trials(0, 3)));
    }

    #[test]
    fn a_wrong_field_is_refused_by_name() {
        let e = serde_json::from_str::<RecorderConfig>(r#"{"topic":["camera/*"]}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `topic`"), "{e}");
    }
}
