//! The grasp-planning actor's configuration (JSON from `--config`), validated once at start.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use temper_protocol::Seconds;

use crate::{FeasibilityConfig, PairConfig, PlanError};

/// The actor's configuration; `Default` holds the defaults of science §2.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The folder holding `<object>.pairs.json` (relative paths are taken from the working
    /// directory; the reproduction fixtures live in the repository's `fixtures/`).
    pub fixtures_dir: PathBuf,
    /// How long to wait at start for perception's scene and edge-cloud services, s; if they do
    /// not come, the actor serves anyway (fixture requests need no perception) and picks them
    /// up when perception starts.
    pub connect_timeout_s: Seconds,
    /// How long a live request waits for perception's edge cloud of its trial, s; keep it
    /// below the learner's reply timeout so the learner gets the reason, not a timeout.
    pub reply_timeout_s: Seconds,
    /// Algorithm 1 and the feasibility filter of live requests.
    pub live: LiveConfig,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            fixtures_dir: PathBuf::from("fixtures"),
            connect_timeout_s: Seconds::lit(20.0),
            reply_timeout_s: Seconds::lit(5.0),
            live: LiveConfig::default(),
        }
    }
}

/// How a live request plans on perception's edge cloud (science §2.7).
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
    /// Checks every field's range (the timeouts are [`Seconds`], bounded when they are read).
    pub fn validate(&self) -> Result<(), PlanError> {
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
        let mut cfg = Config::default();
        cfg.live.pairs.delta_z_m = -1.0;
        assert!(
            cfg.validate()
                .unwrap_err()
                .to_string()
                .contains("delta_z_m")
        );
    }

    #[test]
    fn seconds_out_of_range_are_refused_at_parse_naming_the_bound() {
        assert_eq!(
            temper_protocol::seconds::out_of_bounds_accepted::<Config>(&[
                "connect_timeout_s",
                "reply_timeout_s"
            ]),
            Vec::<String>::new()
        );
        let cfg: Config = serde_json::from_str(r#"{"reply_timeout_s":2.5}"#).unwrap();
        assert_eq!(cfg.reply_timeout_s.get(), 2.5);
        assert_eq!(cfg.connect_timeout_s, Config::default().connect_timeout_s);
    }

    #[test]
    fn the_actor_refuses_a_bad_seconds_field_before_it_starts() {
        let mut args = temper_runtime::ActorArgs::new("temper-unused-domain", "rig0");
        args.config = Some(r#"{"connect_timeout_s":1e20}"#.into());
        let e = format!("{:#}", crate::run(&args).unwrap_err());
        assert!(
            e.contains("`connect_timeout_s`") && e.contains("beyond the bound of 1000000 s"),
            "{e}"
        );
    }
}
