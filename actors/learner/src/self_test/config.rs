//! The self-test process's configuration (JSON on `--config`, `"kind": "self-test"`): which
//! kind of rig to check, on which object, and how long to wait for it.

use std::time::Duration;

use serde::{Deserialize, Serialize};
use temper_protocol::Seconds;
use temper_protocol::s0_world::ObjectKind;

use crate::graspability::PairSourceSetting;
use crate::link::Timing;

/// Which rig the self-test checks, and how long it waits for it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SelfTestConfig {
    /// The rig's experiment kind: `"graspability"` (S0) or `"coin"` (S1).
    pub rig: RigProblem,
    /// How long to wait for the rig's actors at start, s: 20.
    pub connect_timeout_s: Seconds,
    /// How long to wait for each reply, s: 10.
    pub reply_timeout_s: Seconds,
    /// Where an S0 rig's grasp planning takes its pairs from (the experiment's source).
    pub pair_source: PairSourceSetting,
    /// The object an S0 rig's checks plan and reach for: a real rig's own (the one on its
    /// table), else the cube.
    pub object: ObjectKind,
}

impl Default for SelfTestConfig {
    fn default() -> Self {
        Self {
            rig: RigProblem::Graspability,
            connect_timeout_s: Seconds::lit(20.0),
            reply_timeout_s: Seconds::lit(10.0),
            pair_source: PairSourceSetting::Fixture,
            object: ObjectKind::Cube,
        }
    }
}

impl SelfTestConfig {
    /// How long to wait for the rig (no spin: a self-test is not timed).
    pub fn timing(&self) -> Timing {
        Timing {
            connect: self.connect_timeout_s.duration(),
            reply: self.reply_timeout_s.duration(),
            spin: Duration::ZERO,
        }
    }
}

/// The kinds of rig.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RigProblem {
    /// An S0 rig: arm, gripper, depth camera, perception, grasp planning.
    Graspability,
    /// An S1 rig: gripper, arm, coin camera.
    Coin,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_fills_defaults_and_refuses_unknown_fields() {
        let c: SelfTestConfig =
            serde_json::from_str(r#"{"rig":"coin","reply_timeout_s":2.5}"#).unwrap();
        assert_eq!(c.rig, RigProblem::Coin);
        assert_eq!(
            c.timing(),
            Timing {
                connect: Duration::from_secs(20),
                reply: Duration::from_millis(2500),
                spin: Duration::ZERO,
            }
        );
        assert_eq!(c.object, ObjectKind::Cube);
        let e = serde_json::from_str::<SelfTestConfig>(r#"{"rigg":"coin"}"#).unwrap_err();
        assert!(e.to_string().contains("unknown field `rigg`"), "{e}");
    }

    #[test]
    fn a_bad_number_of_seconds_is_refused_at_parse_naming_the_bound() {
        for (json, bound) in [
            (
                r#"{"connect_timeout_s":1e20}"#,
                "beyond the bound of 1000000 s",
            ),
            (r#"{"reply_timeout_s":0}"#, "must be more than 0 s"),
        ] {
            let e = serde_json::from_str::<SelfTestConfig>(json)
                .unwrap_err()
                .to_string();
            assert!(e.contains(bound), "{json}: {e}");
        }
    }
}
