//! `tracing` setup: quiet by default, `RUST_LOG` for more, one line per event on stderr.

use tracing_subscriber::layer::{Layer, SubscriberExt};
use tracing_subscriber::util::SubscriberInitExt;
use tracing_subscriber::{EnvFilter, Registry};

/// Warnings and errors, but zenoh's only when they are errors: its warnings are about
/// settings temper makes on purpose (no gossip scouting between regions).
pub const DEFAULT_FILTER: &str = "warn,zenoh=error,zenoh_transport=error";

/// Installs the global subscriber (once; later calls are no-ops). Also quiets iceoryx2's own
/// logger to errors unless `IOX2_LOG_LEVEL` says otherwise.
pub fn init() {
    init_with(tracing_subscriber::layer::Identity::new());
}

/// [`init`], with `extra` beside the printing layer: it sees events by its own filter, not
/// the printed one (the binary taps zenoh's transport refusals this way).
pub fn init_with<L: Layer<Registry> + Send + Sync + 'static>(extra: L) {
    let filter =
        EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(DEFAULT_FILTER));
    let print = tracing_subscriber::fmt::layer()
        .with_writer(std::io::stderr)
        .with_target(false)
        .with_filter(filter);
    let _ = tracing_subscriber::registry()
        .with(extra)
        .with(print)
        .try_init();
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
}
