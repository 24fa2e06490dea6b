//! The rigs of one stage: which processes are each rig's current actors, which rigs are free,
//! and restarting or quarantining a rig whose actor died.

use std::collections::{BTreeMap, VecDeque};
use std::time::Duration;

use crate::processes::Processes;

/// One rig's bookkeeping.
#[derive(Debug, Default)]
struct Slot {
    /// Process-table ids of its current actors.
    procs: Vec<usize>,
    restarts: u32,
    quarantined: bool,
}

/// The pool: free rigs first-come, and each rig's current actor processes.
#[derive(Debug, Default)]
pub struct RigPool {
    slots: BTreeMap<String, Slot>,
    free: VecDeque<String>,
}

/// What happened to a rig whose actor died.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Fault {
    /// Its actors are to be started again; this is restart number `n`.
    Restart(u32),
    /// It failed more than `max_restarts` times and takes no more runs.
    Quarantined,
}

impl RigPool {
    /// Registers `rig` with its freshly started actor processes, free for a run.
    pub fn add(&mut self, rig: &str, procs: Vec<usize>) {
        let slot = self.slots.entry(rig.to_string()).or_default();
        slot.procs = procs;
        if !slot.quarantined && !self.free.iter().any(|r| r == rig) {
            self.free.push_back(rig.to_string());
        }
    }

    /// The next free rig, taken out of the free queue.
    pub fn take(&mut self) -> Option<String> {
        self.free.pop_front()
    }

    /// Whether a rig is free.
    pub fn has_free(&self) -> bool {
        !self.free.is_empty()
    }

    /// Puts `rig` back in the free queue (unless it is quarantined or already there).
    pub fn release(&mut self, rig: &str) {
        let usable = self.slots.get(rig).is_some_and(|s| !s.quarantined);
        if usable && !self.free.iter().any(|r| r == rig) {
            self.free.push_back(rig.to_string());
        }
    }

    /// The rig whose current actor has process-table id `id` (None for a stale process of an
    /// earlier start).
    pub fn rig_of(&self, id: usize) -> Option<&str> {
        self.slots
            .iter()
            .find(|(_, s)| s.procs.contains(&id))
            .map(|(r, _)| r.as_str())
    }

    /// Records that an actor of `rig` died: it leaves the free queue, its other actors are
    /// killed, and it is restarted or, past `max_restarts`, quarantined.
    pub fn fault(&mut self, rig: &str, procs: &Processes, max_restarts: u32) -> Fault {
        self.free.retain(|r| r != rig);
        let slot = self.slots.entry(rig.to_string()).or_default();
        for &id in &slot.procs {
            procs.signal(id, libc::SIGKILL);
        }
        let old = std::mem::take(&mut slot.procs);
        drop(old);
        slot.restarts += 1;
        if slot.restarts > max_restarts {
            slot.quarantined = true;
            Fault::Quarantined
        } else {
            Fault::Restart(slot.restarts)
        }
    }

    /// The name `rig`'s actors serve under (`--rig`): the rig id, with `-r<n>` after its n-th
    /// restart, so a restarted rig's services are new ones and nothing its crashed actors left
    /// half-done (iceoryx2 cleans that up on its own) can hold up their successors.
    pub fn instance(&self, rig: &str) -> String {
        match self.slots.get(rig).map_or(0, |s| s.restarts) {
            0 => rig.to_string(),
            n => format!("{rig}-r{n}"),
        }
    }

    /// Rigs that can still take runs.
    pub fn usable(&self) -> usize {
        self.slots.values().filter(|s| !s.quarantined).count()
    }

    /// Restarts per rig.
    pub fn restarts(&self) -> impl Iterator<Item = (&str, u32)> {
        self.slots.iter().map(|(r, s)| (r.as_str(), s.restarts))
    }
}

/// Waits until none of `pids` is alive (or a zombie), up to `limit`.
pub async fn wait_dead(pids: &[u32], limit: Duration) {
    let alive = |pid: u32| {
        std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .ok()
            .and_then(|s| {
                let state = s.rsplit_once(')')?.1.split_whitespace().next()?.to_string();
                Some(state != "Z" && state != "X")
            })
            .unwrap_or(false)
    };
    let deadline = tokio::time::Instant::now() + limit;
    while pids.iter().any(|&p| alive(p)) && tokio::time::Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_rigs_are_first_come_and_a_quarantined_rig_takes_no_runs() {
        let mut pool = RigPool::default();
        pool.add("rig0", vec![0, 1]);
        pool.add("rig1", vec![2, 3]);
        assert_eq!(pool.rig_of(3), Some("rig1"));
        assert_eq!(pool.rig_of(9), None);
        assert_eq!(pool.take().as_deref(), Some("rig0"));
        pool.release("rig0");
        pool.release("rig0");
        assert_eq!(pool.take().as_deref(), Some("rig1"));
        assert_eq!(pool.take().as_deref(), Some("rig0"));
        assert!(!pool.has_free());
        let (tx, _rx) = tokio::sync::mpsc::unbounded_channel();
        let procs = Processes::new("test_", tx);
        assert_eq!(pool.instance("rig1"), "rig1");
        assert_eq!(pool.fault("rig1", &procs, 1), Fault::Restart(1));
        assert_eq!(pool.rig_of(3), None, "the old actors are stale");
        assert_eq!(pool.instance("rig1"), "rig1-r1");
        pool.add("rig1", vec![4, 5]);
        assert_eq!(pool.take().as_deref(), Some("rig1"));
        assert_eq!(pool.fault("rig1", &procs, 1), Fault::Quarantined);
        pool.release("rig1");
        pool.add("rig1", vec![6]);
        assert!(!pool.has_free(), "a quarantined rig is never free");
        assert_eq!(pool.usable(), 1);
    }
}
