//! The lab's credentials: a file of `user:password` lines, zenoh's user-password dictionary.
//!
//! The orchestrator hands the whole file to zenoh as its dictionary; an agent proves its
//! membership with the first line of its own copy. zenoh checks it in the transport's
//! handshake with a challenge and an HMAC (the password never travels), so a peer without
//! the lab's credentials cannot open a session at all: it can neither register nor publish.
//! What zenoh refuses it says only in its log, so [`crate::refusals`] taps that log and turns
//! each refusal into a named one the orchestrator journals and the agent exits with.

use std::path::{Path, PathBuf};

/// A lab credentials file that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CredentialsError {
    /// The file cannot be read.
    #[error("credentials file {path}: {why}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// A line is not `user:password` with both parts non-empty.
    #[error("credentials file {path} line {line}: not `user:password` with both non-empty")]
    Line {
        /// The file.
        path: PathBuf,
        /// The 1-based line.
        line: usize,
    },
    /// No line at all.
    #[error("credentials file {0} holds no `user:password` line")]
    Empty(PathBuf),
}

/// A lab's credentials file, checked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Credentials {
    /// The file (zenoh's dictionary, for the orchestrator).
    pub path: PathBuf,
    /// Its first user (an agent's).
    pub user: String,
    /// Its first user's password.
    pub password: String,
}

impl Credentials {
    /// Reads and checks `path`: every non-empty line is `user:password`.
    pub fn read(path: &Path) -> Result<Self, CredentialsError> {
        let text = std::fs::read_to_string(path).map_err(|e| CredentialsError::Read {
            path: path.to_path_buf(),
            why: e.to_string(),
        })?;
        let mut first = None;
        for (i, line) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            let bad = || CredentialsError::Line {
                path: path.to_path_buf(),
                line: i + 1,
            };
            let (user, password) = line.trim().split_once(':').ok_or_else(bad)?;
            if user.is_empty() || password.is_empty() {
                return Err(bad());
            }
            first.get_or_insert((user.to_string(), password.to_string()));
        }
        let (user, password) = first.ok_or_else(|| CredentialsError::Empty(path.to_path_buf()))?;
        Ok(Self {
            path: path.to_path_buf(),
            user,
            password,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_of_user_password_lines_reads_and_a_bad_one_is_named_by_line() {
        let dir = std::env::temp_dir().join(format!("temper-cred-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("lab.credentials");
        std::fs::write(&good, "\nlab:s3cret\nlab-pc-2:other\n").unwrap();
        let c = Credentials::read(&good).unwrap();
        assert_eq!((c.user.as_str(), c.password.as_str()), ("lab", "s3cret"));
        let bad = dir.join("bad.credentials");
        std::fs::write(&bad, "lab:s3cret\nno-colon\n").unwrap();
        let e = Credentials::read(&bad).unwrap_err().to_string();
        assert!(e.contains("line 2: not `user:password`"), "{e}");
        std::fs::write(&bad, "lab:\n").unwrap();
        assert!(Credentials::read(&bad).is_err());
        std::fs::write(&bad, "\n").unwrap();
        assert!(matches!(
            Credentials::read(&bad),
            Err(CredentialsError::Empty(_))
        ));
        let e = Credentials::read(&dir.join("missing"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing") && e.contains("No such file"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
