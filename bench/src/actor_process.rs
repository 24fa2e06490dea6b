//! A `temper actor …` process of a rig under test, in the run's domain: temper's hops run
//! through the same actors an experiment starts.

use std::os::unix::process::CommandExt as _;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use temper_protocol::control::ActorKind;

use crate::BenchError;

/// A `temper actor …` process; stopped with SIGTERM (then SIGKILL) and reaped when dropped.
pub struct ActorProcess {
    child: Child,
}

impl ActorProcess {
    /// Starts `temper actor <kind> --domain <domain> --rig <rig> --spin-us <spin>
    /// [--config <json>]`, its stdout discarded and its stderr shared with ours.
    pub fn spawn(
        temper: &Path,
        kind: ActorKind,
        domain: &str,
        rig: &str,
        config: Option<&str>,
        spin: Duration,
        cpu: Option<usize>,
    ) -> Result<Self, BenchError> {
        let mut cmd = Command::new(temper);
        let spin_us = spin.as_micros().to_string();
        cmd.args(["actor", kind.name(), "--domain", domain, "--rig", rig])
            .args(["--spin-us", &spin_us])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit());
        if let Some(c) = config {
            cmd.args(["--config", c]);
        }
        if let Some(cpu) = cpu {
            let set = crate::placement::cpu_set(cpu)?;
            // SAFETY: between fork and exec the closure only calls sched_setaffinity(2), which
            // is async-signal-safe, on a set built before the fork.
            unsafe {
                cmd.pre_exec(move || temper_runtime::placement::apply(&set));
            }
        }
        let child = cmd.spawn().map_err(BenchError::io(format!(
            "starting {} actor {kind}",
            temper.display()
        )))?;
        Ok(Self { child })
    }

    /// Its process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }
}

impl Drop for ActorProcess {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            if let Ok(pid) = i32::try_from(self.child.id()) {
                // SAFETY: kill(2) with our own child's pid and a signal number.
                unsafe { libc::kill(pid, libc::SIGTERM) };
            }
            let start = Instant::now();
            while let Ok(None) = self.child.try_wait() {
                if start.elapsed() > Duration::from_secs(3) {
                    let _ = self.child.kill();
                    break;
                }
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        let _ = self.child.wait();
    }
}
