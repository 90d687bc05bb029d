//! The `vs-sim` binary: see `vs-sim --help` (exit codes 0, 1, 2).

fn main() {
    match vs_sim::cli::try_main() {
        Ok(verdict) => std::process::exit(verdict.code()),
        Err(e) => {
            eprintln!("vs-sim: error: {e}");
            std::process::exit(2);
        }
    }
}
