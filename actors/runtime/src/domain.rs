//! iceoryx2 domains: one prefix per experiment run (and per test), so runs never see each other.
//!
//! A domain is `temper_<pid>_<tag>_`: the orchestrator's pid is part of the prefix, so the next
//! start can tell a crashed run's leftovers (its pid is gone) from a live run's files and remove
//! them with iceoryx2's own dead-node cleanup.

use std::path::Path;

use iceoryx2::config::Config;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

use crate::RuntimeError;

/// Where iceoryx2 keeps its shared memory.
pub const SHM_DIR: &str = "/dev/shm";
/// Where iceoryx2 (default root path) records its nodes, one folder per node.
pub const NODE_DIR: &str = "/tmp/iceoryx2/nodes";
/// Where iceoryx2 (default root path) keeps its static service records.
pub const SERVICE_DIR: &str = "/tmp/iceoryx2/services";
/// Prefix of every temper domain.
pub const DOMAIN_PREFIX: &str = "temper_";

/// An iceoryx2 domain: a file-name prefix that isolates one run's services.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Domain {
    prefix: String,
}

impl Domain {
    /// A domain from an explicit prefix (letters, digits and `_` only).
    pub fn new(prefix: &str) -> Result<Self, RuntimeError> {
        if prefix.is_empty()
            || prefix.len() > 48
            || !prefix
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_')
        {
            return Err(RuntimeError::Config(format!(
                "domain `{prefix}` must be 1-48 characters of letters, digits and `_`"
            )));
        }
        Ok(Self {
            prefix: prefix.to_string(),
        })
    }

    /// A fresh domain owned by this process: `temper_<pid>_<tag>_`.
    pub fn for_this_process(tag: &str) -> Result<Self, RuntimeError> {
        Self::new(&format!("{DOMAIN_PREFIX}{}_{tag}_", std::process::id()))
    }

    /// The prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The iceoryx2 configuration of this domain.
    pub fn config(&self) -> Result<Config, RuntimeError> {
        let mut cfg = Config::global_config().clone();
        cfg.global.prefix = FileName::new(self.prefix.as_bytes())
            .map_err(|e| RuntimeError::ipc(format!("domain prefix `{}`", self.prefix), e))?;
        Ok(cfg)
    }

    /// The pid of the process that owns a `temper_<pid>_…` domain.
    pub fn owner_pid(&self) -> Option<u32> {
        self.prefix
            .strip_prefix(DOMAIN_PREFIX)?
            .split('_')
            .next()?
            .parse()
            .ok()
    }

    /// Files of this domain in /dev/shm, excluding iceoryx2's persistent `global_mgmt` file.
    pub fn shm_segments(&self) -> Vec<String> {
        list_dir(Path::new(SHM_DIR))
            .into_iter()
            .filter(|f| f.starts_with(&self.prefix) && !f.ends_with("global_mgmt"))
            .collect()
    }

    /// Removes the resources of this domain's dead nodes through iceoryx2 (its own cleanup,
    /// which keeps services consistent), then any file of the domain that is left in /dev/shm.
    /// Call it only when no process of the domain is alive. Returns the files removed.
    pub fn remove_leftovers(&self) -> Result<usize, RuntimeError> {
        let cfg = self.config()?;
        let mut dead = Vec::new();
        Node::<ipc::Service>::list(&cfg, |state| {
            if let NodeState::Dead(view) = state {
                dead.push(view);
            }
            CallbackProgression::Continue
        })
        .map_err(|e| RuntimeError::ipc("listing nodes", e))?;
        for view in dead {
            let id = *view.id();
            if let Err(e) = view.try_remove_stale_resources() {
                tracing::warn!("cannot remove the resources of dead node {id:?}: {e:?}");
            }
        }
        // What iceoryx2 could not attribute (a node record half removed by hand, an
        // "undefined" node) goes by name: shared memory, static service records, and node
        // folders that hold only this domain's files.
        let mut removed = 0;
        for dir in [SHM_DIR, SERVICE_DIR] {
            for file in list_dir(Path::new(dir))
                .into_iter()
                .filter(|f| f.starts_with(&self.prefix))
            {
                removed += usize::from(std::fs::remove_file(Path::new(dir).join(&file)).is_ok());
            }
        }
        for node in list_dir(Path::new(NODE_DIR)) {
            let path = Path::new(NODE_DIR).join(&node);
            let files = list_dir(&path);
            if !files.is_empty() && files.iter().all(|f| f.starts_with(&self.prefix)) {
                removed += files.len();
                let _ = std::fs::remove_dir_all(&path);
            }
        }
        Ok(removed)
    }

    /// Every temper domain that has files in /dev/shm or node records under iceoryx2's root.
    pub fn all_on_host() -> Vec<Domain> {
        let node_dir = Path::new(NODE_DIR);
        let node_files = list_dir(node_dir)
            .into_iter()
            .flat_map(|node| list_dir(&node_dir.join(node)));
        let mut prefixes: Vec<String> = list_dir(Path::new(SHM_DIR))
            .into_iter()
            .chain(node_files)
            .filter_map(|f| domain_of_file(&f).map(str::to_string))
            .collect();
        prefixes.sort();
        prefixes.dedup();
        prefixes
            .into_iter()
            .filter_map(|p| Domain::new(&p).ok())
            .collect()
    }
}

/// The domain prefix of a `/dev/shm` file name: `temper_<pid>_<tag>_` up to the hash.
fn domain_of_file(file: &str) -> Option<&str> {
    let rest = file.strip_prefix(DOMAIN_PREFIX)?;
    let (pid, rest) = rest.split_once('_')?;
    pid.parse::<u32>().ok()?;
    let (_tag, _) = rest.split_once('_')?;
    let end = DOMAIN_PREFIX.len() + pid.len() + 1 + rest.find('_')? + 1;
    Some(&file[..end])
}

fn list_dir(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok()?.file_name().into_string().ok())
                .collect()
        })
        .unwrap_or_default()
}

/// True when a process with this pid exists.
pub fn process_alive(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_are_validated_and_carry_their_owner() {
        assert!(Domain::new("bad/prefix").is_err());
        assert!(Domain::new("").is_err());
        let d = Domain::new("temper_123_run7_").unwrap();
        assert_eq!(d.owner_pid(), Some(123));
        assert_eq!(Domain::new("lab_").unwrap().owner_pid(), None);
    }

    #[test]
    fn finds_the_domain_of_a_shm_file() {
        assert_eq!(
            domain_of_file("temper_42_e1_abcdef0123.data"),
            Some("temper_42_e1_")
        );
        assert_eq!(domain_of_file("iox2_abcdef.data"), None);
        assert_eq!(domain_of_file("temper_x_e1_abc"), None);
    }
}
