//! Bounds of the command line and of `merge` (docs/limits.md): a `--threads`
//! above the cap is refused before any thread is spawned, and a shard whose
//! `campaign.json` claims more episodes or bins than a campaign may have is
//! refused before its rows are read or anything is allocated for them.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use vs_sim::bundled::source_path as bundled_path;
use vs_sim::campaign::{Campaign, CampaignMeta, RunOptions, Shard, merge, write_outputs};

mod common;
use common::vs_sim;

/// 20,000 threads (which did not finish in 120 s on 2 cores) are refused at
/// once, naming `--threads` and the cap; nothing is written.
#[test]
fn threads_above_the_cap_are_refused() {
    let dir = common::scratch("bounds", "threads");
    let out = dir.join("c");
    let o = vs_sim([
        "campaign",
        "paper-conclusion",
        "--episodes",
        "2",
        "--threads",
        "20000",
        "--out",
        out.to_str().expect("utf-8"),
        "--quiet",
        "--no-figures",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("--threads") && err.contains("20000") && err.contains("256"),
        "{err}"
    );
    assert!(!out.exists(), "{out:?} was written");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A `campaign.json` claiming 10^12 episodes or 10^9 bins (which aborted on
/// allocation) is refused naming the file and the key.
#[test]
fn merge_bounds_what_campaign_json_claims() {
    let dir = common::scratch("bounds", "merge");
    let path = dir.join("mini.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"mini\"\nbase = {:?}\nepisodes = 2\nseed = 3\nstrategies = [\"pose_pred_pose_corr\"]\nmax_frames = 30\n",
            bundled_path("free-a-reference").display().to_string()
        ),
    )
    .unwrap();
    let c = Campaign::from_file(&path).unwrap();
    let rows = c
        .run(&RunOptions {
            threads: Some(1),
            shard: Shard::ALL,
            progress: false,
        })
        .unwrap();
    let shard = dir.join("shard");
    write_outputs(&shard, &CampaignMeta::of(&c, Shard::ALL), &rows, false).unwrap();
    assert!(merge(std::slice::from_ref(&shard)).is_ok());
    let meta_path = shard.join("campaign.json");
    let meta = std::fs::read_to_string(&meta_path).unwrap();
    let json: serde_json::Value = serde_json::from_str(&meta).unwrap();
    for (key, value) in [
        ("episodes", 1_000_000_000_000_u64),
        ("duration_bins", 1_000_000_000),
    ] {
        let mut bad = json.clone();
        bad[key] = serde_json::json!(value);
        std::fs::write(&meta_path, serde_json::to_string(&bad).unwrap()).unwrap();
        let err = merge(std::slice::from_ref(&shard))
            .expect_err(key)
            .to_string();
        assert!(
            err.contains("campaign.json") && err.contains(key),
            "{key}: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
