//! The restart policy: what the supervisor does about a rig whose actor ended or whose
//! self-test died, as a pure function of the rig's fault history and the time now.
//!
//! - `restart = "never"`: the experiment fails with the actor's exit.
//! - `on-failure` (the default): a failing actor is a fault; a rig actor that exits cleanly
//!   on its own takes its rig out of the experiment (quarantine).
//! - `always`: a clean exit is a fault too.
//!
//! A fault restarts the rig after a backoff (`backoff_s`, doubled with each restart up to 64
//! times), unless the rig already restarted `max_restarts` times within the last
//! `restart_window_s`: then it is quarantined. Nothing here kills or waits for a process: the
//! event loop acts on the [`Decision`].

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use crate::experiment::{Restart, Supervision};

/// One rig's fault history: how often it restarted, and when its recent restarts were.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaultHistory {
    /// Restarts since the experiment started.
    restarts: u32,
    /// When its restarts within the window happened, oldest first.
    recent: VecDeque<Instant>,
}

impl FaultHistory {
    /// Restarts since the experiment started.
    pub fn restarts(&self) -> u32 {
        self.restarts
    }

    /// Records restart number `n` at `now` (as [`RestartPolicy::after_fault`] decided);
    /// restarts older than `window` are forgotten.
    pub fn restarted(&mut self, n: u32, now: Instant, window: Duration) {
        self.forget_before(now, window);
        self.recent.push_back(now);
        self.restarts = n;
    }

    fn forget_before(&mut self, now: Instant, window: Duration) {
        while self
            .recent
            .front()
            .is_some_and(|t| now.duration_since(*t) > window)
        {
            self.recent.pop_front();
        }
    }

    /// Restarts within `window` before `now`.
    fn within(&self, now: Instant, window: Duration) -> usize {
        self.recent
            .iter()
            .filter(|t| now.duration_since(**t) <= window)
            .count()
    }
}

/// What the supervisor does about a rig's fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decision {
    /// The experiment fails (`restart = "never"`).
    FailExperiment,
    /// The rig leaves the experiment for good.
    Quarantine(Why),
    /// The rig's actors start again after `backoff`: restart number `n` of the rig.
    Restart {
        /// The rig's restart count once restarted.
        n: u32,
        /// How long to wait before the start.
        backoff: Duration,
    },
}

/// Why a rig is quarantined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Why {
    /// An actor exited cleanly on its own, and the policy is `on-failure`.
    ExitedOnItsOwn,
    /// It restarted `max_restarts` times within the window already.
    TooManyRestarts,
}

/// The numbers of `[supervision]` the decisions take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestartPolicy {
    /// Restarts within `window` before a fault quarantines the rig.
    pub max_restarts: u32,
    /// How long a restart counts towards `max_restarts`.
    pub window: Duration,
    /// The first restart's wait, s (each next one twice as long, up to 64 times).
    pub backoff_s: f64,
}

impl RestartPolicy {
    /// The policy of an experiment's `[supervision]`.
    pub fn of(s: &Supervision) -> Self {
        Self {
            max_restarts: s.max_restarts,
            window: s.restart_window_s.duration(),
            backoff_s: s.backoff_s.get(),
        }
    }

    /// A rig actor with policy `restart` ended (`clean`: with exit status 0) at `now`.
    pub fn after_exit(
        &self,
        restart: Restart,
        clean: bool,
        history: &FaultHistory,
        now: Instant,
    ) -> Decision {
        match restart {
            Restart::Never => Decision::FailExperiment,
            Restart::OnFailure if clean => Decision::Quarantine(Why::ExitedOnItsOwn),
            Restart::OnFailure | Restart::Always => self.after_fault(history, now),
        }
    }

    /// A fault of the rig at `now` (an actor died or hung, or its self-test died without a
    /// verdict): a restart with its backoff, or a quarantine past the restart budget.
    pub fn after_fault(&self, history: &FaultHistory, now: Instant) -> Decision {
        if history.within(now, self.window) >= self.max_restarts as usize {
            return Decision::Quarantine(Why::TooManyRestarts);
        }
        let n = history.restarts + 1;
        let backoff = self.backoff_s * f64::from(1u32 << (n - 1).min(6));
        Decision::Restart {
            n,
            // Bounded: backoff_s is at most 60 s, so this is at most 3840 s.
            backoff: Duration::from_secs_f64(backoff),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const POLICY: RestartPolicy = RestartPolicy {
        max_restarts: 2,
        window: Duration::from_secs(60),
        backoff_s: 0.1,
    };

    /// A fake clock: `t0` plus whole seconds.
    fn at(t0: Instant, s: u64) -> Instant {
        t0 + Duration::from_secs(s)
    }

    /// Decides at `now` and, for a restart, records it as the event loop would.
    fn fault(h: &mut FaultHistory, now: Instant) -> Decision {
        let d = POLICY.after_fault(h, now);
        if let Decision::Restart { n, .. } = d {
            h.restarted(n, now, POLICY.window);
        }
        d
    }

    #[test]
    fn never_fails_the_experiment_and_on_failure_quarantines_a_clean_exit() {
        let h = FaultHistory::default();
        let now = Instant::now();
        assert_eq!(
            POLICY.after_exit(Restart::Never, false, &h, now),
            Decision::FailExperiment
        );
        assert_eq!(
            POLICY.after_exit(Restart::Never, true, &h, now),
            Decision::FailExperiment
        );
        assert_eq!(
            POLICY.after_exit(Restart::OnFailure, true, &h, now),
            Decision::Quarantine(Why::ExitedOnItsOwn)
        );
        for (restart, clean) in [
            (Restart::OnFailure, false),
            (Restart::Always, false),
            (Restart::Always, true),
        ] {
            assert!(
                matches!(
                    POLICY.after_exit(restart, clean, &h, now),
                    Decision::Restart { n: 1, .. }
                ),
                "{restart:?} clean {clean}"
            );
        }
    }

    #[test]
    fn each_restart_waits_twice_as_long_up_to_64_times_the_first() {
        let t0 = Instant::now();
        let mut h = FaultHistory::default();
        let wide = RestartPolicy {
            max_restarts: 100,
            ..POLICY
        };
        let mut waits = Vec::new();
        for k in 0..9 {
            let now = at(t0, k);
            let Decision::Restart { n, backoff } = wide.after_fault(&h, now) else {
                panic!("restart {k} quarantined");
            };
            assert_eq!(n, k as u32 + 1);
            h.restarted(n, now, wide.window);
            waits.push(backoff.as_millis());
        }
        assert_eq!(waits, [100, 200, 400, 800, 1600, 3200, 6400, 6400, 6400]);
        assert_eq!(h.restarts(), 9);
    }

    #[test]
    fn more_than_max_restarts_within_the_window_quarantines() {
        let t0 = Instant::now();
        let mut h = FaultHistory::default();
        assert!(matches!(
            fault(&mut h, at(t0, 0)),
            Decision::Restart { n: 1, .. }
        ));
        assert!(matches!(
            fault(&mut h, at(t0, 10)),
            Decision::Restart { n: 2, .. }
        ));
        assert_eq!(
            fault(&mut h, at(t0, 20)),
            Decision::Quarantine(Why::TooManyRestarts)
        );
        // The decision records nothing: deciding again says the same.
        assert_eq!(
            POLICY.after_fault(&h, at(t0, 20)),
            Decision::Quarantine(Why::TooManyRestarts)
        );
    }

    #[test]
    fn restarts_older_than_the_window_do_not_count() {
        let t0 = Instant::now();
        let mut h = FaultHistory::default();
        fault(&mut h, at(t0, 0));
        fault(&mut h, at(t0, 30));
        // 61 s after the first: only the second is within the window.
        assert!(matches!(
            fault(&mut h, at(t0, 61)),
            Decision::Restart { n: 3, .. }
        ));
        // Now the second (at 30 s) and the third (at 61 s) are within 60 s of 80 s.
        assert_eq!(
            POLICY.after_fault(&h, at(t0, 80)),
            Decision::Quarantine(Why::TooManyRestarts)
        );
        // Long after, the budget is whole again; the count of restarts goes on.
        assert!(matches!(
            fault(&mut h, at(t0, 500)),
            Decision::Restart { n: 4, .. }
        ));
    }

    #[test]
    fn a_zero_backoff_restarts_at_once_and_a_zero_budget_quarantines_at_once() {
        let h = FaultHistory::default();
        let now = Instant::now();
        let at_once = RestartPolicy {
            backoff_s: 0.0,
            ..POLICY
        };
        assert_eq!(
            at_once.after_fault(&h, now),
            Decision::Restart {
                n: 1,
                backoff: Duration::ZERO
            }
        );
        let none = RestartPolicy {
            max_restarts: 0,
            ..POLICY
        };
        assert_eq!(
            none.after_fault(&h, now),
            Decision::Quarantine(Why::TooManyRestarts)
        );
    }
}
