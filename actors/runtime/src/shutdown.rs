//! Clean shutdown: SIGINT/SIGTERM set a flag that every wait of the runtime checks.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use crate::RuntimeError;

/// The environment variable in which an orchestrator passes its pid to its children.
pub const PARENT_PID_ENV: &str = "TEMPER_PARENT_PID";

static PROCESS_FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Set once SIGINT or SIGTERM arrived.
#[derive(Debug, Clone)]
pub struct Shutdown(Arc<AtomicBool>);

impl Shutdown {
    /// Installs the SIGINT and SIGTERM handlers and asks the kernel to send SIGTERM when the
    /// parent process dies, so an actor never outlives its orchestrator.
    /// Installing twice returns the same process-wide flag.
    pub fn install() -> Result<Self, RuntimeError> {
        if let Some(flag) = PROCESS_FLAG.get() {
            return Ok(Self(Arc::clone(flag)));
        }
        let flag = Arc::new(AtomicBool::new(false));
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(sig, Arc::clone(&flag))
                .map_err(|e| RuntimeError::Config(format!("cannot install signal handler: {e}")))?;
        }
        // SAFETY: prctl(PR_SET_PDEATHSIG) takes plain integers and has no memory effects.
        unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) };
        // A parent that died before the prctl above sends no signal: compare with the pid the
        // orchestrator put in our environment.
        if let Some(parent) = std::env::var(PARENT_PID_ENV)
            .ok()
            .and_then(|p| p.parse::<i32>().ok())
        {
            // SAFETY: getppid() has no preconditions.
            if unsafe { libc::getppid() } != parent {
                flag.store(true, Ordering::Relaxed);
            }
        }
        Ok(Self(Arc::clone(PROCESS_FLAG.get_or_init(|| flag))))
    }

    /// True when this process installed the handlers and a termination signal arrived. An
    /// actor that fails while this holds was stopped, not broken (a signal can interrupt its
    /// start-up anywhere).
    pub fn signalled() -> bool {
        PROCESS_FLAG
            .get()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// A flag that no signal sets (for tests and embedded use).
    pub fn never() -> Self {
        Self(Arc::new(AtomicBool::new(false)))
    }

    /// True once a termination was requested.
    pub fn requested(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// Requests shutdown from inside the process.
    pub fn request(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
}
