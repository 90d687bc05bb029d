//! The command line's promises (docs/limits.md): nothing outside `--out` is
//! touched, no directory is removed unless this program wrote it, every input
//! is validated before anything is written, and a failed command leaves the
//! older outputs intact. The inputs are the reproducers of the failures these
//! promises fix.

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

/// Every file under `dir` (relative path, content), sorted.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).expect("prefix").to_path_buf();
                out.push((rel, std::fs::read(&p).unwrap_or_default()));
            }
        }
    }
    out.sort();
    out
}

/// A root holding `keep/` (files beside `--out`), `out/` with an older run
/// `old` and a file, and the scenario file.
fn layout(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let root = common::scratch("safety", name);
    std::fs::create_dir_all(root.join("keep/sub")).expect("mkdir");
    std::fs::write(root.join("keep/a.txt"), "precious").expect("write");
    std::fs::write(root.join("keep/sub/b.txt"), "precious too").expect("write");
    let out = root.join("out");
    std::fs::create_dir_all(&out).expect("mkdir");
    std::fs::write(out.join("older-result.txt"), "older").expect("write");
    let file = root.join("scn.toml");
    std::fs::write(&file, GOOD).expect("write");
    (root, out, file)
}

/// The run names that deleted or wrote outside `--out` are refused with the
/// file and the key, and the whole tree (inside and outside `--out`) is
/// unchanged.
#[test]
fn unsafe_run_names_are_refused_and_touch_nothing() {
    let victim = common::scratch("safety", "victim");
    std::fs::write(victim.join("data.txt"), "someone's data").expect("write");
    let names = [
        victim.to_str().expect("utf8").to_string(),
        "..".to_string(),
        String::new(),
        ".".to_string(),
        "../escaped".to_string(),
        "../keep".to_string(),
        "a/b".to_string(),
    ];
    for (i, name) in names.iter().enumerate() {
        let (root, out, file) = layout(&format!("name{i}"));
        let text = format!("name = {name:?}\n{GOOD}");
        std::fs::write(&file, &text).expect("write");
        let before = snapshot(&root);
        let victim_before = snapshot(&victim);
        let o = vs_sim(&["run", s(&file), "--out", s(&out), "--quiet"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "name {name:?} accepted");
        assert!(
            err.contains("scn.toml") && err.contains("`name`"),
            "name {name:?}: {err}"
        );
        assert_eq!(snapshot(&root), before, "name {name:?} changed the tree");
        assert_eq!(snapshot(&victim), victim_before, "name {name:?}");
        // `check` refuses what `run` refuses
        let o = vs_sim(&["check", s(&file), "--quiet"]);
        assert!(!o.status.success(), "check accepted name {name:?}");
        let _ = std::fs::remove_dir_all(&root);
    }
    // a file stem that is not a safe name (no `name` key) is refused too
    let root = common::scratch("safety", "stem");
    let file = root.join(".hidden.toml");
    std::fs::write(&file, GOOD).expect("write");
    let o = vs_sim(&["check", s(&file)]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("name"));
    let _ = std::fs::remove_dir_all(&root);
    let _ = std::fs::remove_dir_all(&victim);
}

/// A directory of the run's name that vs-sim did not write is not replaced;
/// one it wrote is; the older results beside it stay.
#[test]
fn only_directories_written_by_vs_sim_are_replaced() {
    let (root, out, file) = layout("replace");
    std::fs::create_dir_all(out.join("scn")).expect("mkdir");
    std::fs::write(out.join("scn/mine.txt"), "not vs-sim's").expect("write");
    let before = snapshot(&root);
    let o = vs_sim(&["run", s(&file), "--out", s(&out), "--quiet", "--no-figures"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("not written by vs-sim"), "{err}");
    assert_eq!(snapshot(&root), before);

    std::fs::remove_dir_all(out.join("scn")).expect("rm");
    for _ in 0..2 {
        let o = vs_sim(&["run", s(&file), "--out", s(&out), "--quiet", "--no-figures"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert!(out.join("scn/log.csv").is_file());
    assert_eq!(
        std::fs::read_to_string(out.join("older-result.txt")).expect("read"),
        "older"
    );
    assert_eq!(snapshot(&root.join("keep")).len(), 2);
    // no temporary directory is left behind: the only hidden file is the
    // suite's marker, which lets a later suite replace its summary and index
    let hidden: Vec<_> = std::fs::read_dir(&out)
        .expect("read")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert_eq!(hidden, [".vs-sim-suite"], "{hidden:?}");
    let _ = std::fs::remove_dir_all(&root);
}
