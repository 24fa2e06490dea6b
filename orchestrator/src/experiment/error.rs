//! What can be wrong with an experiment file: it cannot be read, it does not match the format
//! (serde's refusal, with the field's path, line and column), or a value is out of range.

use std::path::PathBuf;

/// A problem with an experiment file.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// The file cannot be read. The cause is the error's source, not part of its message, so
    /// a chain (`{:#}`) names it once.
    #[error("cannot read experiment file {}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML does not match the format (unknown field, wrong type, missing field, a
    /// duration out of its bounds).
    #[error("experiment file {origin}: {message}")]
    Format {
        /// The file, or "the embedded default".
        origin: String,
        /// The field's path, then toml's message with its line and column.
        message: String,
    },
    /// A value is out of range or inconsistent.
    #[error("experiment file {origin}: {problem}")]
    Invalid {
        /// The file, or "the embedded default".
        origin: String,
        /// What is wrong.
        problem: Invalid,
    },
}

/// A value of a well-formed experiment file that is out of range or does not fit the rest.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Invalid {
    /// A top-level field (`name`, `kind`), or a section that does not fit the kinds.
    #[error("{0}")]
    File(String),
    /// A field of a section: `[coin] `alpha` = 1.5 must be in (0, 1]`.
    #[error("[{section}] {problem}")]
    Section {
        /// The section, `coin`, `graspability.learner`, `supervision.actors`.
        section: &'static str,
        /// What is wrong, naming the field.
        problem: String,
    },
    /// A rig's field or the rig as a whole.
    #[error("rig {id:?}{problem}")]
    Rig {
        /// The rig's id.
        id: String,
        /// What is wrong: `: `camera.pcd` needs …`, or ` is S0's Cyton rig and cannot run …`.
        problem: String,
    },
}

impl Invalid {
    /// A problem with field(s) of `section`.
    pub fn section(section: &'static str, problem: impl Into<String>) -> Self {
        Self::Section {
            section,
            problem: problem.into(),
        }
    }

    /// A problem with a field of rig `id` (written after `rig "id": `).
    pub fn rig(id: &str, problem: impl std::fmt::Display) -> Self {
        Self::Rig {
            id: id.to_string(),
            problem: format!(": {problem}"),
        }
    }

    /// A problem with rig `id` as a whole (written after `rig "id"`, e.g. ` is …`).
    pub fn rig_as_a_whole(id: &str, problem: impl Into<String>) -> Self {
        Self::Rig {
            id: id.to_string(),
            problem: problem.into(),
        }
    }
}
