//! The experiment file: typed, validated once at load, every wrong field a clear error.
//!
//! One struct per section, each refusing fields it does not have (serde's
//! `deny_unknown_fields`), each duration a [`temper_protocol::Seconds`] that refuses a value out
//! of its bounds while the file is read. An error names the field's path (`timeouts.stop_s`,
//! `rigs[0]` and the rig's field), toml's line and column, and the bound. What the types cannot
//! say (ranges, consistency between sections) is checked once after the parse ([`Invalid`]).
//!
//! - `name`, `kind`, `seed`, `output` and the built-in experiments: here;
//! - `[graspability]` ([`graspability`]) and `[coin]` ([`coin`]): each paper's grid;
//! - `[[rigs]]` ([`rig`]): a sim rig, or a real one ([`real_rig`]);
//! - `[timeouts]` ([`timeouts`]), `[supervision]` ([`supervision`]), `[leases]` ([`leases`]);
//! - `[cluster]` ([`temper_cluster::settings`]) and each rig's `host` or `labels`: a lab of
//!   several hosts (see [`crate::cluster`]).

pub mod coin;
mod error;
pub mod graspability;
pub mod leases;
pub mod real_rig;
pub mod record;
pub mod rig;
pub mod supervision;
pub mod timeouts;
pub mod validate;

#[cfg(test)]
mod seconds_tests;
#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use coin::CoinSettings;
pub use error::{ExperimentError, Invalid};
pub use graspability::GraspabilitySettings;
pub use leases::LeaseSettings;
pub use real_rig::RealRig;
pub use rig::{ArmBusKind, RigFault, RigKind, RigSpec, ServoBusKind, SimRig};
pub use supervision::{Restart, Supervision};
pub use temper_simulator::coin::SmartCameraMode;
pub use timeouts::Timeouts;

/// The embedded default experiment (`temper run` with no file).
pub const DEFAULT_EXPERIMENT: &str = include_str!("../../experiments/default.toml");

/// The built-in experiments by name (`temper run <name>`, `temper default-experiment <name>`).
pub const BUILT_IN: [(&str, &str); 2] = [
    ("papers", DEFAULT_EXPERIMENT),
    (
        "impulsiveness-sweep",
        include_str!("../../experiments/impulsiveness-sweep.toml"),
    ),
];

/// One experiment file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Name, used for the default output folder.
    pub name: String,
    /// Which paper's problem: `graspability` (S0), `coin` (S1), or a list of both, run in
    /// that order.
    pub kind: Kinds,
    /// The experiment seed every random stream derives from.
    pub seed: u64,
    /// Output folder; default `results/<name>-<UTC time>`.
    #[serde(default)]
    pub output: Option<PathBuf>,
    /// The S0 graspability settings (defaults when absent).
    #[serde(default)]
    pub graspability: Option<GraspabilitySettings>,
    /// The S1 coin settings.
    #[serde(default)]
    pub coin: Option<CoinSettings>,
    /// The rig pool.
    pub rigs: Vec<RigSpec>,
    /// Timeouts of the deployment.
    #[serde(default)]
    pub timeouts: Timeouts,
    /// What happens when an actor process dies.
    #[serde(default)]
    pub supervision: Supervision,
    /// How rigs are leased to learners.
    #[serde(default)]
    pub leases: LeaseSettings,
    /// A lab of several hosts: where the orchestrator listens for `temper agent`s (absent:
    /// everything runs on this host, and no agent or zenoh session is involved).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cluster: Option<temper_cluster::ClusterSettings>,
    /// Record every message between each rig's actors (absent: nothing is recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub record: Option<record::RecordSettings>,
}

/// The experiment kinds.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ExperimentKind {
    /// S1: Q-learning of finger steps that pick a coin.
    Coin,
    /// S0: graspability with frustration and impulsiveness.
    Graspability,
}

/// One kind or a list of kinds.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(
    untagged,
    expecting = "`kind` to be \"graspability\", \"coin\" or a list of them"
)]
pub enum Kinds {
    /// `kind = "coin"`.
    One(ExperimentKind),
    /// `kind = ["graspability", "coin"]`.
    Many(Vec<ExperimentKind>),
}

impl Kinds {
    /// The kinds, in the order they run.
    pub fn list(&self) -> Vec<ExperimentKind> {
        match self {
            Self::One(k) => vec![*k],
            Self::Many(v) => v.clone(),
        }
    }
}

impl Experiment {
    /// Loads and validates an experiment file.
    pub fn load(path: &Path) -> Result<Self, ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(|source| ExperimentError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// The embedded default experiment.
    pub fn default_experiment() -> Self {
        Self::parse(DEFAULT_EXPERIMENT, "(embedded default)")
            .expect("the embedded default experiment is valid")
    }

    /// The built-in experiment called `name`, if there is one.
    pub fn built_in(name: &str) -> Option<Self> {
        BUILT_IN.iter().find(|(n, _)| *n == name).map(|(n, text)| {
            Self::parse(text, &format!("(built-in {n})")).expect("built-in experiments are valid")
        })
    }

    /// Parses and validates experiment TOML; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ExperimentError> {
        let format = |message: String| ExperimentError::Format {
            origin: origin.to_string(),
            message,
        };
        let de = toml::Deserializer::parse(text).map_err(|e| format(e.to_string()))?;
        let exp: Experiment = serde_path_to_error::deserialize(de).map_err(|e| {
            // The path of the field (`timeouts.stop_s`), then toml's line, column and message.
            match e.path().to_string() {
                path if path == "." => format(e.into_inner().to_string()),
                path => format(format!("`{path}`: {}", e.into_inner())),
            }
        })?;
        exp.validate().map_err(|problem| ExperimentError::Invalid {
            origin: origin.to_string(),
            problem,
        })?;
        Ok(exp)
    }

    /// The S1 settings (present after validation of a `coin` experiment).
    pub fn coin_settings(&self) -> &CoinSettings {
        self.coin
            .as_ref()
            .expect("validated coin experiments have [coin]")
    }

    /// The kinds this experiment runs, in order.
    pub fn kinds(&self) -> Vec<ExperimentKind> {
        self.kind.list()
    }

    /// Whether the experiment runs `kind`.
    pub fn runs_kind(&self, kind: ExperimentKind) -> bool {
        self.kinds().contains(&kind)
    }

    /// The S0 settings (the defaults when the file has no `[graspability]`).
    pub fn graspability_settings(&self) -> GraspabilitySettings {
        self.graspability.clone().unwrap_or_default()
    }
}
