//! The rig check's report: one line per check, then the verdict (PASS or FAIL), as plain text.

use std::fmt;

/// One check and how it went.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CheckStep {
    /// What was checked: `ping servo 1 (finger 1)`, `torque off (servos 1, 2)`.
    pub what: String,
    /// The servo it names, if one (the failing one, for a stage over several servos).
    pub servo: Option<u8>,
    /// Whether it passed.
    pub passed: bool,
    /// What was seen when it passed (may be empty), why it failed when it did not.
    pub detail: String,
}

/// The outcome of a rig check.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CheckReport {
    /// The bus's port.
    pub port: String,
    /// The first line: port, protocol, baud and servos.
    pub header: String,
    /// Each check, in the order it ran.
    pub steps: Vec<CheckStep>,
}

impl CheckReport {
    /// An empty report of the bus on `port`.
    pub fn new(port: &str, header: String) -> Self {
        Self {
            port: port.to_string(),
            header,
            steps: Vec::new(),
        }
    }

    /// Records a check that passed.
    pub fn pass(&mut self, what: impl Into<String>, servo: Option<u8>, seen: impl Into<String>) {
        self.steps.push(CheckStep {
            what: what.into(),
            servo,
            passed: true,
            detail: seen.into(),
        });
    }

    /// Records a check that failed, and why.
    pub fn fail(&mut self, what: impl Into<String>, servo: Option<u8>, why: impl fmt::Display) {
        self.steps.push(CheckStep {
            what: what.into(),
            servo,
            passed: false,
            detail: why.to_string(),
        });
    }

    /// PASS: at least one check ran and none failed.
    pub fn passed(&self) -> bool {
        !self.steps.is_empty() && self.steps.iter().all(|s| s.passed)
    }

    /// The failed checks.
    pub fn failures(&self) -> impl Iterator<Item = &CheckStep> {
        self.steps.iter().filter(|s| !s.passed)
    }

    /// The servos named by failed checks, each once, in order.
    pub fn failed_servos(&self) -> Vec<u8> {
        let mut ids = Vec::new();
        for id in self.failures().filter_map(|s| s.servo) {
            if !ids.contains(&id) {
                ids.push(id);
            }
        }
        ids
    }

    /// The report as plain text: the header, one line per check, the verdict.
    pub fn render(&self) -> String {
        self.to_string()
    }
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}", self.header)?;
        for s in &self.steps {
            let mark = if s.passed { "ok  " } else { "FAIL" };
            if s.detail.is_empty() {
                writeln!(f, "  {mark}  {}", s.what)?;
            } else {
                writeln!(f, "  {mark}  {}: {}", s.what, s.detail)?;
            }
        }
        let failed = self.failures().count();
        if self.passed() {
            writeln!(f, "PASS: {} checks ok", self.steps.len())
        } else {
            let servos = self.failed_servos();
            let named = match servos.as_slice() {
                [] => String::new(),
                [one] => format!(" (servo {one})"),
                many => {
                    let ids: Vec<String> = many.iter().map(u8::to_string).collect();
                    format!(" (servos {})", ids.join(", "))
                }
            };
            writeln!(
                f,
                "FAIL: {failed} of {} checks failed{named}",
                self.steps.len()
            )
        }
    }
}
