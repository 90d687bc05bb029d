//! The `vs-sim` binary: see `vs-sim --help` (exit codes 0, 1, 2).

fn main() -> std::process::ExitCode {
    vs_sim::cli::main()
}
