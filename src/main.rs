//! `temper`: the one binary. Its command line composes the orchestrator (`temper run`, …),
//! the latency bench (`temper bench`) and every actor (`temper actor <kind>`).

mod cli;
mod commands;

fn main() -> std::process::ExitCode {
    cli::main()
}
