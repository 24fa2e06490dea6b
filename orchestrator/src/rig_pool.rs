//! The rigs of one stage: each rig's lifecycle state, the object on it, its current actor
//! processes, and restarting or quarantining a rig whose actor died.
//!
//! Lifecycle (DESIGN "Rigs, leases and scheduling"): a rig starts in `SelfTest`, is `Idle`
//! once it passed, `Leased` when a learner is granted it, `Running` once that learner
//! started, `Resetting` while the learner leaves it, and `Idle` again. A fault (an actor of
//! the rig died or hung, or a trial on it was aborted) sends it back to `SelfTest`; a failed
//! self-test or too many restarts make it `Quarantined`, for good.

use std::collections::{BTreeMap, VecDeque};
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::experiment::RigKind;
use crate::processes::Processes;

/// Where a rig is in its lifecycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RigState {
    /// Free for a lease.
    Idle,
    /// Granted to a learner that has not started yet.
    Leased,
    /// Its learner runs trials.
    Running,
    /// Its learner is leaving; the next lease waits until that process is gone.
    Resetting,
    /// Checking itself (after start, a restart or a fault).
    SelfTest,
    /// Out of the experiment.
    Quarantined,
}

impl RigState {
    /// The state's name as journaled and shown by `temper status`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::Leased => "leased",
            Self::Running => "running",
            Self::Resetting => "resetting",
            Self::SelfTest => "self-test",
            Self::Quarantined => "quarantined",
        }
    }
}

/// One rig's bookkeeping.
#[derive(Debug)]
struct Slot {
    kind: RigKind,
    /// The object on it (a real rig keeps its own; a sim rig's changes with its leases).
    object: Option<String>,
    state: RigState,
    /// Process-table ids of its current actors.
    procs: Vec<usize>,
    restarts: u32,
    /// When its recent restarts happened (within the restart window).
    recent: VecDeque<Instant>,
}

/// The pool of one stage's rigs.
#[derive(Debug, Default)]
pub struct RigPool {
    slots: BTreeMap<String, Slot>,
}

/// What happened to a rig whose actor died.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Fault {
    /// Its actors are to be started again; this is restart number `n`.
    Restart(u32),
    /// It failed more than `max_restarts` times within the window and takes no more runs.
    Quarantined,
}

impl RigPool {
    /// Registers `rig` (with the object a real rig holds) and its freshly started actors; it
    /// tests itself before its first lease.
    pub fn add(&mut self, rig: &str, kind: RigKind, object: Option<String>, procs: Vec<usize>) {
        self.slots.insert(
            rig.to_string(),
            Slot {
                kind,
                object,
                state: RigState::SelfTest,
                procs,
                restarts: 0,
                recent: VecDeque::new(),
            },
        );
    }

    /// Gives a restarted rig its new actors; it tests itself again.
    pub fn restarted(&mut self, rig: &str, procs: Vec<usize>) {
        if let Some(s) = self.slots.get_mut(rig) {
            s.procs = procs;
            s.state = RigState::SelfTest;
        }
    }

    /// The rig's state (Quarantined for a rig not in the pool).
    pub fn state(&self, rig: &str) -> RigState {
        self.slots
            .get(rig)
            .map_or(RigState::Quarantined, |s| s.state)
    }

    /// Moves `rig` to `state`; a quarantined rig stays quarantined.
    pub fn set_state(&mut self, rig: &str, state: RigState) {
        if let Some(s) = self
            .slots
            .get_mut(rig)
            .filter(|s| s.state != RigState::Quarantined)
        {
            s.state = state;
        }
    }

    /// Rigs in `state`, by id.
    pub fn in_state(&self, state: RigState) -> impl Iterator<Item = &str> {
        self.slots
            .iter()
            .filter(move |(_, s)| s.state == state)
            .map(|(r, _)| r.as_str())
    }

    /// Every rig and its state, by id.
    pub fn states(&self) -> impl Iterator<Item = (&str, RigState)> {
        self.slots.iter().map(|(r, s)| (r.as_str(), s.state))
    }

    /// The rig's kind.
    pub fn kind(&self, rig: &str) -> Option<RigKind> {
        self.slots.get(rig).map(|s| s.kind)
    }

    /// The object on the rig.
    pub fn object(&self, rig: &str) -> Option<&str> {
        self.slots.get(rig).and_then(|s| s.object.as_deref())
    }

    /// Puts `object` on a (sim) rig; returns the object it replaced.
    pub fn set_object(&mut self, rig: &str, object: &str) -> Option<String> {
        let s = self.slots.get_mut(rig)?;
        s.object.replace(object.to_string())
    }

    /// The rig whose current actor has process-table id `id` (None for a stale process of an
    /// earlier start).
    pub fn rig_of(&self, id: usize) -> Option<&str> {
        self.slots
            .iter()
            .find(|(_, s)| s.procs.contains(&id))
            .map(|(r, _)| r.as_str())
    }

    /// Records that an actor of `rig` died: its other actors are killed, and it is restarted
    /// or, past `max_restarts` restarts within `window`, quarantined.
    pub fn fault(
        &mut self,
        rig: &str,
        procs: &Processes,
        max_restarts: u32,
        window: Duration,
    ) -> Fault {
        let Some(slot) = self.slots.get_mut(rig) else {
            return Fault::Quarantined;
        };
        for &id in &slot.procs {
            procs.signal(id, libc::SIGKILL);
        }
        slot.procs.clear();
        let now = Instant::now();
        while slot
            .recent
            .front()
            .is_some_and(|t| now.duration_since(*t) > window)
        {
            slot.recent.pop_front();
        }
        if slot.recent.len() >= max_restarts as usize {
            slot.state = RigState::Quarantined;
            return Fault::Quarantined;
        }
        slot.recent.push_back(now);
        slot.restarts += 1;
        slot.state = RigState::SelfTest;
        Fault::Restart(slot.restarts)
    }

    /// Takes `rig` out of the experiment and kills its actors.
    pub fn quarantine(&mut self, rig: &str, procs: &Processes) {
        if let Some(slot) = self.slots.get_mut(rig) {
            for &id in &slot.procs {
                procs.signal(id, libc::SIGKILL);
            }
            slot.procs.clear();
            slot.state = RigState::Quarantined;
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
        self.slots
            .values()
            .filter(|s| s.state != RigState::Quarantined)
            .count()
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

    fn procs() -> Processes {
        let (tx, _rx) = tokio::sync::mpsc::unbounded_channel();
        Processes::new("test_", tx)
    }

    #[test]
    fn a_rig_tests_itself_first_and_a_quarantined_rig_stays_out() {
        let mut pool = RigPool::default();
        pool.add("rig0", RigKind::Sim, None, vec![0, 1]);
        pool.add("rig1", RigKind::Sim, None, vec![2, 3]);
        assert_eq!(pool.state("rig0"), RigState::SelfTest);
        assert_eq!(pool.rig_of(3), Some("rig1"));
        assert_eq!(pool.rig_of(9), None);
        pool.set_state("rig0", RigState::Idle);
        assert_eq!(pool.in_state(RigState::Idle).collect::<Vec<_>>(), ["rig0"]);
        let p = procs();
        assert_eq!(pool.instance("rig1"), "rig1");
        let window = Duration::from_secs(60);
        assert_eq!(pool.fault("rig1", &p, 1, window), Fault::Restart(1));
        assert_eq!(pool.rig_of(3), None, "the old actors are stale");
        assert_eq!(pool.instance("rig1"), "rig1-r1");
        pool.restarted("rig1", vec![4, 5]);
        assert_eq!(pool.state("rig1"), RigState::SelfTest);
        assert_eq!(pool.fault("rig1", &p, 1, window), Fault::Quarantined);
        pool.set_state("rig1", RigState::Idle);
        assert_eq!(pool.state("rig1"), RigState::Quarantined, "for good");
        assert_eq!(pool.usable(), 1);
    }

    #[test]
    fn restarts_outside_the_window_do_not_count_towards_quarantine() {
        let mut pool = RigPool::default();
        pool.add("rig0", RigKind::Sim, None, vec![]);
        let p = procs();
        let none = Duration::ZERO;
        for n in 1..=5 {
            std::thread::sleep(Duration::from_millis(2));
            assert_eq!(pool.fault("rig0", &p, 1, none), Fault::Restart(n));
        }
        assert_eq!(
            pool.fault("rig0", &p, 1, Duration::from_secs(60)),
            Fault::Quarantined
        );
    }

    #[test]
    fn a_sim_rig_takes_the_object_it_is_given() {
        let mut pool = RigPool::default();
        pool.add("real0", RigKind::Real, Some("pin".into()), vec![]);
        pool.add("sim0", RigKind::Sim, None, vec![]);
        assert_eq!(pool.object("real0"), Some("pin"));
        assert_eq!(pool.set_object("sim0", "cube"), None);
        assert_eq!(pool.set_object("sim0", "ball").as_deref(), Some("cube"));
        assert_eq!(pool.kind("real0"), Some(RigKind::Real));
    }
}
