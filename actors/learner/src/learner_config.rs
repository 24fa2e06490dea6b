//! The learner process's `--config`: one JSON object tagged by `"kind"`, the coin learner's
//! fields or the graspability learner's next to it.

use serde::{Deserialize, Serialize};

use crate::config::CoinLearnerConfig;
use crate::s0_config::GraspabilityConfig;
use crate::self_test::SelfTestConfig;

/// What one learner process runs (JSON `{"kind": "coin", …}` or `{"kind": "graspability", …}`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum LearnerConfig {
    /// An S1 coin learning run (SPEC §4).
    Coin(CoinLearnerConfig),
    /// An S0 graspability learning run (SPEC §3).
    Graspability(GraspabilityConfig),
    /// A rig's self-test ([`crate::self_test`]), run before the rig's next lease.
    SelfTest(SelfTestConfig),
}

/// A `--config` that is not a learner configuration; the message names what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid learner --config: {0}")]
pub struct LearnerConfigError(pub String);

const KINDS: &str = r#""kind": "coin", "graspability" or "self-test""#;

impl LearnerConfig {
    /// Parses `--config`; `None` (no `--config` at all, as when started by hand) is a coin run
    /// with the defaults. A JSON object without `"kind"` is refused naming the field.
    pub fn parse(json: Option<&str>) -> Result<Self, LearnerConfigError> {
        let Some(json) = json else {
            return Ok(Self::Coin(CoinLearnerConfig::default()));
        };
        // Looked at first so the error says what to add rather than serde's bare "missing field".
        let value: serde_json::Value =
            serde_json::from_str(json).map_err(|e| LearnerConfigError(e.to_string()))?;
        match value.get("kind") {
            Some(serde_json::Value::String(_)) => {}
            Some(other) => {
                return Err(LearnerConfigError(format!(
                    "field `kind` = {other} must be a string: {KINDS}"
                )));
            }
            None => {
                return Err(LearnerConfigError(format!(
                    "missing field `kind`: the configuration must say what to learn, {KINDS}"
                )));
            }
        }
        // Parsed from the text (not the value) so errors keep their line and column.
        serde_json::from_str(json).map_err(|e| LearnerConfigError(e.to_string()))
    }

    /// The run id.
    pub fn run_id(&self) -> &str {
        match self {
            Self::Coin(c) => &c.run_id,
            Self::Graspability(c) => &c.run_id,
            Self::SelfTest(_) => "self-test",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use temper_protocol::s0_world::ObjectKind;

    #[test]
    fn no_config_is_a_default_coin_run() {
        assert_eq!(
            LearnerConfig::parse(None),
            Ok(LearnerConfig::Coin(CoinLearnerConfig::default()))
        );
    }

    #[test]
    fn the_kind_selects_the_run_and_the_rest_are_its_fields() {
        let c =
            LearnerConfig::parse(Some(r#"{"kind":"coin","run_id":"c1","epsilon":1.0}"#)).unwrap();
        let LearnerConfig::Coin(coin) = c else {
            panic!("{c:?}")
        };
        assert_eq!((coin.run_id.as_str(), coin.epsilon), ("c1", 1.0));
        assert_eq!(coin.episodes, 500);
        let g = LearnerConfig::parse(Some(
            r#"{"kind":"graspability","run_id":"g1","object":"ball","learner":{"run_seed":3}}"#,
        ))
        .unwrap();
        assert_eq!(g.run_id(), "g1");
        let LearnerConfig::Graspability(g) = g else {
            panic!("{g:?}")
        };
        assert_eq!(g.object, ObjectKind::Ball);
        assert_eq!(g.learner.run_seed, 3);
        assert_eq!(g.max_trials, 5000);
    }

    #[test]
    fn both_kinds_round_trip_with_their_tag() {
        for c in [
            LearnerConfig::Coin(CoinLearnerConfig::default()),
            LearnerConfig::Graspability(GraspabilityConfig::default()),
        ] {
            let json = serde_json::to_string(&c).unwrap();
            assert!(json.starts_with(r#"{"kind":""#), "{json}");
            assert_eq!(LearnerConfig::parse(Some(&json)), Ok(c));
        }
    }

    #[test]
    fn bad_configs_name_what_is_wrong() {
        let cases = [
            (r#"{"run_id":"c1","epsilon":1.0}"#, "missing field `kind`"),
            (r#"{"kind":7}"#, "field `kind` = 7 must be a string"),
            (r#"{"kind":"s1"}"#, "unknown variant `s1`"),
            (
                r#"{"kind":"coin","object":"pin"}"#,
                "unknown field `object`",
            ),
            (
                r#"{"kind":"graspability","epsilon":0.3}"#,
                "unknown field `epsilon`",
            ),
            ("[1, 2]", "missing field `kind`"),
            ("{", "EOF"),
        ];
        for (json, want) in cases {
            let e = LearnerConfig::parse(Some(json)).unwrap_err().to_string();
            assert!(e.contains(want), "{json}: {e}");
        }
    }

    #[test]
    fn a_seed_beyond_i64_and_an_exact_float_survive_the_tag() {
        let json = r#"{"kind":"graspability","learner":{"run_seed":18446744073709551615,
                       "alpha":0.30000000000000004}}"#;
        let LearnerConfig::Graspability(g) = LearnerConfig::parse(Some(json)).unwrap() else {
            panic!()
        };
        assert_eq!(g.learner.run_seed, u64::MAX);
        assert_eq!(g.learner.alpha, 0.1 + 0.2);
    }
}
