//! `temper rig check`: the self-test a lab runs on a real Dynamixel bus before an experiment
//! (and, for S1's IRB 140 over EGM, on its arm: [`check_egm`]).
//! It pings every configured servo, reads its present position and load, switches
//! the torque on, moves each servo a few degrees within its limits and back (arrived within a
//! tolerance, in time), and switches the torque off: at the end, and at once after the first
//! failure. Each check is one line of the report, which ends in PASS or FAIL.
//!
//! Why this order: pings and reads come before the torque goes on, so a missing, faulted or
//! out-of-limits servo is found before anything is energised; and each servo's goal is set to
//! where it already is before its torque goes on (a servo holding a stale goal would jump to it).
//! Every exchange is tried at most once more (`BusConfig::retries` ≤ 1), and the check stops at
//! the first failing stage: no retry storms.

use std::time::{Duration, Instant};

use temper_servo_bus::{BusClient, BusFault, Protocol};

mod config;
mod egm;
mod report;
mod source;
pub use config::{BusCheckConfig, CheckConfigError, CheckedServo, MAX_MOVE_TIMEOUT_S};
pub use egm::check_egm;
pub use report::{CheckReport, CheckStep};
pub use source::{BusFileError, arm_check_from, checks_from, parse_bus_file};

/// Runs the check on the bus of `cfg`; the report says PASS or FAIL, never panics.
pub fn check(cfg: &BusCheckConfig) -> CheckReport {
    let mut report = CheckReport::new(&cfg.bus.port, header(cfg));
    if let Err(e) = cfg.validate() {
        report.fail("configuration", None, e.to_string());
        return report;
    }
    match BusClient::open(&cfg.bus) {
        Ok(client) => check_with(client, cfg, report),
        Err(e) => {
            report.fail(format!("open {}", cfg.bus.port), None, e.to_string());
            report
        }
    }
}

/// Runs the check on an open client (for a port opened elsewhere).
pub fn check_on(client: BusClient, cfg: &BusCheckConfig) -> CheckReport {
    let mut report = CheckReport::new(&cfg.bus.port, header(cfg));
    if let Err(e) = cfg.validate() {
        report.fail("configuration", None, e.to_string());
        return report;
    }
    check_with(client, cfg, report)
}

fn header(cfg: &BusCheckConfig) -> String {
    let protocol = match cfg.bus.protocol {
        Protocol::V1 => "1.0",
        Protocol::V2 => "2.0",
    };
    format!(
        "rig check of {} (Protocol {protocol}, {} baud, servos {})",
        cfg.bus.port,
        cfg.bus.baud,
        list(&cfg.ids())
    )
}

/// Ids as `1, 2, 5`.
fn list(ids: &[u8]) -> String {
    ids.iter().map(u8::to_string).collect::<Vec<_>>().join(", ")
}

/// `servo 3 (elbow_roll)`.
fn label(s: &CheckedServo) -> String {
    if s.name.is_empty() {
        format!("servo {}", s.id)
    } else {
        format!("servo {} ({})", s.id, s.name)
    }
}

struct Run<'a> {
    client: BusClient,
    cfg: &'a BusCheckConfig,
    report: CheckReport,
    /// Servos that answered their ping: the ones whose torque can be read back.
    answered: Vec<u8>,
}

fn check_with(mut client: BusClient, cfg: &BusCheckConfig, report: CheckReport) -> CheckReport {
    for s in &cfg.servos {
        client.set_limits(s.id, s.limits[0], s.limits[1]);
    }
    let mut run = Run {
        client,
        cfg,
        report,
        answered: Vec::new(),
    };
    // Whatever happened, and even when nothing was switched on here (a driver may have left
    // it on), the bus is left with its torque off.
    let _ = run.stages();
    run.torque_off();
    run.report
}

/// A stage failed: the check stops there (the report has the line).
struct Stop;

/// Why a servo's move out or back failed.
#[derive(Debug, thiserror::Error)]
enum MoveError {
    /// The bus failed (the fault names what).
    #[error(transparent)]
    Bus(#[from] BusFault),
    /// The servo was not within the tolerance of its goal in time.
    #[error("servo {id} did not reach {goal} within {timeout_s} s: {how} {position} (load {load})")]
    Late {
        /// The servo.
        id: u8,
        /// Its goal, counts.
        goal: u16,
        /// The move's timeout, s.
        timeout_s: f64,
        /// `stuck at` (it never left) or `only got to`.
        how: &'static str,
        /// Where it was, counts.
        position: u16,
        /// Its load then, raw.
        load: u16,
    },
}

impl Run<'_> {
    fn stages(&mut self) -> Result<(), Stop> {
        let servos = &self.cfg.servos;
        for s in servos {
            match self.client.ping(s.id) {
                Ok(()) => {
                    self.answered.push(s.id);
                    self.report
                        .pass(format!("ping {}", label(s)), Some(s.id), "");
                }
                Err(f) => self
                    .report
                    .fail(format!("ping {}", label(s)), Some(s.id), f),
            }
        }
        self.stage_passed()?;
        let mut start = Vec::with_capacity(servos.len());
        for s in servos {
            let what = format!("read {}", label(s));
            let [min, max] = s.limits;
            match self.client.read_state(s.id) {
                Ok(st) if (min..=max).contains(&st.position) => {
                    let seen = format!("at {} counts, load {}", st.position, st.load);
                    self.report.pass(what, Some(s.id), seen);
                    start.push(st.position);
                }
                Ok(st) => self.report.fail(
                    what,
                    Some(s.id),
                    format!(
                        "servo {} is at {} counts, outside its limits [{min}, {max}]: move it \
                         inside by hand or correct the limits",
                        s.id, st.position
                    ),
                ),
                Err(f) => self.report.fail(what, Some(s.id), f),
            }
        }
        self.stage_passed()?;
        self.torque_on(&start)?;
        for (s, from) in servos.iter().zip(start) {
            self.excursion(s, from)?;
        }
        Ok(())
    }

    fn stage_passed(&self) -> Result<(), Stop> {
        if self.report.passed() {
            Ok(())
        } else {
            Err(Stop)
        }
    }

    /// Each servo's goal at its present position, then the torque of all on, read back.
    fn torque_on(&mut self, hold: &[u16]) -> Result<(), Stop> {
        let ids = self.cfg.ids();
        let what = format!("torque on (servos {})", list(&ids));
        for (id, goal) in ids.iter().zip(hold) {
            if let Err(f) = self.client.write_goal(*id, *goal) {
                self.report.fail(what, Some(*id), f);
                return Err(Stop);
            }
        }
        if let Err(f) = self.client.set_torque(&ids, true) {
            self.report.fail(what, None, f);
            return Err(Stop);
        }
        for id in &ids {
            let problem = match self.client.read_torque(*id) {
                Ok(true) => continue,
                Ok(false) => format!("servo {id}'s torque reads back off"),
                Err(f) => f.to_string(),
            };
            self.report.fail(what, Some(*id), problem);
            return Err(Stop);
        }
        let held = format!("holding {}", list_counts(hold));
        self.report.pass(what, None, held);
        Ok(())
    }

    /// Moves servo `s` `move_counts` out (up when its limits allow, else down) and back.
    fn excursion(&mut self, s: &CheckedServo, from: u16) -> Result<(), Stop> {
        let d = self.cfg.move_counts;
        let [min, max] = s.limits;
        let out = from
            .checked_add(d)
            .filter(|g| *g <= max)
            .or_else(|| from.checked_sub(d).filter(|g| *g >= min));
        let what = format!("move {}", label(s));
        let Some(out) = out else {
            let why = format!("no room for {d} counts from {from} within [{min}, {max}]");
            self.report.fail(what, Some(s.id), why);
            return Err(Stop);
        };
        let went = self
            .travel(s.id, from, out)
            .and_then(|()| self.travel(s.id, out, from));
        match went {
            Ok(()) => {
                let tol = self.cfg.tolerance_counts;
                let seen = format!("{from} → {out} → {from} within {tol} counts");
                self.report.pass(what, Some(s.id), seen);
                Ok(())
            }
            Err(why) => {
                self.report.fail(what, Some(s.id), why);
                Err(Stop)
            }
        }
    }

    /// Writes `goal` and polls until servo `id` is within the tolerance, or the time is up.
    fn travel(&mut self, id: u8, from: u16, goal: u16) -> Result<(), MoveError> {
        let c = self.cfg;
        self.client.write_goal(id, goal)?;
        let deadline = Instant::now() + c.move_timeout_s.duration();
        loop {
            let st = self.client.read_state(id)?;
            if st.position.abs_diff(goal) <= c.tolerance_counts {
                return Ok(());
            }
            if Instant::now() >= deadline {
                let how = if st.position.abs_diff(from) <= c.tolerance_counts {
                    "stuck at"
                } else {
                    "only got to"
                };
                return Err(MoveError::Late {
                    id,
                    goal,
                    timeout_s: c.move_timeout_s.get(),
                    how,
                    position: st.position,
                    load: st.load,
                });
            }
            std::thread::sleep(Duration::from_millis(c.poll_ms));
        }
    }

    /// Torque off for every configured servo, read back from those that answered.
    fn torque_off(&mut self) {
        let ids = self.cfg.ids();
        let what = format!("torque off (servos {})", list(&ids));
        if let Err(f) = self.client.set_torque(&ids, false) {
            self.report.fail(what, None, f);
            return;
        }
        let answered = std::mem::take(&mut self.answered);
        for id in &answered {
            let problem = match self.client.read_torque(*id) {
                Ok(false) => continue,
                Ok(true) => format!("servo {id}'s torque still reads back on"),
                Err(f) => format!("servo {id}'s torque could not be read back: {f}"),
            };
            self.report.fail(what, Some(*id), problem);
            return;
        }
        let unread: Vec<u8> = ids.into_iter().filter(|i| !answered.contains(i)).collect();
        let seen = match (answered.is_empty(), unread.is_empty()) {
            (_, true) => format!("read back off from servos {}", list(&answered)),
            (true, false) => "sent; no servo answered to read it back".to_string(),
            (false, false) => format!(
                "read back off from servos {}; not from {} (no answer to the ping)",
                list(&answered),
                list(&unread)
            ),
        };
        self.report.pass(what, None, seen);
    }
}

fn list_counts(counts: &[u16]) -> String {
    counts
        .iter()
        .map(u16::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests;
