//! Throughput: S1 epochs and S0 trials per second, back to back, through the processes and in
//! one process. Unlike the latency paths, the clock runs over the whole loop: an S1 episode's
//! resets (`Open`) and everything between two requests count.

use std::path::Path;
use std::time::{Duration, Instant};

use crate::measure::RoundTrip;
use crate::options::warmup;
use crate::path::{Counts, WaitMode};
use crate::{BenchError, Context, s0, s1, s1_inprocess};

/// What is repeated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Work {
    /// An S1 epoch: one `Step` and its status (and the episode's `Open` when a finger is at
    /// its limit).
    S1Epochs,
    /// One whole S0 trial.
    S0Trials,
}

impl Work {
    /// The unit's name in tables: `S1 epochs`, `S0 trials`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::S1Epochs => "S1 epochs",
            Self::S0Trials => "S0 trials",
        }
    }
}

/// Where the work runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Through {
    /// Through the rig's `temper actor` processes, the learner waiting as the mode says.
    Processes(WaitMode),
    /// In this process, as plain calls ([`crate::s1_inprocess`] for S1).
    OneProcess,
}

impl Through {
    /// `processes, blocking` or `one process`.
    pub fn label(&self) -> String {
        match self {
            Self::Processes(m) => format!("processes, {}", m.label()),
            Self::OneProcess => "one process".into(),
        }
    }
}

/// One throughput measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ThroughputSpec {
    /// What is repeated.
    pub work: Work,
    /// Where it runs.
    pub through: Through,
    /// How many times (after an untimed warm-up of a tenth, 5 to 1000).
    pub count: usize,
}

/// One measurement's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Throughput {
    /// What was measured.
    pub spec: ThroughputSpec,
    /// Wall time of the `count` repetitions.
    pub wall: Duration,
}

impl Throughput {
    /// Repetitions per second.
    pub fn per_second(&self) -> f64 {
        self.spec.count as f64 / self.wall.as_secs_f64().max(1e-9)
    }
}

/// The throughput measurements of a run: S1 in one process always; with the `temper` binary,
/// S1 through the processes in each wait mode and S0 through them with a blocking learner
/// (the learner's default, `spin_us = 0`).
pub fn plan(counts: Counts, spin: Duration, with_temper: bool) -> Vec<ThroughputSpec> {
    let mut specs = vec![ThroughputSpec {
        work: Work::S1Epochs,
        through: Through::OneProcess,
        // Microseconds each: ten times as many, so the loop runs long enough to time.
        count: counts.epochs * 10,
    }];
    if with_temper {
        for mode in [
            WaitMode::BusyPoll,
            WaitMode::SpinThenBlock(spin),
            WaitMode::Blocking,
        ] {
            specs.push(ThroughputSpec {
                work: Work::S1Epochs,
                through: Through::Processes(mode),
                count: counts.epochs,
            });
        }
        specs.push(ThroughputSpec {
            work: Work::S0Trials,
            through: Through::Processes(WaitMode::Blocking),
            count: counts.trials.div_ceil(3),
        });
    }
    specs
}

/// Times `count` back-to-back repetitions of `rt` (prepare and round trip each) after the
/// warm-up, then finishes it.
pub fn time_loop(
    rt: &mut (impl RoundTrip + ?Sized),
    warmup: usize,
    count: usize,
) -> Result<Duration, BenchError> {
    let mut seq = 0u64;
    for _ in 0..warmup {
        seq += 1;
        rt.prepare(seq)?;
        rt.round_trip(seq)?;
    }
    let start = Instant::now();
    for _ in 0..count {
        seq += 1;
        rt.prepare(seq)?;
        rt.round_trip(seq)?;
    }
    let wall = start.elapsed();
    rt.finish()?;
    Ok(wall)
}

/// Runs one throughput measurement.
pub fn measure(
    spec: &ThroughputSpec,
    ctx: &Context,
    temper: Option<&Path>,
) -> Result<Throughput, BenchError> {
    let warm = warmup(spec.count);
    let need_temper = || {
        temper.ok_or_else(|| {
            BenchError::Option("throughput through processes needs the temper binary".into())
        })
    };
    let wall = match (spec.work, spec.through) {
        (Work::S1Epochs, Through::OneProcess) => {
            let mut service = s1_inprocess::service();
            time_loop(&mut s1_inprocess::epochs(&mut service), warm, spec.count)?
        }
        (Work::S1Epochs, Through::Processes(mode)) => {
            let name = format!("S1 epochs, {}", spec.through.label());
            s1::with_process_epochs(ctx, need_temper()?, mode, name, |rt| {
                time_loop(rt, warm, spec.count)
            })?
        }
        (Work::S0Trials, Through::Processes(mode)) => {
            let warm = warm.min(10);
            s0::with_process_trials(ctx, need_temper()?, mode, u64::MAX, |trials| {
                time_loop(trials, warm, spec.count)
            })?
        }
        (Work::S0Trials, Through::OneProcess) => {
            return Err(BenchError::Option(
                "S0 trials in one process are not built (see the report)".into(),
            ));
        }
    };
    Ok(Throughput { spec: *spec, wall })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plan_has_the_one_process_baseline_and_the_processes_with_temper() {
        let counts = Counts {
            small: 10,
            large: 10,
            trials: 9,
            epochs: 100,
        };
        let without = plan(counts, Duration::from_micros(50), false);
        assert_eq!(without.len(), 1);
        assert_eq!(without[0].through, Through::OneProcess);
        let with = plan(counts, Duration::from_micros(50), true);
        let s1: Vec<_> = with.iter().filter(|s| s.work == Work::S1Epochs).collect();
        assert_eq!(s1.len(), 4);
        assert!(
            with.iter()
                .any(|s| s.work == Work::S0Trials && s.count == 3)
        );
    }

    #[test]
    fn the_loop_runs_warmup_and_count_with_fresh_seqs() {
        struct Log(Vec<u64>, bool);
        impl RoundTrip for Log {
            fn round_trip(&mut self, seq: u64) -> Result<(), BenchError> {
                self.0.push(seq);
                Ok(())
            }
            fn finish(&mut self) -> Result<(), BenchError> {
                self.1 = true;
                Ok(())
            }
        }
        let mut log = Log(Vec::new(), false);
        time_loop(&mut log, 2, 3).unwrap();
        assert_eq!(log.0, [1, 2, 3, 4, 5]);
        assert!(log.1);
        let t = Throughput {
            spec: ThroughputSpec {
                work: Work::S1Epochs,
                through: Through::OneProcess,
                count: 500,
            },
            wall: Duration::from_millis(250),
        };
        assert!((t.per_second() - 2000.0).abs() < 1e-6);
    }
}
