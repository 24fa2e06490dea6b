fn main() -> std::process::ExitCode {
    temper_orchestrator::cli::main()
}
