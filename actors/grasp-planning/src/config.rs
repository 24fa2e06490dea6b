//! The grasp-planning actor's configuration (JSON from `--config`), validated once at start.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::{FeasibilityConfig, PairConfig, PlanError};

/// The actor's configuration; `Default` holds the SPEC defaults.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The folder holding `<object>.pairs.json` (relative paths are taken from the working
    /// directory; the reproduction fixtures live in the repository's `fixtures/`).
    pub fixtures_dir: PathBuf,
    /// How long to wait at start for perception's scene and edge-cloud services, s; if they do
    /// not come, the actor serves anyway (fixture requests need no perception) and picks them
    /// up when perception starts.
    pub connect_timeout_s: f64,
    /// How long a live request waits for perception's edge cloud of its trial, s; keep it
    /// below the learner's reply timeout so the learner gets the reason, not a timeout.
    pub reply_timeout_s: f64,
    /// Algorithm 1 and the feasibility filter of live requests.
    pub live: LiveConfig,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            fixtures_dir: PathBuf::from("fixtures"),
            connect_timeout_s: 20.0,
            reply_timeout_s: 5.0,
            live: LiveConfig::default(),
        }
    }
}

/// How a live request plans on perception's edge cloud (SPEC §2).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct LiveConfig {
    /// Algorithm 1's tolerances.
    pub pairs: PairConfig,
    /// The feasibility filter's parameters.
    pub feasibility: FeasibilityConfig,
    /// \[I\] An object is on the table when its lowest point is at most this high, table frame,
    /// m (the learner's success test uses the same 0.02 m); the first such object is planned on.
    pub on_table_max_m: f64,
}

impl Default for LiveConfig {
    fn default() -> Self {
        Self {
            pairs: PairConfig::default(),
            feasibility: FeasibilityConfig::default(),
            on_table_max_m: 0.02,
        }
    }
}

impl Config {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), PlanError> {
        crate::error::positive("connect_timeout_s", self.connect_timeout_s)?;
        crate::error::positive("reply_timeout_s", self.reply_timeout_s)?;
        self.live.pairs.validate()?;
        self.live.feasibility.validate()?;
        if !self.live.on_table_max_m.is_finite() {
            return Err(PlanError::BadParameter {
                name: "live.on_table_max_m",
                value: self.live.on_table_max_m,
                why: "must be finite",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_parse_from_an_empty_object_and_unknown_fields_are_refused() {
        let cfg: Config = serde_json::from_str("{}").unwrap();
        assert_eq!(cfg, Config::default());
        assert_eq!(cfg.fixtures_dir, PathBuf::from("fixtures"));
        cfg.validate().unwrap();
        let cfg: Config = serde_json::from_str(
            r#"{"fixtures_dir": "/tmp/fx", "live": {"on_table_max_m": 0.03}}"#,
        )
        .unwrap();
        assert_eq!(cfg.fixtures_dir, PathBuf::from("/tmp/fx"));
        assert_eq!(cfg.live.on_table_max_m, 0.03);
        assert!(serde_json::from_str::<Config>(r#"{"fixture_dir": "x"}"#).is_err());
    }

    #[test]
    fn bad_values_are_named() {
        let cfg = Config {
            reply_timeout_s: 0.0,
            ..Config::default()
        };
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("reply_timeout_s"), "{e}");
        let mut cfg = Config::default();
        cfg.live.pairs.delta_z_m = -1.0;
        assert!(
            cfg.validate()
                .unwrap_err()
                .to_string()
                .contains("delta_z_m")
        );
    }
}
