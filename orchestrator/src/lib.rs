//! The temper orchestrator: CLI, supervision, rig pool, scheduler, journal, reports.
pub mod cli {
    pub fn main() -> std::process::ExitCode {
        std::process::ExitCode::SUCCESS
    }
}
