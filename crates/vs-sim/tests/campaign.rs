//! Comparison campaigns: determinism across threads and shards, an aggregate
//! that matches its rows, paired episodes, draws inside their ranges, bad
//! input, and the `campaign` / `merge` subcommands.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use vs_sim::campaign::{
    Campaign, CampaignMeta, CampaignSpec, EpisodeRow, RunOptions, Shard, merge, read_rows,
    rows_to_csv, sample_episode, write_outputs,
};
use vs_sim::{SimError, bundled::source_path as bundled_path};

mod common;
use common::vs_sim;

/// A tiny campaign: every strategy, 24 episodes of at most 600 frames, with
/// windows, full occlusions of 0 to 4 s, noise and calibration errors, so that
/// some runs succeed and some fail.
fn tiny_text(episodes: usize) -> String {
    let base = bundled_path("free-a-reference");
    format!(
        r#"
name = "tiny"
base = "{}"
episodes = {episodes}
seed = 7
strategies = ["image_pred_image_corr", "image_pred_pose_corr", "pose_pred_image_corr",
              "pose_pred_pose_corr", "pose_pred_vvs_corr", "drop", "weight"]
max_frames = 600
eps = 1e-3
duration_bins = 4
[pose]
c_m_o_min = [-0.12, -0.085, 1.0, -0.45, 0.24, -0.05]
c_m_o_max = [-0.022, 0.015, 1.3, -0.25, 0.44, 0.15]
[model]
translation = [0.0, 0.8]
rotation = [0.0, 0.8]
[window]
probability = 0.5
half = [0.10, 0.16]
[occlusion]
probability = 0.75
start = [0.5, 2.0]
duration = [0.0, 4.0]
[noise]
pixel_sigma = [0.0, 0.1]
velocity_sigma = [0.0, 0.001]
focal_relative = [-0.01, 0.01]
principal_point_px = [-1.0, 1.0]
[[compare]]
better = "pose_pred_pose_corr"
than = "pose_pred_image_corr"
[[compare]]
better = "pose_pred_pose_corr"
than = "drop"
subset = "below_3"
"#,
        base.display()
    )
}

fn tiny(dir: &Path, episodes: usize) -> PathBuf {
    let path = dir.join("tiny.toml");
    std::fs::write(&path, tiny_text(episodes)).expect("write");
    path
}

fn run(c: &Campaign, threads: usize, shard: Shard) -> Vec<EpisodeRow> {
    c.run(&RunOptions {
        threads: Some(threads),
        shard,
        progress: false,
    })
    .expect("runs")
}

#[test]
fn rows_do_not_depend_on_threads_or_shards() {
    let dir = common::scratch("campaign", "determinism");
    let c = Campaign::from_file(&tiny(&dir, 16)).expect("campaign");
    let one = rows_to_csv(&run(&c, 1, Shard::ALL)).expect("csv");
    let two = rows_to_csv(&run(&c, 2, Shard::ALL)).expect("csv");
    assert_eq!(one, two, "1 and 2 threads give different rows");
    assert_eq!(
        one.lines().count(),
        1 + 16 * 7,
        "header + one row per episode and strategy"
    );
    // two shards, each written to its own directory, then merged
    let mut inputs = Vec::new();
    for i in 1..=2 {
        let shard = Shard { index: i, count: 2 };
        let rows = run(&c, 2, shard);
        let out = dir.join(format!("shard-{i}"));
        write_outputs(&out, &CampaignMeta::of(&c, shard), &rows, false).expect("writes");
        inputs.push(out);
    }
    // the episodes.csv path works as well as the directory
    inputs[1] = inputs[1].join("episodes.csv");
    let (meta, merged) = merge(&inputs).expect("merges");
    assert_eq!(meta.shard, [1, 1]);
    assert_eq!(
        rows_to_csv(&merged).expect("csv"),
        one,
        "merged shards differ from one run"
    );
    // a CSV read back gives the same bits
    let whole = dir.join("whole");
    write_outputs(
        &whole,
        &CampaignMeta::of(&c, Shard::ALL),
        &run(&c, 2, Shard::ALL),
        false,
    )
    .expect("writes");
    let back = read_rows(&whole.join("episodes.csv")).expect("reads");
    assert_eq!(rows_to_csv(&back).expect("csv"), one);
}

#[test]
fn merge_refuses_missing_and_duplicated_shards() {
    let dir = common::scratch("campaign", "merge-bad");
    let c = Campaign::from_file(&tiny(&dir, 6)).expect("campaign");
    let shard = Shard { index: 1, count: 3 };
    let out = dir.join("s1");
    write_outputs(
        &out,
        &CampaignMeta::of(&c, shard),
        &run(&c, 1, shard),
        false,
    )
    .expect("writes");
    let err = merge(std::slice::from_ref(&out))
        .expect_err("a shard is missing")
        .to_string();
    assert!(err.contains("4 of 6 episodes are missing"), "{err}");
    let err = merge(&[out.clone(), out.clone()])
        .expect_err("duplicated")
        .to_string();
    assert!(err.contains("more than one input"), "{err}");
    // a shard of another campaign (another seed) is refused by name
    let other = dir.join("other.toml");
    std::fs::write(&other, tiny_text(6).replace("seed = 7", "seed = 8")).expect("write");
    let c2 = Campaign::from_file(&other).expect("campaign");
    let s2 = Shard { index: 2, count: 3 };
    let out2 = dir.join("s2");
    write_outputs(&out2, &CampaignMeta::of(&c2, s2), &run(&c2, 1, s2), false).expect("writes");
    let err = merge(&[out, out2]).expect_err("other seed").to_string();
    assert!(
        err.contains("`seed`") && err.contains("campaign.json"),
        "{err}"
    );
}

/// Structural equality of two JSON values, numbers within 2 ulps: serde_json
/// without its `float_roundtrip` feature parses a float to within 1 ulp, not
/// always to the exact value that was written.
fn same_json(a: &serde_json::Value, b: &serde_json::Value, at: &str) {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().expect("f64"), y.as_f64().expect("f64"));
            assert!(
                (x - y).abs() <= 2.0 * f64::EPSILON * x.abs().max(y.abs()),
                "{at}: {x} vs {y}"
            );
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                same_json(p, q, &format!("{at}[{i}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{at}"
            );
            for (k, p) in x {
                same_json(p, &y[k], &format!("{at}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[test]
fn aggregate_matches_its_rows() {
    let dir = common::scratch("campaign", "aggregate");
    let c = Campaign::from_file(&tiny(&dir, 24)).expect("campaign");
    let rows = run(&c, 2, Shard::ALL);
    let out = dir.join("out");
    let agg = write_outputs(&out, &CampaignMeta::of(&c, Shard::ALL), &rows, true).expect("writes");
    for f in [
        "episodes.csv",
        "campaign.json",
        "aggregate.json",
        "aggregate.md",
        "success_vs_occlusion.svg",
        "success_vs_occlusion.png",
        "final_error.svg",
        "final_error.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // the campaign is not trivial: some runs succeed, some fail
    let successes = rows.iter().filter(|r| r.success).count();
    assert!(
        successes > 0 && successes < rows.len(),
        "{successes} of {}",
        rows.len()
    );
    assert_eq!(agg.episodes, 24);
    assert_eq!(agg.strategies.len(), 7);
    for st in &agg.strategies {
        let mine: Vec<&EpisodeRow> = rows.iter().filter(|r| r.strategy == st.strategy).collect();
        assert_eq!(st.success.n, 24);
        assert_eq!(
            st.success.successes,
            mine.iter().filter(|r| r.success).count()
        );
        assert_eq!(st.converged, mine.iter().filter(|r| r.converged).count());
        let below: Vec<_> = mine.iter().filter(|r| r.frames_below_3 > 0).collect();
        assert_eq!(st.success_below_3.n, below.len());
        assert_eq!(
            st.success_below_3.successes,
            below.iter().filter(|r| r.success).count()
        );
        assert_eq!(st.success_below_3.n + st.success_at_least_3.n, 24);
        let lo = st.success.ci95[0];
        let hi = st.success.ci95[1];
        assert!(lo <= st.success.rate && st.success.rate <= hi);
        // medians recomputed by hand (finite pose errors: no run here fails to start)
        let pose: Vec<f64> = mine.iter().map(|r| r.final_pose_error_m).collect();
        assert!(pose.iter().all(|v| v.is_finite()));
        let m = st.final_pose_error_m.median.expect("non-empty");
        assert!(
            (m - median(pose)).abs() <= 1e-15 * m.abs(),
            "{}",
            st.strategy
        );
        let conv: Vec<f64> = mine
            .iter()
            .filter_map(|r| r.frames_to_converge.map(|f| f as f64))
            .collect();
        assert_eq!(st.frames_to_converge.n, conv.len());
        if !conv.is_empty() {
            let m = st.frames_to_converge.median.expect("non-empty");
            assert!((m - median(conv)).abs() < 1e-9);
        }
        let rmse: Vec<f64> = mine.iter().filter_map(|r| r.outage_rmse_px).collect();
        assert_eq!(st.outage_rmse_px.n, rmse.len());
    }
    // every episode is in exactly one duration bin
    let total: usize = agg.by_duration.iter().map(|b| b.episodes).sum();
    assert_eq!(total, 24);
    for (si, st) in agg.strategies.iter().enumerate() {
        let s: usize = agg.by_duration.iter().map(|b| b.rates[si].successes).sum();
        assert_eq!(s, st.success.successes, "{}", st.strategy);
    }
    // the comparisons count the discordant pairs of the rows
    let c0 = &agg.comparisons[0];
    let by_episode = |s: &str| -> Vec<bool> {
        rows.iter()
            .filter(|r| r.strategy == s)
            .map(|r| r.success)
            .collect()
    };
    let (a, b) = (
        by_episode("pose_pred_pose_corr"),
        by_episode("pose_pred_image_corr"),
    );
    let only_a = a.iter().zip(&b).filter(|(x, y)| **x && !**y).count();
    let only_b = a.iter().zip(&b).filter(|(x, y)| !**x && **y).count();
    assert_eq!(
        (c0.pairs, c0.only_better, c0.only_than),
        (24, only_a, only_b)
    );
    // DROP stops at its first frame with fewer than 3 measured points
    for r in rows
        .iter()
        .filter(|r| r.strategy == "drop" && r.frames_below_3 > 0)
    {
        assert_eq!(r.outcome, "too_few_features");
        assert_eq!(r.frames_below_3, 1);
        assert!(!r.success);
    }
    // the JSON written is the aggregate returned, and merge recomputes it
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("aggregate.json")).expect("read"))
            .expect("json");
    same_json(
        &json,
        &serde_json::to_value(&agg).expect("value"),
        "aggregate.json",
    );
    let (meta, merged) = merge(std::slice::from_ref(&out)).expect("merges");
    assert_eq!(
        serde_json::to_value(meta.aggregate(&merged)).expect("value"),
        serde_json::to_value(&agg).expect("value")
    );
    let md = std::fs::read_to_string(out.join("aggregate.md")).expect("read");
    assert!(md.contains("| pose_pred_vvs_corr | 24 |"), "{md}");
}

#[test]
fn strategies_share_each_episode() {
    let dir = common::scratch("campaign", "paired");
    let c = Campaign::from_file(&tiny(&dir, 5)).expect("campaign");
    let rows = run(&c, 1, Shard::ALL);
    for chunk in rows.chunks(7) {
        let r0 = &chunk[0];
        for r in chunk {
            assert_eq!(r.episode, r0.episode);
            assert_eq!(r.run_seed, r0.run_seed);
            for (a, b) in [
                (r.tx, r0.tx),
                (r.tuz, r0.tuz),
                (r.model_translation_error, r0.model_translation_error),
                (r.occlusion_duration, r0.occlusion_duration),
                (r.pixel_sigma, r0.pixel_sigma),
                (r.focal_relative, r0.focal_relative),
            ] {
                assert_eq!(a.to_bits(), b.to_bits(), "episode {}", r.episode);
            }
        }
    }
}

fn spec_and_base(dir: &Path) -> (CampaignSpec, vs_sim::Scenario, PathBuf) {
    CampaignSpec::from_file(&tiny(dir, 10)).expect("spec")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn episodes_are_drawn_inside_their_ranges(seed in any::<u64>(), index in 0usize..100_000) {
        let dir = common::scratch("campaign", "prop");
        let (mut spec, base, _) = spec_and_base(&dir);
        spec.seed = seed;
        let path = dir.join("tiny.toml");
        let ep = sample_episode(&spec, &base, &path, index).expect("samples");
        // the same (seed, index) gives the same episode
        prop_assert_eq!(&ep, &sample_episode(&spec, &base, &path, index).expect("samples"));
        let (lo, hi) = spec.pose_bounds(&base);
        for i in 0..6 {
            prop_assert!(lo[i] <= ep.c_m_o[i] && ep.c_m_o[i] <= hi[i]);
        }
        prop_assert!((0.0..=0.8).contains(&ep.model_translation_error));
        prop_assert!((0.0..=0.8).contains(&ep.model_rotation_error));
        // the model really is that far from the truth (perturb_pose is exact:
        // 1e-9 covers the theta-u round trip of the 6-vectors)
        let truth = vs_geom::Pose::from_vector6(&ep.c_m_o).expect("pose");
        let model = vs_geom::Pose::from_vector6(&ep.model_c_m_o).expect("pose");
        let o_t_m = truth.inv_mul(&model);
        prop_assert!((o_t_m.translation().norm() - ep.model_translation_error).abs() < 1e-9);
        if let Some(h) = ep.window_half {
            prop_assert!((0.10..=0.16).contains(&h));
        }
        if let Some(o) = ep.occlusion {
            prop_assert!((0.5..=2.0).contains(&o.start) && (0.0..=4.0).contains(&o.duration));
        }
        prop_assert!((0.0..=0.1).contains(&ep.pixel_sigma));
        // every point of the true pose projects into the image, every model
        // point is in front of the camera
        for p in base.target.o_points() {
            let c = truth.transform_point(&p);
            prop_assert!(c.z > 0.0);
            let px = base.camera.to_pixel(&vs_geom::ImagePoint::new(c.x / c.z, c.y / c.z));
            prop_assert!(base.camera.full_window().contains_pixel(&px));
            prop_assert!(model.transform_point(&p).z >= vs_sim::campaign::MODEL_MIN_DEPTH);
        }
    }
}

fn bad_campaign(name: &str, from: &str, to: &str) -> String {
    let dir = common::scratch("campaign", name);
    let path = dir.join(format!("{name}.toml"));
    let text = tiny_text(4);
    assert!(text.contains(from), "{from}");
    std::fs::write(&path, text.replace(from, to)).expect("write");
    match Campaign::from_file(&path) {
        Ok(_) => panic!("{name}: accepted"),
        Err(e) => {
            let msg = e.to_string();
            assert!(
                msg.contains(&format!("{name}.toml")),
                "names the file: {msg}"
            );
            msg
        }
    }
}

#[test]
fn bad_campaigns_are_refused_by_key() {
    let e = bad_campaign("strategy", "\"drop\"", "\"dropp\"");
    assert!(e.contains("strategies[5]") && e.contains("dropp"), "{e}");
    let e = bad_campaign("unknown", "duration_bins = 4", "duration_bin = 4");
    assert!(e.contains("duration_bin"), "{e}");
    let e = bad_campaign("range", "duration = [0.0, 4.0]", "duration = [4.0, 0.0]");
    assert!(e.contains("occlusion.duration"), "{e}");
    let e = bad_campaign(
        "negative",
        "pixel_sigma = [0.0, 0.1]",
        "pixel_sigma = [-1.0, 0.1]",
    );
    assert!(e.contains("noise.pixel_sigma"), "{e}");
    let e = bad_campaign("compare", "than = \"drop\"", "than = \"nothing\"");
    assert!(e.contains("compare[1].than"), "{e}");
    let e = bad_campaign("episodes", "episodes = 4", "episodes = 0");
    assert!(e.contains("episodes"), "{e}");
    let e = bad_campaign("probability", "probability = 0.5", "probability = 1.5");
    assert!(e.contains("window.probability"), "{e}");
    // a pose range that never shows the target is refused when it is sampled
    let e = bad_campaign("outofview", "c_m_o_min = [-0.12,", "c_m_o_min = [5.0,");
    assert!(e.contains("pose.c_m_o_min[0]"), "{e}");
}

/// The campaign's `[stop] require_measured` replaces the base's in every
/// strategy's scenario (one rule for all); without the table the base's
/// (the default, true: measured frames only) stays, and the definition's hash is that of a file without the
/// key; an unknown key of the table is refused by name.
#[test]
fn stop_table_applies_to_every_strategy() {
    let dir = common::scratch("campaign", "stop");
    let plain = dir.join("plain.toml");
    let with = dir.join("with.toml");
    let text = tiny_text(4);
    std::fs::write(&plain, &text).expect("write");
    std::fs::write(&with, format!("{text}\n[stop]\nrequire_measured = false\n")).expect("write");
    let c_plain = Campaign::from_file(&plain).expect("plain");
    let c_with = Campaign::from_file(&with).expect("with");
    let ep = sample_episode(&c_with.spec, &c_with.base, &c_with.path, 0).expect("samples");
    for (c, expected) in [(&c_plain, true), (&c_with, false)] {
        for s in vs_sim::campaign::Strategy::ALL {
            let scn = vs_sim::campaign::episode_scenario(&c.spec, &c.base, &c.path, &ep, s)
                .expect("scenario");
            assert_eq!(scn.stop.require_measured, expected, "{}", s.name());
            assert_eq!(scn.stop.rule().require_measured, expected);
        }
    }
    let mut explicit_none = c_with.spec.clone();
    explicit_none.stop = Default::default();
    let hash_of = |spec: CampaignSpec| {
        let mut c = Campaign::from_file(&plain).expect("plain");
        c.spec = spec;
        vs_sim::campaign::definition_hash(&c)
    };
    assert_eq!(
        hash_of(explicit_none),
        vs_sim::campaign::definition_hash(&c_plain)
    );
    assert_ne!(
        vs_sim::campaign::definition_hash(&c_with),
        vs_sim::campaign::definition_hash(&c_plain)
    );
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, format!("{text}\n[stop]\nrequire_measure = true\n")).expect("write");
    let e = Campaign::from_file(&bad)
        .expect_err("unknown key")
        .to_string();
    assert!(
        e.contains("require_measure") && e.contains("bad.toml"),
        "{e}"
    );
}

#[test]
fn shard_and_thread_arguments_are_checked() {
    for bad in ["0/2", "3/2", "2", "x/y"] {
        let e = Shard::parse(bad).expect_err(bad);
        assert!(
            matches!(e, SimError::Invalid { ref key, .. } if key == "--shard"),
            "{e}"
        );
    }
}

#[test]
fn campaign_and_merge_subcommands() {
    let dir = common::scratch("campaign", "cli");
    let file = tiny(&dir, 4);
    let f = file.to_str().expect("utf-8");
    let mut outs = Vec::new();
    for i in 1..=2 {
        let out = dir.join(format!("s{i}"));
        let o = vs_sim(&[
            "campaign",
            f,
            "--quiet",
            "--no-figures",
            "--out",
            out.to_str().expect("utf-8"),
            "--shard",
            &format!("{i}/2"),
            "--threads",
            "1",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outs.push(out);
    }
    let merged = dir.join("merged");
    let o = vs_sim(&[
        "merge",
        outs[0].to_str().expect("utf-8"),
        outs[1].to_str().expect("utf-8"),
        "--out",
        merged.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("Campaign `tiny`: 4 episodes"), "{stdout}");
    assert!(merged.join("final_error.png").is_file());
    let whole = Campaign::from_file(&file).expect("campaign");
    let rows = run(&whole, 2, Shard::ALL);
    assert_eq!(
        std::fs::read_to_string(merged.join("episodes.csv")).expect("read"),
        rows_to_csv(&rows).expect("csv")
    );
    let o = vs_sim(&["campaign", f, "--shard", "3/2"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--shard"));
}
