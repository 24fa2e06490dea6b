//! The learner process's `--config`: one JSON object tagged by `"kind"`, the coin learner's
//! fields ([`crate::coin::config`]), the graspability learner's
//! ([`crate::graspability::config`]) or the self-test's ([`crate::self_test::config`]) next to
//! it.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::coin::CoinLearnerConfig;
use crate::graspability::GraspabilityConfig;
use crate::self_test::SelfTestConfig;

/// Longest run id accepted: every episode or trial report carries it within the 1024-byte
/// report limit.
pub const MAX_RUN_ID_LEN: usize = 256;

/// What one learner process runs (JSON `{"kind": "coin", …}` or `{"kind": "graspability", …}`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum LearnerConfig {
    /// An S1 coin learning run (science §4).
    Coin(CoinLearnerConfig),
    /// An S0 graspability learning run (science §3).
    Graspability(GraspabilityConfig),
    /// A rig's self-test ([`crate::self_test`]), run before the rig's next lease.
    SelfTest(SelfTestConfig),
}

/// The kinds `"kind"` may name.
#[derive(Deserialize)]
#[serde(rename_all = "kebab-case")]
enum Kind {
    Coin,
    Graspability,
    SelfTest,
}

const KINDS: &str = r#""kind": "coin", "graspability" or "self-test""#;

/// A `--config` that is not a learner configuration; the message names what is wrong, and
/// where.
#[derive(Debug, thiserror::Error)]
pub enum LearnerConfigError {
    /// Not JSON.
    #[error("invalid learner --config: {0}")]
    Json(serde_json::Error),
    /// No `"kind"` field.
    #[error(
        "invalid learner --config: missing field `kind`: the configuration must say what to \
         learn, {KINDS}"
    )]
    MissingKind,
    /// `"kind"` is not a string.
    #[error("invalid learner --config: field `kind` = {0} must be a string: {KINDS}")]
    KindNotAString(Value),
    /// `"kind"` names no kind of learner.
    #[error("invalid learner --config: field `kind`: {0}")]
    UnknownKind(serde_json::Error),
    /// A field of the kind's configuration is unknown, missing or out of range.
    #[error("invalid learner --config: {}{problem}", field_prefix(path))]
    Field {
        /// The field's path (`lease.seconds`), `.` for the object itself (an unknown field).
        path: String,
        /// What is wrong with it (in this message, so no `source` as well).
        problem: serde_json::Error,
    },
}

fn field_prefix(path: &str) -> String {
    if path == "." {
        String::new()
    } else {
        format!("{path}: ")
    }
}

/// The configuration of one kind, from the object without its `"kind"`; an error names the
/// field's path.
fn fields<C: DeserializeOwned>(value: Value) -> Result<C, LearnerConfigError> {
    serde_path_to_error::deserialize(value).map_err(|e| LearnerConfigError::Field {
        path: e.path().to_string(),
        problem: e.into_inner(),
    })
}

impl LearnerConfig {
    /// Parses `--config`; `None` (no `--config` at all, as when started by hand) is a coin run
    /// with the defaults. A JSON object without `"kind"` is refused naming the field, and a
    /// bad field of its kind by its path (`lease.seconds: …`).
    pub fn parse(json: Option<&str>) -> Result<Self, LearnerConfigError> {
        let Some(json) = json else {
            return Ok(Self::Coin(CoinLearnerConfig::default()));
        };
        let mut value: Value = serde_json::from_str(json).map_err(LearnerConfigError::Json)?;
        let kind = match value.get("kind") {
            Some(Value::String(kind)) => kind.clone(),
            Some(other) => return Err(LearnerConfigError::KindNotAString(other.clone())),
            None => return Err(LearnerConfigError::MissingKind),
        };
        let kind: Kind =
            serde_json::from_value(Value::String(kind)).map_err(LearnerConfigError::UnknownKind)?;
        if let Some(object) = value.as_object_mut() {
            object.remove("kind");
        }
        Ok(match kind {
            Kind::Coin => Self::Coin(fields(value)?),
            Kind::Graspability => Self::Graspability(fields(value)?),
            Kind::SelfTest => Self::SelfTest(fields(value)?),
        })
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
            LearnerConfig::parse(None).unwrap(),
            LearnerConfig::Coin(CoinLearnerConfig::default())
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
            LearnerConfig::SelfTest(SelfTestConfig::default()),
        ] {
            let json = serde_json::to_string(&c).unwrap();
            assert!(json.starts_with(r#"{"kind":""#), "{json}");
            assert_eq!(LearnerConfig::parse(Some(&json)).unwrap(), c);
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
            (
                r#"{"kind":"coin","connect_timeout_s":1e20}"#,
                "connect_timeout_s: 100000000000000000000 s is beyond the bound of 1000000 s",
            ),
            (
                r#"{"kind":"graspability","lease":{"seconds":-1}}"#,
                "lease.seconds: -1 s must be at least 0 s",
            ),
            (
                r#"{"kind":"self-test","reply_timeout_s":0}"#,
                "reply_timeout_s: 0 s must be more than 0 s",
            ),
            (
                r#"{"kind":"graspability","learner":{"alpah":0.1}}"#,
                "learner.alpah: unknown field `alpah`",
            ),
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
