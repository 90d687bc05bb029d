//! The `vs-sim` binary: see `vs-sim --help`.

fn main() {
    if let Err(e) = vs_sim::cli::try_main() {
        eprintln!("vs-sim: error: {e}");
        std::process::exit(2);
    }
}
