//! Shared by the hostile-input tests (`hostile.rs`, `hostile_inputs.rs`):
//! paths as text, a command's stderr, a `vs-sim` run that is killed when it
//! hangs, and a signal to a child. Included with `#[path]` by the files that
//! use it, as `good.rs` is.

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The path as UTF-8 (the scratch directories are).
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf8")
}

/// A command's stderr, lossily decoded.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `vs-sim` with `args`, killed after `limit`: `None` when it had to be
/// killed (it hung).
pub fn vs_sim_within(args: &[&str], limit: Duration) -> Option<Output> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_vs-sim"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("vs-sim starts");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return Some(child.wait_with_output().expect("output"));
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Sends the signal `name` (`"INT"`, as Ctrl-C would, or `"TERM"`) to
/// `child`; whether `kill` succeeded.
pub fn signal(child: &Child, name: &str) -> bool {
    Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .is_ok_and(|st| st.success())
}
