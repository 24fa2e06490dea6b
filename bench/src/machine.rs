//! The machine a run measured: CPU model, cores, kernel, load, and where the processes ran.

use std::fmt;

/// What the results were measured on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Machine {
    /// The CPU model (`/proc/cpuinfo`).
    pub cpu: String,
    /// Logical cores on the machine.
    pub cores: usize,
    /// Cores this process may use (its affinity mask).
    pub usable_cores: usize,
    /// The kernel release.
    pub kernel: String,
    /// The 1-, 5- and 15-minute load averages at the start: other work shows in the tail.
    pub load: String,
    /// The CPUs the measuring process and its peer were pinned to; `None` = not pinned.
    pub pinned: Option<(usize, usize)>,
}

impl Machine {
    /// Reads it from /proc ("unknown" where unreadable); `pinned` is the run's placement.
    pub fn probe(pinned: Option<(usize, usize)>) -> Self {
        let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let read = |p: &str| {
            std::fs::read_to_string(p).map_or_else(|_| "unknown".to_owned(), |s| s.trim().into())
        };
        Self {
            cpu: cpu_model(&cpuinfo),
            cores: cpuinfo
                .lines()
                .filter(|l| l.split(':').next().is_some_and(|k| k.trim() == "processor"))
                .count(),
            usable_cores: crate::placement::allowed_cpus().len(),
            kernel: read("/proc/sys/kernel/osrelease"),
            load: read("/proc/loadavg")
                .split_whitespace()
                .take(3)
                .collect::<Vec<_>>()
                .join(" "),
            pinned,
        }
    }

    /// `pinned to cpus 0 and 1` or `not pinned`.
    pub fn placement(&self) -> String {
        match self.pinned {
            Some((a, b)) => format!("pinned: measuring process on cpu {a}, peer on cpu {b}"),
            None => "not pinned (the scheduler places both processes)".into(),
        }
    }
}

/// The first `model name` of a cpuinfo text.
fn cpu_model(cpuinfo: &str) -> String {
    cpuinfo
        .lines()
        .find_map(|l| l.strip_prefix("model name")?.split_once(':'))
        .map_or_else(|| "unknown".to_owned(), |(_, v)| v.trim().to_owned())
}

impl fmt::Display for Machine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}, {} logical cores ({} usable), Linux {}, load {} at the start, {}",
            self.cpu,
            self.cores,
            self.usable_cores,
            self.kernel,
            self.load,
            self.placement()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_cpu_model_from_cpuinfo() {
        let text = "processor\t: 0\nmodel name\t: AMD EPYC 7B13\nprocessor\t: 1\n";
        assert_eq!(cpu_model(text), "AMD EPYC 7B13");
        assert_eq!(cpu_model("processor : 0\n"), "unknown");
    }

    #[test]
    fn says_whether_the_processes_were_pinned() {
        let mut m = Machine::probe(None);
        assert!(m.to_string().contains("not pinned"));
        m.pinned = Some((0, 1));
        assert!(m.placement().contains("cpu 0") && m.placement().contains("cpu 1"));
    }
}
