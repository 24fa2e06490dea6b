//! The rigs of one stage: each rig's lifecycle state, the object on it, its current actor
//! processes and its fault history. Pure bookkeeping: the supervisor starts and kills the
//! processes, and [`crate::supervision::restart`] decides restarts.
//!
//! Lifecycle (DESIGN "Rigs, leases and scheduling"), enforced by [`RigPool::move_to`]:
//!
//! ```text
//!   SelfTest ──passed──▶ Idle ──grant──▶ Leased ──learner started──▶ Running
//!      ▲                  ▲                 │                           │
//!      │                  └──learner gone── Resetting ◀──learner leaves─┘
//!      └───── a fault (an actor died or hung, a trial aborted) from any state but Quarantined
//! ```
//!
//! A rig starts in `SelfTest`; a fault sends it back there from any state (also from
//! `SelfTest`: a restart tests again); a learner may leave before it reported its start
//! (`Leased → Resetting`). A failed self-test or too many restarts make it `Quarantined`, from
//! any state and for good: no transition leaves it. In a lab of several hosts, a rig whose
//! host is lost is `Unreachable` (from any state but `Quarantined`) until the host rejoins;
//! it then goes to `SelfTest`. Any other move is a [`RigPoolError`].

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::experiment::RigKind;
use crate::supervision::restart::FaultHistory;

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
    /// Its host is lost: out of the pool until the host rejoins, then it tests itself.
    Unreachable,
}

impl RigState {
    /// Every state.
    pub const ALL: [RigState; 7] = [
        Self::Idle,
        Self::Leased,
        Self::Running,
        Self::Resetting,
        Self::SelfTest,
        Self::Quarantined,
        Self::Unreachable,
    ];

    /// The state's name as journaled and shown by `temper status`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::Leased => "leased",
            Self::Running => "running",
            Self::Resetting => "resetting",
            Self::SelfTest => "self-test",
            Self::Quarantined => "quarantined",
            Self::Unreachable => "unreachable",
        }
    }

    /// Whether the lifecycle lets a rig in this state move to `to`.
    pub fn may_become(self, to: RigState) -> bool {
        use RigState::*;
        match (self, to) {
            (Quarantined, Quarantined) => true,
            (Quarantined, _) => false,
            (_, Quarantined | SelfTest | Unreachable) => true,
            (SelfTest, Idle) | (Idle, Leased) | (Leased, Running) => true,
            (Leased | Running, Resetting) | (Resetting, Idle) => true,
            _ => false,
        }
    }
}

impl std::fmt::Display for RigState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A move the rig lifecycle does not allow.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RigPoolError {
    /// The rig is not in the pool.
    #[error("rig {0} is not in the pool")]
    UnknownRig(String),
    /// The lifecycle has no such transition.
    #[error("rig {rig} cannot go from {from} to {to}")]
    IllegalTransition {
        /// The rig.
        rig: String,
        /// Its state.
        from: RigState,
        /// The state asked for.
        to: RigState,
    },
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
    history: FaultHistory,
}

/// The pool of one stage's rigs.
#[derive(Debug, Default)]
pub struct RigPool {
    slots: BTreeMap<String, Slot>,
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
                history: FaultHistory::default(),
            },
        );
    }

    fn slot(&mut self, rig: &str) -> Result<&mut Slot, RigPoolError> {
        self.slots
            .get_mut(rig)
            .ok_or_else(|| RigPoolError::UnknownRig(rig.to_string()))
    }

    /// Moves `rig` to `to`, if its lifecycle allows it.
    pub fn move_to(&mut self, rig: &str, to: RigState) -> Result<(), RigPoolError> {
        let slot = self.slot(rig)?;
        if !slot.state.may_become(to) {
            return Err(RigPoolError::IllegalTransition {
                rig: rig.to_string(),
                from: slot.state,
                to,
            });
        }
        slot.state = to;
        Ok(())
    }

    /// Records restart number `n` of `rig` at `now` (restarts older than `window` are
    /// forgotten): it tests itself once its new actors run. Returns its old actors' ids, to
    /// be killed.
    pub fn restarting(
        &mut self,
        rig: &str,
        n: u32,
        now: Instant,
        window: Duration,
    ) -> Result<Vec<usize>, RigPoolError> {
        self.move_to(rig, RigState::SelfTest)?;
        let slot = self.slot(rig)?;
        slot.history.restarted(n, now, window);
        Ok(std::mem::take(&mut slot.procs))
    }

    /// Gives a restarted rig its new actors.
    pub fn restarted(&mut self, rig: &str, procs: Vec<usize>) -> Result<(), RigPoolError> {
        self.slot(rig)?.procs = procs;
        Ok(())
    }

    /// `rig`'s host is lost: it is `Unreachable`, and its actors (gone with the host) are
    /// forgotten.
    pub fn unreachable(&mut self, rig: &str) -> Result<(), RigPoolError> {
        self.move_to(rig, RigState::Unreachable)?;
        self.slot(rig)?.procs.clear();
        Ok(())
    }

    /// Takes `rig` out of the experiment; returns its actors' ids, to be killed.
    pub fn quarantine(&mut self, rig: &str) -> Result<Vec<usize>, RigPoolError> {
        self.move_to(rig, RigState::Quarantined)?;
        Ok(std::mem::take(&mut self.slot(rig)?.procs))
    }

    /// The rig's state (Quarantined for a rig not in the pool).
    pub fn state(&self, rig: &str) -> RigState {
        self.slots
            .get(rig)
            .map_or(RigState::Quarantined, |s| s.state)
    }

    /// The rig's fault history (None for a rig not in the pool).
    pub fn history(&self, rig: &str) -> Option<&FaultHistory> {
        self.slots.get(rig).map(|s| &s.history)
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

    /// The name `rig`'s actors serve under (`--rig`): the rig id, with `-r<n>` after its n-th
    /// restart, so a restarted rig's services are new ones and nothing its crashed actors left
    /// half-done (iceoryx2 cleans that up on its own) can hold up their successors.
    pub fn instance(&self, rig: &str) -> String {
        match self.slots.get(rig).map_or(0, |s| s.history.restarts()) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use RigState::*;

    /// A pool with one rig brought to `state` along legal moves.
    fn at(state: RigState) -> RigPool {
        let mut pool = RigPool::default();
        pool.add("rig0", RigKind::Sim, None, vec![0, 1]);
        let path: &[RigState] = match state {
            SelfTest => &[],
            Idle => &[Idle],
            Leased => &[Idle, Leased],
            Running => &[Idle, Leased, Running],
            Resetting => &[Idle, Leased, Running, Resetting],
            Quarantined => &[Quarantined],
            Unreachable => &[Unreachable],
        };
        for &s in path {
            pool.move_to("rig0", s).unwrap();
        }
        assert_eq!(pool.state("rig0"), state);
        pool
    }

    #[test]
    fn every_documented_transition_is_allowed() {
        let legal = [
            (SelfTest, Idle),
            (SelfTest, SelfTest),
            (Idle, Leased),
            (Leased, Running),
            (Leased, Resetting),
            (Running, Resetting),
            (Resetting, Idle),
            (Quarantined, Quarantined),
        ];
        for (from, to) in legal {
            assert_eq!(at(from).move_to("rig0", to), Ok(()), "{from} → {to}");
        }
        for from in RigState::ALL.into_iter().filter(|s| *s != Quarantined) {
            for to in [SelfTest, Quarantined, Unreachable] {
                let mut pool = at(from);
                assert_eq!(
                    pool.move_to("rig0", to),
                    Ok(()),
                    "a fault or a lost host: {from} → {to}"
                );
                assert_eq!(pool.state("rig0"), to);
            }
        }
    }

    #[test]
    fn every_other_transition_is_a_named_error_and_changes_nothing() {
        let illegal = [
            (SelfTest, Leased),
            (SelfTest, Running),
            (SelfTest, Resetting),
            (Idle, Idle),
            (Idle, Running),
            (Idle, Resetting),
            (Leased, Idle),
            (Leased, Leased),
            (Running, Idle),
            (Running, Leased),
            (Running, Running),
            (Resetting, Leased),
            (Resetting, Running),
            (Resetting, Resetting),
            (Quarantined, Idle),
            (Quarantined, Leased),
            (Quarantined, Running),
            (Quarantined, Resetting),
            (Quarantined, SelfTest),
            (Quarantined, Unreachable),
            (Unreachable, Idle),
            (Unreachable, Leased),
            (Unreachable, Running),
            (Unreachable, Resetting),
        ];
        for (from, to) in illegal {
            assert!(!from.may_become(to), "{from} → {to}");
            let mut pool = at(from);
            assert_eq!(
                pool.move_to("rig0", to),
                Err(RigPoolError::IllegalTransition {
                    rig: "rig0".into(),
                    from,
                    to
                }),
                "{from} → {to}"
            );
            assert_eq!(pool.state("rig0"), from, "unchanged");
        }
        // With the legal ones above, every one of the 49 pairs is covered.
        let allowed = RigState::ALL
            .iter()
            .flat_map(|f| RigState::ALL.iter().map(move |t| (*f, *t)))
            .filter(|(f, t)| f.may_become(*t))
            .count();
        assert_eq!(allowed + illegal.len(), 49);
        let e = at(Quarantined).move_to("rig0", Idle).unwrap_err();
        assert_eq!(e.to_string(), "rig rig0 cannot go from quarantined to idle");
        assert_eq!(
            RigPool::default().move_to("rig9", Idle),
            Err(RigPoolError::UnknownRig("rig9".into()))
        );
    }

    #[test]
    fn a_rig_tests_itself_first_and_a_quarantined_rig_stays_out() {
        let mut pool = RigPool::default();
        pool.add("rig0", RigKind::Sim, None, vec![0, 1]);
        pool.add("rig1", RigKind::Sim, None, vec![2, 3]);
        assert_eq!(pool.state("rig0"), SelfTest);
        assert_eq!(pool.rig_of(3), Some("rig1"));
        assert_eq!(pool.rig_of(9), None);
        pool.move_to("rig0", Idle).unwrap();
        assert_eq!(pool.in_state(Idle).collect::<Vec<_>>(), ["rig0"]);
        assert_eq!(pool.instance("rig1"), "rig1");
        let now = Instant::now();
        let window = Duration::from_secs(60);
        assert_eq!(pool.restarting("rig1", 1, now, window), Ok(vec![2, 3]));
        assert_eq!(pool.rig_of(3), None, "the old actors are stale");
        assert_eq!(pool.instance("rig1"), "rig1-r1");
        assert_eq!(pool.history("rig1").map(FaultHistory::restarts), Some(1));
        pool.restarted("rig1", vec![4, 5]).unwrap();
        assert_eq!(pool.state("rig1"), SelfTest);
        assert_eq!(pool.rig_of(5), Some("rig1"));
        assert_eq!(pool.quarantine("rig1"), Ok(vec![4, 5]));
        assert!(pool.move_to("rig1", Idle).is_err(), "for good");
        assert_eq!(pool.state("rig1"), Quarantined);
        assert_eq!(pool.usable(), 1);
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
