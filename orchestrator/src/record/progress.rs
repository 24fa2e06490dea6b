//! What a running experiment shows: on a terminal, one progress bar for the stage and a status
//! line per rig (indicatif); otherwise (CI logs, `nohup`) one line per finished run and a
//! plain status line every few seconds.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::deployment::RunState;
use crate::record::runs::Planned;
use crate::supervision::rig_pool::{RigPool, RigState};
use crate::supervision::scheduler::Leases;

/// How often the plain status line is printed when stdout is not a terminal.
const PLAIN_EVERY: Duration = Duration::from_secs(10);

/// The stage's progress display.
pub struct Progress {
    total: usize,
    done: usize,
    records: u64,
    started: Instant,
    tty: Option<Bars>,
    last_plain: Instant,
}

struct Bars {
    multi: MultiProgress,
    main: ProgressBar,
    rigs: Vec<(String, ProgressBar)>,
}

impl Progress {
    /// A display for `total` runs: bars on a terminal, plain lines otherwise.
    pub fn new(total: usize) -> Self {
        let tty = std::io::stdout().is_terminal().then(|| {
            let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stdout());
            let main = multi.add(ProgressBar::new(total as u64));
            main.set_style(
                ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:40}] {pos}/{len} runs {msg} (eta {eta})",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            Bars {
                multi,
                main,
                rigs: Vec::new(),
            }
        });
        Self {
            total,
            done: 0,
            records: 0,
            started: Instant::now(),
            tty,
            last_plain: Instant::now(),
        }
    }

    /// One trial or episode journaled.
    pub fn record(&mut self) {
        self.records += 1;
        if let Some(b) = &self.tty {
            b.main.set_message(format!("· {} trials", self.records));
        }
    }

    /// Run number `n` finished on `rig`.
    pub fn finished(&mut self, n: usize, spec: &Planned, rig: &str) {
        self.done = n;
        let line = format!(
            "[{n}/{}] run {} ({}, seed {}) finished on {rig}",
            self.total,
            spec.run_id(),
            spec.setting(),
            spec.seed_index()
        );
        match &self.tty {
            Some(b) => {
                b.main.set_position(n as u64);
                b.main.println(line);
            }
            None => println!("{line}"),
        }
    }

    /// A notable event (a quarantine, a hung process), shown above the bars.
    pub fn note(&self, line: &str) {
        match &self.tty {
            Some(b) => b.main.println(format!("temper: {line}")),
            None => eprintln!("temper: {line}"),
        }
    }

    /// Shows each rig's state and lease.
    pub fn rigs(&mut self, pool: &RigPool, leases: &Leases, runs: &[RunState]) {
        let line = |rig: &str, state: RigState| match leases.on_rig(rig) {
            Some(l) => format!(
                "{rig}: {} {} ({} trials this lease)",
                state.name(),
                runs[l.run].spec.setting(),
                l.served
            ),
            None => format!("{rig}: {}", state.name()),
        };
        match &mut self.tty {
            Some(b) => {
                for (rig, state) in pool.states() {
                    let bar = match b.rigs.iter().find(|(r, _)| r == rig) {
                        Some((_, bar)) => bar.clone(),
                        None => {
                            let bar = b.multi.add(ProgressBar::new_spinner());
                            b.rigs.push((rig.to_string(), bar.clone()));
                            bar
                        }
                    };
                    bar.set_message(line(rig, state));
                    bar.tick();
                }
            }
            None if self.last_plain.elapsed() >= PLAIN_EVERY => {
                self.last_plain = Instant::now();
                let rigs: Vec<String> = pool.states().map(|(r, s)| line(r, s)).collect();
                println!(
                    "temper: {}/{} runs done, {} in flight, {} queued, {} trials, {:.0} s; {}",
                    self.done,
                    self.total,
                    leases.held(),
                    leases.waiting(),
                    self.records,
                    self.started.elapsed().as_secs_f64(),
                    rigs.join("; ")
                );
            }
            None => {}
        }
    }

    /// Clears the bars at the stage's end.
    pub fn done(&mut self) {
        if let Some(b) = self.tty.take() {
            for (_, bar) in &b.rigs {
                bar.finish_and_clear();
            }
            b.main.finish();
        }
    }
}
