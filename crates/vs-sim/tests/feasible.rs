//! Windows that leave a desired feature `s*` outside make success by
//! measurement impossible: each episode says whether its window holds the
//! goal (`window_holds_goal` in episodes.csv), and the aggregate's rates are
//! over the feasible episodes, the infeasible ones counted apart.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use vs_sim::Scenario;
use vs_sim::bundled::source_path as bundled_path;
use vs_sim::campaign::{Campaign, CampaignMeta, RunOptions, Shard, window_holds_goal};

/// The campaigns' base: the paper's square at Z* = 0.5 m, so `s*` has its
/// corners at +-0.1 (normalized), on pixels u0 +- 80 at px = 800.
fn base() -> Scenario {
    Scenario::from_file(&bundled_path("free-a-reference"))
        .expect("bundled")
        .0
}

#[test]
fn a_window_holds_the_goal_where_the_servo_puts_it() {
    let b = base();
    // the whole image, and windows wider or narrower than the corners
    assert_eq!(window_holds_goal(&b, None, 0.0, 0.0), Ok(true));
    assert_eq!(window_holds_goal(&b, Some(0.12), 0.0, 0.0), Ok(true));
    assert_eq!(window_holds_goal(&b, Some(0.101), 0.0, 0.0), Ok(true));
    assert_eq!(window_holds_goal(&b, Some(0.099), 0.0, 0.0), Ok(false));
    // the servo puts s* on the pixels of its intrinsics model: a focal error
    // of 0.9 % moves the corners out by 0.72 px, 1.5 % by 1.2 px, 1 px of
    // principal point error a pair of them by 1 px (the window at 0.101 has
    // 0.8 px to spare)
    assert_eq!(window_holds_goal(&b, Some(0.101), 0.009, 0.0), Ok(true));
    assert_eq!(window_holds_goal(&b, Some(0.101), 0.015, 0.0), Ok(false));
    assert_eq!(window_holds_goal(&b, Some(0.101), 0.0, -1.0), Ok(false));
    assert_eq!(window_holds_goal(&b, Some(0.102), 0.0, -1.0), Ok(true));
}

/// A campaign whose windows are all narrower than `s*` and one whose windows
/// all hold it, mixed: the rows say which, the rates are over the feasible
/// episodes only, and the infeasible ones are counted per strategy and in
/// the markdown.
#[test]
fn infeasible_episodes_are_counted_apart() {
    let dir = std::env::temp_dir().join(format!("vs-sim-feasible-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch directory");
    let text = |half: &str| {
        format!(
            r#"
name = "feasible"
base = "{}"
episodes = 6
seed = 11
strategies = ["pose_pred_pose_corr", "drop"]
max_frames = 300
eps = 1e-3
[window]
probability = 1.0
half = {half}
[[compare]]
better = "pose_pred_pose_corr"
than = "drop"
"#,
            bundled_path("free-a-reference").display()
        )
    };
    let rows_of = |name: &str, half: &str| {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text(half)).expect("write");
        let c = Campaign::from_file(&path).expect("campaign");
        let rows = c
            .run(&RunOptions {
                threads: Some(1),
                shard: Shard::ALL,
                progress: false,
            })
            .expect("runs");
        (c, rows)
    };
    let (c, wide) = rows_of("wide", "[0.12, 0.16]");
    let (_, narrow) = rows_of("narrow", "[0.09, 0.095]");
    assert!(wide.iter().all(|r| r.window_holds_goal));
    assert!(narrow.iter().all(|r| !r.window_holds_goal));
    // none of the narrow ones converges: s* is out of view
    assert!(narrow.iter().all(|r| !r.converged), "{narrow:?}");
    // episodes 0-2 with wide windows, 3-5 with narrow ones
    let mut rows: Vec<_> = wide.iter().filter(|r| r.episode < 3).cloned().collect();
    rows.extend(narrow.iter().filter(|r| r.episode >= 3).cloned());
    let agg = CampaignMeta::of(&c, Shard::ALL).aggregate(&rows);
    assert_eq!((agg.episodes, agg.infeasible_episodes), (6, 3));
    for st in &agg.strategies {
        assert_eq!((st.success.n, st.infeasible.n), (3, 3), "{}", st.strategy);
        let feasible_successes = rows
            .iter()
            .filter(|r| r.strategy == st.strategy && r.window_holds_goal && r.success)
            .count();
        assert_eq!(st.success.successes, feasible_successes);
        assert_eq!(
            st.success_by_visible_t0.iter().map(|r| r.n).sum::<usize>(),
            3
        );
    }
    assert_eq!(agg.comparisons[0].pairs, 3);
    assert_eq!(agg.by_duration.iter().map(|b| b.episodes).sum::<usize>(), 3);
    let md = agg.to_markdown();
    assert!(
        md.contains("3 of them infeasible") && md.contains("### Infeasible windows"),
        "{md}"
    );
    // the column is in episodes.csv and reads back
    let csv = vs_sim::campaign::rows_to_csv(&rows).expect("csv");
    assert!(
        csv.lines()
            .next()
            .is_some_and(|h| h.contains(",window_holds_goal,"))
    );
    let file = dir.join("episodes.csv");
    std::fs::write(&file, &csv).expect("write");
    assert_eq!(vs_sim::campaign::read_rows(&file).expect("reads"), rows);
    let _ = std::fs::remove_dir_all(&dir);
}
