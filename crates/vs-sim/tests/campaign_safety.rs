//! Campaign outputs cannot be mixed or destroyed: `merge` compares the whole
//! resolved definition, refuses to write onto one of its inputs, and a
//! campaign writes every file through a temporary one.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use vs_sim::bundled::source_path as bundled_path;
use vs_sim::campaign::{Campaign, CampaignMeta, RunOptions, Shard, merge, write_outputs};

mod common;
use common::vs_sim;

fn text(max_frames: usize) -> String {
    format!(
        "name = \"mini\"\nbase = {:?}\nepisodes = 2\nseed = 3\nstrategies = [\"pose_pred_pose_corr\"]\nmax_frames = {max_frames}\n",
        bundled_path("free-a-reference").display().to_string()
    )
}

fn shard_dir(dir: &Path, file: &str, max_frames: usize, index: usize) -> PathBuf {
    let path = dir.join(file);
    std::fs::write(&path, text(max_frames)).expect("write");
    let c = Campaign::from_file(&path).expect("campaign");
    let shard = Shard { index, count: 2 };
    let rows = c
        .run(&RunOptions {
            threads: Some(1),
            shard,
            progress: false,
        })
        .expect("runs");
    let out = dir.join(format!("{file}-{index}"));
    write_outputs(&out, &CampaignMeta::of(&c, shard), &rows, false).expect("writes");
    out
}

/// Shards of campaigns that differ only in `max_frames` (not in anything the
/// older check compared) are refused by the definition hash.
#[test]
fn merge_compares_the_whole_definition() {
    let dir = common::scratch("csafety", "definition");
    let a = shard_dir(&dir, "a.toml", 50, 1);
    let b = shard_dir(&dir, "b.toml", 60, 2);
    let err = merge(&[a.clone(), b]).expect_err("differ").to_string();
    assert!(
        err.contains("`definition`") && err.contains("campaign.json"),
        "{err}"
    );
    let b_same = shard_dir(&dir, "c.toml", 50, 2);
    assert!(merge(&[a, b_same]).is_ok());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `merge --out` onto one of its inputs is refused and the input unchanged;
/// no temporary file is left in a campaign directory.
#[test]
fn merge_out_onto_an_input_is_refused() {
    let dir = common::scratch("csafety", "onto");
    let a = shard_dir(&dir, "a.toml", 50, 1);
    let b = shard_dir(&dir, "a.toml", 50, 2);
    let before = std::fs::read(a.join("episodes.csv")).expect("read");
    for target in [a.clone(), a.join(".")] {
        let o = vs_sim([
            "merge".as_ref(),
            a.as_os_str(),
            b.join("episodes.csv").as_os_str(),
            "--quiet".as_ref(),
            "--no-figures".as_ref(),
            "--out".as_ref(),
            target.as_os_str(),
        ]);
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("--out") && err.contains("this input's directory"),
            "{err}"
        );
    }
    assert_eq!(std::fs::read(a.join("episodes.csv")).expect("read"), before);
    let names: Vec<String> = std::fs::read_dir(&a)
        .expect("read")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.contains(".tmp-")),
        "temporary files left: {names:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
