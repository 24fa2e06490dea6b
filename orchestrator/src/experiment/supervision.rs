//! `[supervision]`: what happens when an actor process dies or hangs (the policy the
//! supervisor's restart decisions follow, see `crate::supervision::restart`).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use temper_protocol::control::ActorKind;
use temper_protocol::{Seconds, SecondsOrZero};

use super::Invalid;

/// Whether a rig whose actor ended is restarted.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Restart {
    /// A dying actor fails the experiment with its exit status.
    Never,
    /// A failing actor (non-zero exit, a signal, a hang) is a fault: the rig's actors are
    /// restarted (with backoff) and its run's attempt is aborted and run again; a rig actor
    /// that exits cleanly on its own takes its rig out of the experiment.
    #[default]
    OnFailure,
    /// As `on-failure`, and a rig actor that exits cleanly is restarted too.
    Always,
}

/// The longest first backoff, s: a restart storm is slowed down, not a rig left waiting for
/// minutes.
pub const MAX_BACKOFF_S: f64 = 60.0;

/// The restart policy of rigs and runs.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Supervision {
    /// What a dying rig actor or learner leads to.
    pub restart: Restart,
    /// Restarts of one rig before it is quarantined (the experiment goes on without it).
    pub max_restarts: u32,
    /// Aborted attempts of one run before the experiment fails.
    pub max_attempts: u32,
    /// The first restart waits this long, each next one twice as long (0: at once), s.
    pub backoff_s: SecondsOrZero,
    /// Restarts count towards `max_restarts` for this long, s.
    pub restart_window_s: Seconds,
    /// A process that has not sent its first heartbeat this long after its start is a fault, s.
    pub startup_s: Seconds,
    /// The restart policy of particular actor kinds (`camera = "always"`), over `restart`.
    pub actors: BTreeMap<String, Restart>,
}

impl Default for Supervision {
    fn default() -> Self {
        Self {
            restart: Restart::OnFailure,
            max_restarts: 10,
            max_attempts: 5,
            backoff_s: SecondsOrZero::lit(0.1),
            restart_window_s: Seconds::lit(300.0),
            startup_s: Seconds::lit(30.0),
            actors: BTreeMap::new(),
        }
    }
}

impl Supervision {
    /// The restart policy of actor `kind`.
    pub fn policy(&self, kind: ActorKind) -> Restart {
        self.actors
            .get(kind.name())
            .copied()
            .unwrap_or(self.restart)
    }

    /// Checks what the types do not: at least one attempt, the backoff's range, actor names.
    pub fn validate(&self) -> Result<(), Invalid> {
        if self.max_attempts == 0 {
            return Err(Invalid::section(
                "supervision",
                "`max_attempts` must be at least 1",
            ));
        }
        let backoff = self.backoff_s.get();
        if backoff > MAX_BACKOFF_S {
            return Err(Invalid::section(
                "supervision",
                format!("`backoff_s` = {backoff} must be within 0–{MAX_BACKOFF_S} s"),
            ));
        }
        for name in self.actors.keys() {
            if ActorKind::from_name(name).is_none() {
                let names: Vec<&str> = ActorKind::STARTABLE.iter().map(|k| k.name()).collect();
                return Err(Invalid::section(
                    "supervision.actors",
                    format!(
                        "`{name}` is not an actor kind; one of: {}",
                        names.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }
}
