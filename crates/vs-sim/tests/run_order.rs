//! `vs-sim run A B` validates every scenario before it writes anything: with
//! B invalid, A's older results are left as they were (A is not run), and the
//! error names B's file and the key at fault.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::path::{Path, PathBuf};

mod common;
#[path = "common/good.rs"]
mod good;
use common::vs_sim;
use good::GOOD;

fn s(p: &Path) -> &str {
    p.to_str().expect("utf8")
}

/// Every file under `dir` with its content, sorted.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.clone(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn an_invalid_second_scenario_stops_the_first_from_writing() {
    let root = common::scratch("run-order", "second-invalid");
    let a = root.join("a.toml");
    std::fs::write(&a, GOOD).unwrap();
    let out = root.join("out");
    // A's older results
    let first = vs_sim(&["run", s(&a), "--out", s(&out), "--no-figures", "--quiet"]);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let before = snapshot(&out);
    assert!(before.iter().any(|(p, _)| p.ends_with("a/log.csv")));
    // B: an inverted pixel window, and a bad correction, each in turn
    for (bad, key) in [
        (
            format!(
                "{GOOD}[visibility]\nwindow = {{ u_min = 400.0, v_min = 0.0, u_max = 200.0, v_max = 480.0 }}\n"
            ),
            "visibility.window",
        ),
        (
            GOOD.replace("correction = \"image\"", "correction = \"imaeg\""),
            "correction",
        ),
    ] {
        let b = root.join("b.toml");
        std::fs::write(&b, bad).unwrap();
        let o = vs_sim(&[
            "run",
            s(&a),
            s(&b),
            "--out",
            s(&out),
            "--no-figures",
            "--quiet",
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{err}");
        assert!(err.contains("b.toml") && err.contains(key), "{err}");
        assert_eq!(snapshot(&out), before, "A's older results changed: {err}");
    }
    let _ = std::fs::remove_dir_all(&root);
}
