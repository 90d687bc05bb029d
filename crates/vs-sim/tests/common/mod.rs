//! Shared by the tests that run the `vs-sim` binary: a scratch directory
//! per test and the binary itself. Each test file is its own crate and
//! includes this module (`mod common;`); the minimal scenario is in
//! `good.rs`, included by the files that use it.

use std::ffi::OsStr;
use std::path::PathBuf;
use std::process::{Command, Output};

/// A fresh, empty directory for the test `name` of the file `suite`:
/// `<temp>/vs-sim-<suite>-<pid>-<name>`, an older one of that name removed
/// (the process id keeps concurrent runs of the suite apart).
pub fn scratch(suite: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vs-sim-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    dir
}

/// Runs the `vs-sim` binary built for these tests with `args`, to its end
/// (status, stdout and stderr).
pub fn vs_sim<I>(args: I) -> Output
where
    I: IntoIterator,
    I::Item: AsRef<OsStr>,
{
    Command::new(env!("CARGO_BIN_EXE_vs-sim"))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("vs-sim does not start: {e}"))
}
