//! The graspability learner process's configuration: one S0 run (object, pair source, the pure
//! learner's [`S0LearnerConfig`]) plus how the process reads its rig and waits for it.

use std::time::Duration;

use serde::{Deserialize, Serialize};
use temper_graspability::{S0ConfigError, S0LearnerConfig};
use temper_protocol::Seconds;
use temper_protocol::s0_trial::PairSource;
use temper_protocol::s0_world::ObjectKind;
use temper_protocol::seed::{self, Stream};

use crate::config::MAX_RUN_ID_LEN;
use crate::lease_terms::LeaseTerms;
use crate::link::Timing;

/// Where the run's grasp pairs come from (JSON `"fixture"` or `"live"`).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PairSourceSetting {
    /// The object's stored reproduction fixture (84 / 116 / 92 pairs, science §2.7).
    #[default]
    Fixture,
    /// Algorithm 1 and the feasibility filter on what perception sees at the run's start.
    Live,
}

impl PairSourceSetting {
    /// The protocol's pair source.
    pub fn wire(self) -> PairSource {
        match self {
            Self::Fixture => PairSource::Fixture,
            Self::Live => PairSource::Live,
        }
    }
}

/// Configuration of one S0 graspability learning run (JSON on `--config`, `"kind":
/// "graspability"`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GraspabilityConfig {
    /// The learning run's content-addressed id (set by the orchestrator).
    pub run_id: String,
    /// The object the rig presents (`"cube"`, `"pin"`, `"ball"`).
    pub object: ObjectKind,
    /// Where the grasp pairs come from (default the fixture).
    pub pair_source: PairSourceSetting,
    /// The learner: method, seed, science §3's values.
    pub learner: S0LearnerConfig,
    /// \[I\] An object whose lowest seen point (table frame) is at most this high stands on the
    /// table, m: 0.04, half the arm's 8 cm lift. Above it, it was lifted. (Perception counts
    /// the bottom centimetre as table, and a sphere's or a pin's lowest seen point lies higher
    /// still: up to 2.3 and 3.0 cm at 160×120, so 2 cm would take them for lifted.)
    pub on_table_max_m: f64,
    /// A safety cap: a run that reaches this many trials without a verdict is an error: 5000.
    pub max_trials: u32,
    /// How long to wait for the rig's actors and the orchestrator at start, s: 20.
    pub connect_timeout_s: Seconds,
    /// How long to wait for each reply of the rig, s: 10.
    pub reply_timeout_s: Seconds,
    /// How long a reply wait spins before it blocks, µs: 0 (block at once, no busy core).
    pub spin_us: u64,
    /// The lease this process runs under, and the run's checkpoint.
    pub lease: LeaseTerms,
}

impl Default for GraspabilityConfig {
    fn default() -> Self {
        Self {
            run_id: "graspability".into(),
            object: ObjectKind::Cube,
            pair_source: PairSourceSetting::Fixture,
            learner: S0LearnerConfig::default(),
            on_table_max_m: 0.04,
            max_trials: 5000,
            connect_timeout_s: Seconds::lit(20.0),
            reply_timeout_s: Seconds::lit(10.0),
            spin_us: 0,
            lease: LeaseTerms::default(),
        }
    }
}

fn invalid(what: String) -> S0ConfigError {
    S0ConfigError(what)
}

impl GraspabilityConfig {
    /// Checks every value once, at load; the message names the field that is wrong (the
    /// learner's own fields as `learner.<field>`). Durations are checked when the JSON is read:
    /// they are [`Seconds`].
    pub fn validate(&self) -> Result<(), S0ConfigError> {
        if self.run_id.is_empty() || self.run_id.len() > MAX_RUN_ID_LEN {
            return Err(invalid(format!(
                "run_id must be 1-{MAX_RUN_ID_LEN} bytes, got {}",
                self.run_id.len()
            )));
        }
        self.learner
            .validate()
            .map_err(|e| invalid(format!("learner.{}", e.0)))?;
        if !(self.on_table_max_m.is_finite() && self.on_table_max_m > 0.0) {
            return Err(invalid(format!(
                "on_table_max_m = {} must be a positive, finite height in m",
                self.on_table_max_m
            )));
        }
        if self.max_trials == 0 {
            return Err(invalid("max_trials must be at least 1".into()));
        }
        Ok(())
    }

    /// How long to wait for the rig.
    pub fn timing(&self) -> Timing {
        Timing {
            connect: self.connect_timeout_s.duration(),
            reply: self.reply_timeout_s.duration(),
            spin: Duration::from_micros(self.spin_us),
        }
    }

    /// The seed (and trace id) of the scene presented for live grasp planning, before the first
    /// trial: `seed::derive(run_seed, Stream::Order, 1)`, an "other per-object draw" (index 0
    /// is the pair order's).
    pub fn planning_seed(&self) -> u64 {
        seed::derive(self.learner.run_seed, Stream::Order, 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use temper_graspability::Method;

    #[test]
    fn defaults() {
        let c = GraspabilityConfig::default();
        assert_eq!(c.object, ObjectKind::Cube);
        assert_eq!(c.pair_source, PairSourceSetting::Fixture);
        assert_eq!(c.learner, S0LearnerConfig::default());
        assert_eq!((c.on_table_max_m, c.max_trials), (0.04, 5000));
        assert_eq!(
            c.timing(),
            Timing {
                connect: Duration::from_secs(20),
                reply: Duration::from_secs(10),
                spin: Duration::ZERO,
            }
        );
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(PairSourceSetting::Live.wire(), PairSource::Live);
        assert_eq!(PairSourceSetting::Fixture.wire(), PairSource::Fixture);
    }

    #[test]
    fn json_fills_defaults_and_refuses_unknown_fields() {
        let c: GraspabilityConfig = serde_json::from_str(
            r#"{"run_id":"g1","object":"pin","pair_source":"live",
                "learner":{"run_seed":7,"method":{"name":"M4","gamma":100}},"max_trials":50}"#,
        )
        .unwrap();
        assert_eq!(c.run_id, "g1");
        assert_eq!(c.object, ObjectKind::Pin);
        assert_eq!(c.pair_source, PairSourceSetting::Live);
        assert_eq!(c.learner.method, Method::M4 { gamma: 100.0 });
        assert_eq!(c.learner.run_seed, 7);
        assert_eq!(c.max_trials, 50);
        assert_eq!(c.on_table_max_m, 0.04);
        for bad in [
            r#"{"objekt":"pin"}"#,
            r#"{"object":"mug"}"#,
            r#"{"pair_source":"file"}"#,
            r#"{"learner":{"alpah":0.1}}"#,
        ] {
            let err = serde_json::from_str::<GraspabilityConfig>(bad).unwrap_err();
            let text = err.to_string();
            assert!(
                text.contains("unknown field") || text.contains("unknown variant"),
                "{bad}: {text}"
            );
        }
    }

    #[test]
    fn out_of_range_values_name_their_field() {
        let d = GraspabilityConfig::default;
        let mut bad_learner = d();
        bad_learner.learner.alpha = 2.0;
        let cases = [
            (
                GraspabilityConfig {
                    run_id: String::new(),
                    ..d()
                },
                "run_id",
            ),
            (bad_learner, "learner.alpha"),
            (
                GraspabilityConfig {
                    on_table_max_m: f64::NAN,
                    ..d()
                },
                "on_table_max_m",
            ),
            (
                GraspabilityConfig {
                    on_table_max_m: 0.0,
                    ..d()
                },
                "on_table_max_m",
            ),
            (
                GraspabilityConfig {
                    max_trials: 0,
                    ..d()
                },
                "max_trials",
            ),
        ];
        for (c, name) in cases {
            let e = c.validate().unwrap_err();
            assert!(e.to_string().contains(name), "{name}: {e}");
        }
    }

    #[test]
    fn a_bad_number_of_seconds_is_refused_at_parse_naming_the_bound() {
        for (json, bound) in [
            (
                r#"{"connect_timeout_s":1e20}"#,
                "beyond the bound of 1000000 s",
            ),
            (r#"{"reply_timeout_s":-1}"#, "must be more than 0 s"),
            (
                r#"{"lease":{"seconds":1e7}}"#,
                "beyond the bound of 1000000 s",
            ),
        ] {
            let e = serde_json::from_str::<GraspabilityConfig>(json)
                .unwrap_err()
                .to_string();
            assert!(e.contains(bound), "{json}: {e}");
        }
    }

    #[test]
    fn the_planning_seed_is_an_order_stream_draw_apart_from_the_pair_order() {
        let mut c = GraspabilityConfig::default();
        c.learner.run_seed = 77;
        assert_eq!(c.planning_seed(), seed::derive(77, Stream::Order, 1));
        assert_ne!(c.planning_seed(), c.learner.order_seed());
        assert_ne!(c.planning_seed(), c.learner.trial_seed(0));
    }
}
