//! The reproducers of an independent attack on the command line (docs/fuzzing.md,
//! "The attack of the reliability round"): each test is one finding, its
//! expected behaviour the promise the finding broke (docs/limits.md).

#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
#[path = "common/good.rs"]
mod good;
use common::vs_sim;
use good::GOOD;
#[path = "common/hostile.rs"]
mod hostile;
use hostile::{s, signal, stderr, vs_sim_within};

/// `vs-sim check` on the scenario `text`: its status and stderr.
fn check(root: &Path, name: &str, text: &str) -> (Option<i32>, String) {
    let path = root.join(format!("{name}.toml"));
    std::fs::write(&path, text).expect("write");
    let o = vs_sim(["check", s(&path)]);
    (o.status.code(), stderr(&o))
}

/// A key misspelt inside `[control]`'s gain or inverse table was dropped in
/// silence (the run used the default); it is refused, named.
#[test]
fn unknown_keys_inside_the_gain_and_the_inverse_are_refused() {
    let root = common::scratch("hostile-inputs", "nested-keys");
    for (table, key) in [
        (
            "gain = { adaptive = { at_zero = 4.0, at_infinity = 0.4, slope_at_zer = 30.0 } }",
            "slope_at_zer",
        ),
        ("inverse = { dls = { mu = 0.01, muu = 3.0 } }", "muu"),
        ("inverse = { pinv = { rcond = 1e-6, rcnd = 1e-3 } }", "rcnd"),
    ] {
        let (code, e) = check(&root, key, &format!("{GOOD}\n[control]\n{table}\n"));
        assert_eq!(code, Some(2), "{table}: {e}");
        assert!(e.contains(&format!("{key}.toml")) && e.contains(key), "{e}");
    }
}

/// `weight_border = nan` with `missing = "predict"` (the weight policy's
/// parameter, unused by the policy) was accepted.
#[test]
fn a_nan_weight_border_is_refused_whatever_the_policy() {
    let root = common::scratch("hostile-inputs", "weight-border");
    for v in ["nan", "inf", "-1.0"] {
        let (code, e) = check(
            &root,
            "wb",
            &format!("{GOOD}\n[control]\nweight_border = {v}\n"),
        );
        assert_eq!(code, Some(2), "{v}: {e}");
        assert!(e.contains("wb.toml") && e.contains("weight_border"), "{e}");
    }
}

/// A subnormal frame period (`5e-324`) passed the check and an eye-in-hand
/// run logged a NaN twist every frame (`1 / tau` is infinite).
#[test]
fn a_subnormal_period_is_refused() {
    let root = common::scratch("hostile-inputs", "period");
    let rig = "[rig]\nkind = \"eye_in_hand\"\nrobot = \"ur5\"\nbase_link = \"base_link\"\n\
               tip_link = \"tool0\"\nq0 = [0.0, -1.9, 1.9, -1.57, -1.57, 0.0]\n\
               e_m_c = [0.0, 0.0, 0.05, 0.0, 0.0, 0.0]\n";
    for v in ["5e-324", "1e-300", "1e-7"] {
        let (code, e) = check(&root, "p", &format!("period = {v}\n{GOOD}\n{rig}"));
        assert_eq!(code, Some(2), "{v}: {e}");
        assert!(e.contains("p.toml") && e.contains("`period`"), "{e}");
        assert!(e.len() < 300, "the value is shown short: {e}");
    }
    let (code, e) = check(&root, "p", &format!("period = 1e-6\n{GOOD}\n{rig}"));
    assert_eq!(code, Some(0), "{e}");
}

const RENDERED: &str =
    "[measurement]\nmode = \"rendered\"\nwrite_sample_image = true\nsample_frame = 3\n";

/// `measurement.gate_px = 1e300` passed the check and every frame's
/// association failed (`inf` costs); 1e7 to 1e16 hung the run (the sample
/// image drew the gate one point per pixel of its circumference). Gates above
/// 1e6 px are refused; one of 1e6 px runs, its sample image drawn at once.
#[test]
fn huge_gates_are_refused_and_the_largest_runs() {
    let root = common::scratch("hostile-inputs", "gate");
    for v in ["1e300", "1e16", "10000001.0"] {
        let text = format!("{GOOD}\n{RENDERED}gate_px = {v}\n");
        let (code, e) = check(&root, "g", &text);
        assert_eq!(code, Some(2), "{v}: {e}");
        assert!(
            e.contains("g.toml") && e.contains("measurement.gate_px"),
            "{e}"
        );
    }
    let scn = root.join("widest.toml");
    let text = GOOD.replace("eps = 1e-4", "eps = 1e-4\nmax_iterations = 30");
    std::fs::write(&scn, format!("{text}\n{RENDERED}gate_px = 1e6\n")).expect("write");
    let start = Instant::now();
    let out = root.join("out");
    let o = vs_sim(["run", s(&scn), "--out", s(&out), "--quiet", "--no-figures"]);
    assert!(o.status.code().is_some_and(|c| c <= 1), "{}", stderr(&o));
    assert!(out.join("widest").join("sample.png").is_file());
    // 30 frames of 640 x 480 take well under a second; 60 s is a hang
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "{:?}",
        start.elapsed()
    );
}

/// A parse error quoted the offending line, key or value whole: 900 KB of
/// line gave 1.8 MB of message, a 900 KB key or value 2.7 MB. The message
/// keeps the file, the line and the column, and is short.
#[test]
fn parse_errors_on_huge_lines_are_short() {
    let root = common::scratch("hostile-inputs", "long-lines");
    let long = "a".repeat(900_000);
    let body = GOOD.replace("prediction = \"image\"\ncorrection = \"image\"\n", "");
    for (name, text) in [
        ("line", format!("description = \"{long}\" x\n{GOOD}")),
        ("key", format!("zzz{long} = 1\n{GOOD}")),
        (
            "value",
            format!("{body}\n[scheme]\nprediction = \"{long}\"\ncorrection = \"image\"\n"),
        ),
    ] {
        let (code, e) = check(&root, name, &text);
        assert_eq!(code, Some(2), "{name}: {}", &e[..e.len().min(300)]);
        assert!(e.len() < 4096, "{name}: {} bytes", e.len());
        assert!(
            e.contains(&format!("{name}.toml")) && e.contains("line "),
            "{e}"
        );
    }
}

/// The paths in `out` whose name holds `.tmp-`: what an interrupted write
/// leaves.
fn temporaries(out: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(out)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| {
                    p.file_name()
                        .is_some_and(|n| n.to_string_lossy().contains(".tmp-"))
                })
                .collect()
        })
        .unwrap_or_default()
}

/// SIGINT while the suite writes `summary.json` or `index.html` (outside any
/// run's directory, where the handler exits at once) left
/// `OUT/.index.html.tmp-<pid>-<n>`, which no later command removes (6 of 20
/// attempts). The signal now waits for the file's rename or removal.
#[test]
fn a_signal_while_the_suite_writes_its_index_leaves_no_temporary_file() {
    let root = common::scratch("hostile-inputs", "index-signal");
    let mut args = vec!["run".to_string()];
    for i in 0..6 {
        let p = root.join(format!("r{i}.toml"));
        std::fs::write(&p, GOOD).expect("write");
        args.push(s(&p).to_string());
    }
    let out = root.join("out");
    args.extend(["--out", s(&out), "--quiet", "--no-figures"].map(String::from));
    let (mut caught, mut left) = (0, Vec::new());
    for _ in 0..20 {
        let mut child = Command::new(env!("CARGO_BIN_EXE_vs-sim"))
            .args(&args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("vs-sim starts");
        let start = Instant::now();
        // poll without sleeping: the temporary file lives about a millisecond
        while child.try_wait().expect("wait").is_none() && start.elapsed() < Duration::from_secs(60)
        {
            let names = temporaries(&out);
            let suite_file = names.iter().any(|p| {
                let n = p
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                n.starts_with(".index.html.tmp-") || n.starts_with(".summary.json.tmp-")
            });
            if suite_file {
                signal(&child, "INT");
                caught += 1;
                break;
            }
        }
        let _ = child.wait();
        let now = temporaries(&out);
        for p in &now {
            let _ = std::fs::remove_file(p);
        }
        left.extend(now);
    }
    println!("signalled while a suite file was written: {caught} of 20 runs");
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// A campaign shard for the merge tests: `episodes` episodes of `drop` and
/// `weight` on the minimal scenario, slice `shard` (`"1/2"`).
fn shard(root: &Path, shard: &str) -> PathBuf {
    let base = root.join("base.toml");
    std::fs::write(&base, GOOD).expect("write");
    let campaign = root.join("c.toml");
    std::fs::write(
        &campaign,
        format!(
            "name = \"c\"\nbase = \"{}\"\nepisodes = 4\nseed = 3\nstrategies = [\"drop\", \"weight\"]\nmax_frames = 20\n",
            s(&base)
        ),
    )
    .expect("write");
    let out = root.join(format!("shard-{}", shard.replace('/', "-of-")));
    let o = vs_sim([
        "campaign",
        s(&campaign),
        "--shard",
        shard,
        "--out",
        s(&out),
        "--quiet",
        "--no-figures",
        "--threads",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    out
}

/// `vs-sim merge a b` into `root/merged`.
fn merge_two(root: &Path, a: &Path, b: &Path) -> Output {
    let out = root.join("merged");
    vs_sim([
        "merge",
        s(a),
        s(b),
        "--out",
        s(&out),
        "--quiet",
        "--no-figures",
    ])
}

/// Writes `value` into `column` of the first row of the shard `dir`'s
/// `episodes.csv` (its line 2).
fn set_field(dir: &Path, column: &str, value: &str) {
    let csv = std::fs::read_to_string(dir.join("episodes.csv")).expect("read");
    let mut lines: Vec<String> = csv.lines().map(String::from).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = header.iter().position(|h| *h == column).expect("column");
    let mut row: Vec<String> = lines[1].split(',').map(String::from).collect();
    row[col] = value.into();
    lines[1] = row.join(",");
    std::fs::write(dir.join("episodes.csv"), lines.join("\n") + "\n").expect("write");
}

/// Two fresh shards, `column` of the first's row set to `value`: `merge`
/// refuses them (exit 2), naming the file, line 2 and `named`.
fn refused_with(root: &Path, column: &str, value: &str, named: &str) {
    let a = shard(root, "1/2");
    let b = shard(root, "2/2");
    set_field(&a, column, value);
    let o = merge_two(root, &a, &b);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{value} accepted: {e}");
    assert!(
        e.contains("episodes.csv") && e.contains("line 2") && e.contains(named),
        "{e}"
    );
}

/// `merge` took a NaN, `inf` or `1e400` in a shard's number columns
/// (`final_error`, `tx`, ...) and wrote it into the merged `episodes.csv`.
/// Every float of a row read back must be finite; the error names the file,
/// the line and the column.
#[test]
fn merge_refuses_non_finite_numbers_in_a_shard() {
    let root = common::scratch("hostile-inputs", "merge-nan");
    for (column, value) in [
        ("final_error", "NaN"),
        ("tx", "inf"),
        ("final_pose_error_m", "1e400"),
        ("occlusion_duration", "-infinity"),
    ] {
        refused_with(&root, column, value, column);
    }
}

/// `merge` of a shard whose `campaign.json` claims slice 3 of 2 (or 0 of 0)
/// went through: the claim was not checked. A `shard` `[i, n]` without
/// `1 <= i <= n <= episodes` is refused, naming the file and the key.
#[test]
fn merge_refuses_an_impossible_shard_claim() {
    let root = common::scratch("hostile-inputs", "merge-claim");
    for claim in ["3,\n    2", "0,\n    0", "1,\n    1000000000000"] {
        let a = shard(&root, "1/2");
        let b = shard(&root, "2/2");
        let meta = std::fs::read_to_string(a.join("campaign.json")).expect("read");
        let bad = meta.replacen(
            "\"shard\": [\n    1,\n    2\n  ]",
            &format!("\"shard\": [\n    {claim}\n  ]"),
            1,
        );
        assert_ne!(bad, meta, "the shard field is where expected");
        std::fs::write(a.join("campaign.json"), bad).expect("write");
        let o = merge_two(&root, &a, &b);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "accepted: {e}");
        assert!(e.contains("campaign.json") && e.contains("`shard`"), "{e}");
    }
}

/// `merge` read a 20 GB sparse `episodes.csv` (its rows, then NUL bytes) as
/// one record growing without bound: 2 GB of memory after 12 s, killed at
/// 30 s. A file larger than its `campaign.json` can claim (the slice's rows
/// of at most 64 KiB each) is refused from its size, before it is read. The test's file is 2 GB, and vs-sim is
/// killed after 10 s.
#[test]
fn merge_refuses_a_huge_episodes_file_at_once() {
    let root = common::scratch("hostile-inputs", "merge-sparse");
    let a = shard(&root, "1/2");
    let b = shard(&root, "2/2");
    let f = std::fs::OpenOptions::new()
        .append(true)
        .open(a.join("episodes.csv"))
        .expect("open");
    f.set_len(2 << 30).expect("sparse file");
    drop(f);
    let out = root.join("merged");
    let args = [
        "merge",
        s(&a),
        s(&b),
        "--out",
        s(&out),
        "--quiet",
        "--no-figures",
    ];
    let status = vs_sim_within(&args, Duration::from_secs(10)).map(|o| o.status);
    let _ = std::fs::remove_file(a.join("episodes.csv"));
    assert_eq!(
        status.and_then(|s| s.code()),
        Some(2),
        "not refused within 10 s"
    );
}

/// SIGINT while a campaign writes its outputs (its staging directory exists)
/// was ignored: the command went on, committed and exited 0. Each file's
/// write now checks the flag first (`interrupt::FileWrite`), so the staging
/// directory is dropped and the command exits 2.
#[test]
fn a_signal_while_a_campaign_writes_stops_it() {
    let root = common::scratch("hostile-inputs", "campaign-signal");
    let base = root.join("base.toml");
    std::fs::write(&base, GOOD).expect("write");
    let campaign = root.join("c.toml");
    // 10^5 episodes of one frame: the episodes take seconds, the 76 MB
    // episodes.csv is written for several more
    std::fs::write(
        &campaign,
        format!(
            "name = \"c\"\nbase = \"{}\"\nepisodes = 100000\nseed = 3\nstrategies = [\"drop\", \"weight\", \"image_pred_image_corr\"]\nmax_frames = 1\n",
            s(&base)
        ),
    )
    .expect("write");
    let out = root.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_vs-sim"))
        .args([
            "campaign",
            s(&campaign),
            "--out",
            s(&out),
            "--quiet",
            "--no-figures",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .expect("vs-sim starts");
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() && start.elapsed() < Duration::from_secs(300) {
        if !temporaries(&out).is_empty() {
            signal(&child, "INT");
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let o = child.wait_with_output().expect("output");
    assert_ne!(o.status.code(), Some(0), "the signal was ignored");
    assert!(temporaries(&out).is_empty() && !out.join("episodes.csv").exists());
}

/// A campaign's `eps = 1e300` is refused, but the error names the base
/// scenario and its `control` ("stop.diverge_above = 10: must exceed
/// stop.eps"), not the campaign file and its key `eps`, which the user
/// wrote: `validate_with_base` checks `eps < base.stop.diverge_above`,
/// naming the campaign file and `eps`.
#[test]
fn a_campaign_eps_above_the_divergence_bound_names_the_campaign() {
    let root = common::scratch("hostile-inputs", "campaign-eps");
    let base = root.join("base.toml");
    std::fs::write(&base, GOOD).expect("write");
    let campaign = root.join("c.toml");
    std::fs::write(
        &campaign,
        format!(
            "name = \"c\"\nbase = \"{}\"\nepisodes = 2\nseed = 3\nstrategies = [\"drop\"]\nmax_frames = 20\neps = 1e300\n",
            s(&base)
        ),
    )
    .expect("write");
    let out = root.join("out");
    let o = vs_sim(["campaign", s(&campaign), "--out", s(&out), "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("c.toml") && e.contains("`eps`"), "{e}");
}

/// `merge` carried an `outcome` or `occlusion_side` it does not know
/// (`exploded`, `up`) into the merged rows. They are parsed as the values
/// they are written from; an unknown one is refused, named with the file,
/// the line and the column.
#[test]
fn merge_refuses_unknown_outcomes() {
    let root = common::scratch("hostile-inputs", "merge-outcome");
    for (column, value) in [
        ("outcome", "exploded"),
        ("outcome", "failed"),
        ("outcome", "joint_limitless"),
        ("occlusion_side", "up"),
    ] {
        refused_with(&root, column, value, value);
    }
    // the texts vs-sim writes pass: a failure with its message (whose NaN
    // errors are what a run failed before its first frame reports)
    let a = shard(&root, "1/2");
    let b = shard(&root, "2/2");
    set_field(&a, "final_error", "NaN");
    // last: the quoted comma shifts the naive split of `set_field`
    set_field(&a, "outcome", "\"failed: no frame, x\"");
    let o = merge_two(&root, &a, &b);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// An empty (or header-only, or binary) `episodes.csv` of a shard was read as
/// no rows: the error was `<command line>: ... episodes are missing`, naming
/// neither the file nor what is wrong with it. A shard file without the
/// header vs-sim writes, or with fewer rows than its `campaign.json`'s slice
/// holds, is refused naming the file.
#[test]
fn merge_names_an_empty_shard_file() {
    let root = common::scratch("hostile-inputs", "merge-empty");
    let binary: Vec<u8> = (0..=255u8).cycle().take(3000).collect();
    let header = b"episode,strategy,run_seed\n".to_vec();
    for (what, bytes) in [
        ("empty", Vec::new()),
        ("header", header),
        ("binary", binary),
        ("nul", vec![0u8; 4096]),
        // within the file's size bound, one line longer than a row can be
        ("long line", vec![0u8; 100_000]),
    ] {
        let a = shard(&root, "1/2");
        let b = shard(&root, "2/2");
        std::fs::write(a.join("episodes.csv"), bytes).expect("write");
        let o = merge_two(&root, &a, &b);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{what}: {e}");
        assert!(
            e.contains(&format!("{}", a.join("episodes.csv").display())),
            "{what}: {e}"
        );
        assert!(e.len() < 1000, "{what}: the message is short: {e}");
    }
}

/// A campaign file's parse error was toml's whole message, the offending
/// line quoted: it is shortened like a scenario's, keeping the file and the
/// line.
#[test]
fn campaign_parse_errors_on_huge_lines_are_short() {
    let root = common::scratch("hostile-inputs", "campaign-long-line");
    let campaign = root.join("long.toml");
    let long = "a".repeat(900_000);
    std::fs::write(&campaign, format!("name = \"{long}\" x\nepisodes = 2\n")).expect("write");
    let o = vs_sim([
        "campaign",
        s(&campaign),
        "--out",
        s(&root.join("out")),
        "--quiet",
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{}", &e[..e.len().min(300)]);
    assert!(e.len() < 4096, "{} bytes", e.len());
    assert!(e.contains("long.toml") && e.contains("line "), "{e}");
}
