//! The lease scheduler: which learner may drive which rig, for how long, and in what order
//! waiting learners get one. Pure bookkeeping over the [`RigPool`]; the supervisor acts on it.
//! (A lease's other half, the learner's checkpoint it goes on from, is the learner's.)
//!
//! - **Exclusive**: a rig holds at most one lease, and a lease is granted only on an `Idle`
//!   rig, which a rig becomes again only after its last learner's process is gone.
//! - **Fair**: the waiting learner that has been served the fewest trials goes first (ties:
//!   the earlier request), so with a quantum, equal learners take turns and none starves.
//! - **Object-aware**: a real rig is leased only to learners of the object on it; a sim rig
//!   prefers learners of its current object and otherwise swaps the object.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use crate::experiment::RigKind;
use crate::supervision::rig_pool::{RigPool, RigPoolError, RigState};

/// A lease's number, unique in the experiment run.
pub type LeaseId = u64;

/// One granted lease.
#[derive(Debug, Clone, PartialEq)]
pub struct Lease {
    /// Its number.
    pub id: LeaseId,
    /// The run (index into the plan) holding it.
    pub run: usize,
    /// The rig.
    pub rig: String,
    /// When it is revoked if still held.
    pub deadline: Option<Instant>,
    /// Trials served under it.
    pub served: u32,
}

/// A lease just granted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Grant {
    /// Its number.
    pub lease: LeaseId,
    /// The run.
    pub run: usize,
    /// The rig.
    pub rig: String,
    /// The object the sim rig had before, when the lease swapped it.
    pub swapped_from: Option<String>,
}

#[derive(Debug, Clone)]
struct Waiting {
    object: String,
    order: u64,
}

/// The lease table.
#[derive(Debug, Default)]
pub struct Leases {
    leases: BTreeMap<LeaseId, Lease>,
    waiting: BTreeMap<usize, Waiting>,
    /// Trials served per run, over all its leases.
    served: BTreeMap<usize, u32>,
    next_id: LeaseId,
    next_order: u64,
    deadline: Option<Duration>,
}

impl Leases {
    /// A table whose leases are revoked `deadline` after their grant (None: never).
    pub fn new(deadline: Option<Duration>) -> Self {
        Self {
            deadline,
            ..Self::default()
        }
    }

    /// Run `run` asks for a rig that can present `object`. A run already waiting or holding a
    /// lease is not queued twice.
    pub fn request(&mut self, run: usize, object: &str) {
        if self.waiting.contains_key(&run) || self.of_run(run).is_some() {
            return;
        }
        self.waiting.insert(
            run,
            Waiting {
                object: object.to_string(),
                order: self.next_order,
            },
        );
        self.next_order += 1;
        self.served.entry(run).or_insert(0);
    }

    /// Runs waiting for a lease.
    pub fn waiting(&self) -> usize {
        self.waiting.len()
    }

    /// Grants the next lease, if a waiting run and an idle rig for it exist: the least-served
    /// waiting run (earliest request on ties) that some idle rig can serve, on the idle rig
    /// that already holds its object, else the first idle sim rig.
    pub fn grant(
        &mut self,
        pool: &mut RigPool,
        now: Instant,
    ) -> Result<Option<Grant>, RigPoolError> {
        let idle: Vec<String> = pool.in_state(RigState::Idle).map(String::from).collect();
        if idle.is_empty() {
            return Ok(None);
        }
        let mut order: Vec<(u32, u64, usize)> = self
            .waiting
            .iter()
            .map(|(&run, w)| (self.served.get(&run).copied().unwrap_or(0), w.order, run))
            .collect();
        order.sort_unstable();
        let found = order.into_iter().find_map(|(_, _, run)| {
            let object = &self.waiting[&run].object;
            let same = idle
                .iter()
                .find(|r| pool.object(r) == Some(object.as_str()));
            let swap = || idle.iter().find(|r| pool.kind(r) == Some(RigKind::Sim));
            same.or_else(swap).map(|r| (run, r.clone()))
        });
        let Some((run, rig)) = found else {
            return Ok(None);
        };
        let Some(object) = self.waiting.remove(&run).map(|w| w.object) else {
            return Ok(None);
        };
        pool.move_to(&rig, RigState::Leased)?;
        let swapped_from = match pool.set_object(&rig, &object) {
            Some(old) if old != object => Some(old),
            _ => None,
        };
        let id = self.next_id;
        self.next_id += 1;
        self.leases.insert(
            id,
            Lease {
                id,
                run,
                rig: rig.clone(),
                deadline: self.deadline.map(|d| now + d),
                served: 0,
            },
        );
        Ok(Some(Grant {
            lease: id,
            run,
            rig,
            swapped_from,
        }))
    }

    /// The lease's learner started: its rig is `Running` (a rig that faulted meanwhile stays
    /// in its self-test).
    pub fn running(&mut self, pool: &mut RigPool, run: usize) -> Result<(), RigPoolError> {
        match self.of_run(run) {
            Some(l) if pool.state(&l.rig) == RigState::Leased => {
                pool.move_to(&l.rig.clone(), RigState::Running)
            }
            _ => Ok(()),
        }
    }

    /// Counts one trial served to `run`.
    pub fn served_one(&mut self, run: usize) {
        *self.served.entry(run).or_insert(0) += 1;
        if let Some(l) = self.leases.values_mut().find(|l| l.run == run) {
            l.served += 1;
        }
    }

    /// Ends `run`'s lease normally (quantum used or run finished): the rig is `Resetting`
    /// until its learner is gone. Returns the lease.
    pub fn end(&mut self, pool: &mut RigPool, run: usize) -> Result<Option<Lease>, RigPoolError> {
        let Some(id) = self.of_run(run).map(|l| l.id) else {
            return Ok(None);
        };
        let Some(lease) = self.leases.remove(&id) else {
            return Ok(None);
        };
        // A rig that faulted meanwhile stays in its self-test (or out, if quarantined).
        if matches!(pool.state(&lease.rig), RigState::Leased | RigState::Running) {
            pool.move_to(&lease.rig, RigState::Resetting)?;
        }
        Ok(Some(lease))
    }

    /// Revokes `run`'s lease after a fault or a silent or overdue learner: the rig tests
    /// itself before its next lease. Returns the lease.
    pub fn revoke(
        &mut self,
        pool: &mut RigPool,
        run: usize,
    ) -> Result<Option<Lease>, RigPoolError> {
        let Some(id) = self.of_run(run).map(|l| l.id) else {
            return Ok(None);
        };
        let Some(lease) = self.leases.remove(&id) else {
            return Ok(None);
        };
        // A quarantined rig stays out.
        if pool.state(&lease.rig) != RigState::Quarantined {
            pool.move_to(&lease.rig, RigState::SelfTest)?;
        }
        Ok(Some(lease))
    }

    /// The lease `run` holds.
    pub fn of_run(&self, run: usize) -> Option<&Lease> {
        self.leases.values().find(|l| l.run == run)
    }

    /// The lease on `rig`.
    pub fn on_rig(&self, rig: &str) -> Option<&Lease> {
        self.leases.values().find(|l| l.rig == rig)
    }

    /// Leases past their deadline at `now`.
    pub fn overdue(&self, now: Instant) -> Vec<Lease> {
        self.leases
            .values()
            .filter(|l| l.deadline.is_some_and(|d| now >= d))
            .cloned()
            .collect()
    }

    /// The leases held now.
    pub fn held(&self) -> usize {
        self.leases.len()
    }

    /// Jain's fairness index of the trials served so far per run that asked for a lease.
    pub fn fairness(&self) -> f64 {
        let served: Vec<f64> = self.served.values().map(|&s| f64::from(s)).collect();
        jain(&served)
    }
}

/// Jain's fairness index (Σx)² / (n·Σx²): 1 when every x is equal, 1/n when one takes all;
/// 1 for no values or all zero.
pub fn jain(xs: &[f64]) -> f64 {
    let sum: f64 = xs.iter().sum();
    let squares: f64 = xs.iter().map(|x| x * x).sum();
    if squares == 0.0 {
        1.0
    } else {
        sum * sum / (xs.len() as f64 * squares)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pool(rigs: &[(&str, RigKind, Option<&str>)]) -> RigPool {
        let mut p = RigPool::default();
        for (id, kind, object) in rigs {
            p.add(id, *kind, object.map(String::from), vec![]);
            p.move_to(id, RigState::Idle).unwrap();
        }
        p
    }

    #[test]
    fn jains_index_is_one_for_equal_shares_and_one_over_n_for_one_taker() {
        assert_eq!(jain(&[5.0, 5.0, 5.0, 5.0]), 1.0);
        assert_eq!(jain(&[8.0, 0.0, 0.0, 0.0]), 0.25);
        assert_eq!(jain(&[]), 1.0);
        assert!((jain(&[1.0, 2.0]) - 0.9).abs() < 1e-12);
    }

    /// A simulated schedule: `runs` equal learners wanting `demand` trials each on `rigs` sim
    /// rigs, leases of `quantum` trials, one trial per rig per tick. Checks after every step
    /// that no rig has two holders and no run two leases; returns the fairness index when the
    /// first learner finished.
    fn schedule(runs: usize, rigs: usize, quantum: u32, demand: u32) -> f64 {
        let ids: Vec<String> = (0..rigs).map(|i| format!("rig{i}")).collect();
        let spec: Vec<_> = ids
            .iter()
            .map(|r| (r.as_str(), RigKind::Sim, None))
            .collect();
        let mut pool = pool(&spec);
        let mut leases = Leases::new(None);
        let mut left = vec![demand; runs];
        (0..runs).for_each(|r| leases.request(r, "cube"));
        let now = Instant::now();
        loop {
            while let Some(g) = leases.grant(&mut pool, now).unwrap() {
                leases.running(&mut pool, g.run).unwrap();
            }
            let holders: Vec<(String, usize)> = ids
                .iter()
                .filter_map(|r| leases.on_rig(r).map(|l| (r.clone(), l.run)))
                .collect();
            let mut runs_held: Vec<usize> = holders.iter().map(|h| h.1).collect();
            runs_held.sort_unstable();
            runs_held.dedup();
            assert_eq!(runs_held.len(), holders.len(), "a run holds two leases");
            assert_eq!(leases.held(), holders.len(), "a rig holds two leases");
            for (rig, run) in holders {
                leases.served_one(run);
                left[run] -= 1;
                let lease = leases.of_run(run).unwrap().served;
                if left[run] == 0 {
                    return leases.fairness();
                }
                if lease >= quantum {
                    leases.end(&mut pool, run).unwrap();
                    pool.move_to(&rig, RigState::Idle).unwrap();
                    leases.request(run, "cube");
                }
            }
        }
    }

    #[test]
    fn equal_learners_taking_turns_are_served_fairly_and_run_to_completion_is_not() {
        let fair = schedule(12, 4, 10, 200);
        assert!(fair >= 0.95, "fairness {fair}");
        let unfair = schedule(12, 4, u32::MAX, 200);
        assert!(unfair < 0.5, "run to completion: fairness {unfair}");
    }

    #[test]
    fn a_real_rig_serves_only_its_object_and_a_sim_rig_swaps() {
        let mut pool = pool(&[
            ("real0", RigKind::Real, Some("pin")),
            ("sim0", RigKind::Sim, Some("ball")),
        ]);
        let mut leases = Leases::new(None);
        leases.request(0, "cube");
        leases.request(1, "pin");
        let now = Instant::now();
        let a = leases.grant(&mut pool, now).unwrap().unwrap();
        assert_eq!((a.run, a.rig.as_str()), (0, "sim0"));
        assert_eq!(a.swapped_from.as_deref(), Some("ball"));
        let b = leases.grant(&mut pool, now).unwrap().unwrap();
        assert_eq!((b.run, b.rig.as_str(), b.swapped_from), (1, "real0", None));
        assert_eq!(leases.grant(&mut pool, now), Ok(None), "no idle rig left");
        leases.end(&mut pool, 1).unwrap();
        assert_eq!(pool.state("real0"), RigState::Resetting);
        leases.request(2, "ball");
        pool.move_to("real0", RigState::Idle).unwrap();
        assert_eq!(
            leases.grant(&mut pool, now),
            Ok(None),
            "a cube-less real rig never gets a ball learner"
        );
        assert_eq!(leases.waiting(), 1);
    }

    #[test]
    fn a_revoked_lease_frees_the_run_and_sends_the_rig_to_self_test() {
        let mut pool = pool(&[("rig0", RigKind::Sim, None)]);
        let mut leases = Leases::new(Some(Duration::from_secs(5)));
        leases.request(0, "cube");
        leases.request(1, "cube");
        let t0 = Instant::now();
        let g = leases.grant(&mut pool, t0).unwrap().unwrap();
        assert_eq!(g.run, 0);
        assert!(leases.overdue(t0).is_empty());
        let late = leases.overdue(t0 + Duration::from_secs(6));
        assert_eq!(late.len(), 1);
        assert_eq!(late[0].run, 0);
        let lease = leases.revoke(&mut pool, 0).unwrap().unwrap();
        assert_eq!(lease.rig, "rig0");
        assert_eq!(pool.state("rig0"), RigState::SelfTest);
        assert_eq!(
            leases.grant(&mut pool, t0),
            Ok(None),
            "not before the self-test"
        );
        pool.move_to("rig0", RigState::Idle).unwrap();
        assert_eq!(leases.grant(&mut pool, t0).unwrap().unwrap().run, 1);
    }
}
