//! `tracing` setup: quiet by default, `RUST_LOG` for more, one line per event on stderr.

use tracing_subscriber::EnvFilter;

/// Installs the global subscriber (once; later calls are no-ops). Also quiets iceoryx2's own
/// logger to errors unless `IOX2_LOG_LEVEL` says otherwise.
pub fn init() {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .try_init();
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
}
