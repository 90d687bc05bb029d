//! The `vs-sim` binary: bad scenario files give a non-zero exit and a message
//! naming the file and the key, and nothing is written.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::path::PathBuf;
use std::process::Command;

mod common;
#[path = "common/good.rs"]
mod good;
use common::vs_sim;
use good::GOOD;

/// Writes a scenario and runs `vs-sim run` on it; returns (status ok, stderr, out dir).
fn run_bad(name: &str, text: &str) -> (bool, String, PathBuf) {
    let dir = common::scratch("cli", name);
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).expect("write");
    let out = dir.join("out");
    let o = vs_sim(&[
        "run",
        file.to_str().expect("utf8"),
        "--out",
        out.to_str().expect("utf8"),
        "--quiet",
    ]);
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out,
    )
}

#[test]
fn good_file_runs_and_writes_outputs() {
    let (ok, err, out) = run_bad("good", GOOD);
    assert!(ok, "{err}");
    for f in [
        "good/log.csv",
        "good/summary.json",
        "summary.json",
        "index.html",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("good/log.csv")).expect("csv");
    let header = csv.lines().next().expect("header");
    assert!(
        header.starts_with("k,t,x0,y0,meas0,xt0,yt0,Z0,Zm0,"),
        "{header}"
    );
    assert!(header.contains(",vx,vy,vz,wx,wy,wz,tx,ty,tz,tux,tuy,tuz,err_norm"));
}

#[test]
fn unknown_key_names_file_line_and_key() {
    let text = GOOD.replace("[stop]", "[stop]\nepsilon = 3");
    let (ok, err, out) = run_bad("unknown", &text);
    assert!(!ok);
    assert!(err.contains("unknown.toml"), "{err}");
    assert!(err.contains("epsilon"), "{err}");
    assert!(err.contains("line"), "{err}");
    assert!(!out.exists(), "nothing is written");
}

#[test]
fn wrong_type_names_the_key() {
    let text = GOOD.replace("eps = 1e-4", "eps = \"small\"");
    let (ok, err, out) = run_bad("wrongtype", &text);
    assert!(!ok);
    assert!(
        err.contains("wrongtype.toml") && err.contains("eps"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn missing_urdf_and_absent_tip_link() {
    let rig = |robot: &str, tip: &str| {
        format!(
            "{GOOD}\n[rig]\nkind = \"eye_in_hand\"\nrobot = \"{robot}\"\nbase_link = \"base_link\"\ntip_link = \"{tip}\"\nq0 = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]\ne_m_c = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n"
        )
    };
    let (ok, err, out) = run_bad("nourdf", &rig("does-not-exist.urdf", "tool0"));
    assert!(!ok);
    assert!(
        err.contains("nourdf.toml")
            && err.contains("rig.robot")
            && err.contains("does-not-exist.urdf"),
        "{err}"
    );
    assert!(!out.exists());
    let (ok, err, out) = run_bad("notip", &rig("ur5", "no_such_link"));
    assert!(!ok);
    assert!(
        err.contains("notip.toml") && err.contains("no_such_link"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn list_and_check() {
    let o = vs_sim(&["list"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("paper-b-fov-pose-correction"), "{text}");
    // descriptions, where each comes from, campaigns too, 100 columns
    assert!(text.contains("UR5 eye-in-hand, paper IV-A"), "{text}");
    assert!(text.contains("from crates/vs-sim/scenarios/paper-a-reference.toml"));
    assert!(text.contains("paper-conclusion") && text.contains("from crates/vs-sim/campaigns/"));
    assert!(text.lines().all(|l| l.chars().count() <= 100), "{text}");
    let dir = common::scratch("cli", "check");
    let file = dir.join("c.toml");
    std::fs::write(&file, GOOD).expect("write");
    let o = vs_sim(&["check", file.to_str().expect("utf8")]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// GOOD with every feature hidden by an occluder over the whole image from the
/// start and a wrong initial model: the pose prediction drives the predicted
/// features to `s*` while the real camera goes elsewhere. The paper's stop
/// rule (`require_measured = false`) converges there; the default one would
/// end the run `unconfirmed` (tests/stop_rule.rs).
fn off_target() -> String {
    GOOD.replace(
        "model_c_m_o = [0.0, 0.0, 0.6, 0.0, 0.0, 0.1]",
        "model_c_m_o = [0.05, 0.0, 0.9, 0.0, 0.0, 0.3]",
    )
    .replace("eps = 1e-4", "eps = 1e-4\nrequire_measured = false")
    .replace(
        "prediction = \"image\"",
        "prediction = { pose = \"exact\" }",
    ) + "[[visibility.occluder]]\nrect = { u_min = 0.0, v_min = 0.0, u_max = 640.0, v_max = 480.0 }\n"
}

#[test]
fn exit_codes_and_outcomes() {
    let dir = common::scratch("cli", "exit");
    let good = dir.join("good.toml");
    let off = dir.join("off.toml");
    std::fs::write(&good, GOOD).expect("write");
    std::fs::write(&off, off_target()).expect("write");
    let out = dir.join("out");
    let run = |files: &[&PathBuf]| {
        let mut args = vec!["run".to_string()];
        args.extend(files.iter().map(|f| f.to_string_lossy().into_owned()));
        args.extend(["--out".to_string(), out.to_string_lossy().into_owned()]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        vs_sim(&args)
    };
    // 0: every run converged on target
    let o = run(&[&good]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // 1: the estimate converged, the real camera did not; the table says so
    let o = run(&[&good, &off]);
    assert_eq!(o.status.code(), Some(1));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.lines().all(|l| l.chars().count() <= 100), "{table}");
    assert!(
        table.contains("converged_off_target") && table.contains("off: converged_off_target: "),
        "{table}"
    );
    let json = std::fs::read_to_string(out.join("off/summary.json")).expect("json");
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    assert_eq!(v["outcome"]["kind"], "converged_off_target", "{json}");
    assert_eq!(v["converged"], false);
    let pose = v["outcome"]["pose_error_m"].as_f64().expect("a number");
    assert!(pose > 0.05, "the true pose error is carried: {pose}");
    let html = std::fs::read_to_string(out.join("index.html")).expect("html");
    assert!(html.contains("converged_off_target") && !html.contains("NaN"));
    // a tolerance that accepts that pose: converged again
    let lenient = dir.join("lenient.toml");
    std::fs::write(
        &lenient,
        off_target().replace(
            "eps = 1e-4",
            "eps = 1e-4\ntrue_error = 10.0\npose_m = 10.0\npose_rad = 10.0",
        ),
    )
    .expect("write");
    assert_eq!(run(&[&lenient]).status.code(), Some(0));
    // a scenario that expects that outcome: as expected, exit 0; expecting
    // another, 1
    let expected = dir.join("expected.toml");
    std::fs::write(
        &expected,
        format!("expect = [\"converged_off_target\"]\n{}", off_target()),
    )
    .expect("write");
    let o = run(&[&good, &expected]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("as expected: all 2 run(s)"), "{table}");
    let json = std::fs::read_to_string(out.join("expected/summary.json")).expect("json");
    assert!(
        json.contains("\"expected\": [\n    \"converged_off_target\"\n  ]"),
        "{json}"
    );
    std::fs::write(
        &expected,
        format!("expect = \"diverged\"\n{}", off_target()),
    )
    .expect("write");
    let o = run(&[&expected]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("NOT as expected: 1 of 1 run(s): expected")
    );
    // 2: bad input, nothing run
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        GOOD.replace("eps = 1e-4", "eps = 1e-4\npose_m = -1.0"),
    )
    .expect("write");
    let o = run(&[&good, &bad]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("stop.pose_m"));
    // --help documents the codes
    let help = String::from_utf8_lossy(&vs_sim(&["--help"]).stdout).into_owned();
    assert!(
        help.contains("Exit codes:") && help.contains("  1  "),
        "{help}"
    );
}

/// Copies the built binary into an empty temporary directory and runs it from
/// there, as an installed binary: the bundled scenarios, campaigns and robots
/// must come from inside it.
#[test]
fn installed_binary_works_from_any_directory() {
    let dir = common::scratch("cli", "installed");
    let bin = dir.join("vs-sim");
    std::fs::copy(env!("CARGO_BIN_EXE_vs-sim"), &bin).expect("copy");
    let run = |args: &[&str]| {
        Command::new(&bin)
            .args(args)
            .current_dir(&dir)
            .output()
            .expect("runs")
    };
    let o = run(&["list"]);
    assert!(o.status.success());
    // a bundled eye-in-hand scenario (UR5 URDF inside the binary) by name
    let o = run(&["run", "paper-a-reference", "--no-figures"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json = std::fs::read_to_string(dir.join("vs-sim-out/paper-a-reference/summary.json"))
        .expect("summary");
    assert!(json.contains("\"kind\": \"converged\""), "{json}");
    // its scenario as it ran, runnable again as a file
    let o = run(&["check", "vs-sim-out/paper-a-reference/scenario.toml"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // show prints the bundled text verbatim
    let o = run(&["show", "paper-c-eye-to-hand-grasp"]);
    let shown = String::from_utf8_lossy(&o.stdout).into_owned();
    let source = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios/paper-c-eye-to-hand-grasp.toml"),
    )
    .expect("source");
    assert_eq!(shown, source);
    // a bundled campaign by name, with the episode count and seed changed
    let o = run(&[
        "campaign",
        "paper-conclusion",
        "--episodes",
        "2",
        "--seed",
        "7",
        "--threads",
        "1",
        "--out",
        "c",
        "--quiet",
        "--no-figures",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.join("c/episodes.csv")).expect("episodes");
    let episodes: std::collections::BTreeSet<&str> = csv
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').next())
        .collect();
    assert_eq!(episodes.len(), 2, "{csv}");
    // an unknown name: exit code 2, the closest name suggested
    let o = run(&["run", "paper-a-refrence"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("did you mean `paper-a-reference`?"), "{err}");
    // nothing but the outputs asked for was written beside the binary
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .expect("dir")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["c", "vs-sim", "vs-sim-out"]);
}

#[test]
fn help_texts_and_suggestions() {
    let help = |args: &[&str]| String::from_utf8_lossy(&vs_sim(args).stdout).into_owned();
    let list = help(&["list", "--help"]);
    assert!(
        !list.contains("--out") && !list.contains("--no-figures"),
        "{list}"
    );
    let campaign = help(&["campaign", "--help"]);
    assert_eq!(
        campaign.matches("[default").count(),
        1,
        "one default for --out: {campaign}"
    );
    assert!(
        campaign.contains("vs-sim-out/campaign-<name>"),
        "{campaign}"
    );
    assert!(campaign.contains("--episodes") && campaign.contains("--seed"));
    for (typo, want) in [
        ("rnu", "'run'"),
        ("lst", "'list'"),
        ("campain", "'campaign'"),
    ] {
        let o = vs_sim(&[typo]);
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("similar subcommand") && err.contains(want),
            "{typo}: {err}"
        );
    }
    // the suite's options belong to the suite (and to run), not to the other commands
    let o = vs_sim(&["--out", "x", "list"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn eps_below_the_noise_floor_is_warned_with_the_number() {
    let dir = common::scratch("cli", "eps");
    let file = dir.join("noisy.toml");
    let noisy = GOOD.replace("eps = 1e-4", "eps = 1e-5\nmax_iterations = 50")
        + "[noise]\npixel_sigma = 0.2\n";
    std::fs::write(&file, &noisy).expect("write");
    let f = file.to_str().expect("utf8");
    let o = vs_sim(&["check", f]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    // 0.2 px sqrt(4 (2 / 800^2)) = 7.071e-4
    assert!(
        err.contains("warning")
            && err.contains("noise floor 7.071e-4")
            && err.contains("stop.eps = 1.000e-5"),
        "{err}"
    );
    let out = dir.join("out");
    let o = vs_sim(&["run", f, "--out", out.to_str().expect("utf8"), "--quiet"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("noise floor 7.071e-4"));
    assert_eq!(o.status.code(), Some(1), "the frame limit, as warned");
    // above the floor: no warning
    std::fs::write(&file, noisy.replace("eps = 1e-5", "eps = 2e-3")).expect("write");
    let o = vs_sim(&["check", f]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"));
}

/// Width, height of a PNG from its IHDR chunk.
fn png_size(path: &std::path::Path) -> (u32, u32) {
    let b = std::fs::read(path).expect("png");
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n");
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

#[test]
fn figure_options_give_files_of_the_asked_size() {
    let dir = common::scratch("cli", "figsize");
    let file = dir.join("good.toml");
    std::fs::write(&file, GOOD).expect("write");
    let f = file.to_str().expect("utf8");
    // the default: at least 1600 px wide, SVG and PNG
    let out = dir.join("default");
    let o = vs_sim(&["run", f, "--out", out.to_str().expect("utf8"), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for stem in ["image", "errors", "depth"] {
        let (w, _) = png_size(&out.join(format!("good/{stem}.png")));
        assert!(w >= 1600, "{stem}: {w}");
        let svg = std::fs::read_to_string(out.join(format!("good/{stem}.svg"))).expect("svg");
        assert!(
            svg.contains(&format!("width=\"{w}\"")),
            "{stem}.svg is as wide"
        );
        assert!(!svg.contains("good:"), "no run name in the titles");
    }
    assert_eq!(png_size(&out.join("good/errors.png")), (1600, 900));
    // asked: 1000 px at 300 dpi (large text), normalized axes
    let out = dir.join("asked");
    let o = vs_sim(&[
        "run",
        f,
        "--out",
        out.to_str().expect("utf8"),
        "--quiet",
        "--figure-width",
        "2400",
        "--dpi",
        "300",
        "--normalized",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(png_size(&out.join("good/errors.png")), (2400, 1350));
    assert_eq!(png_size(&out.join("good/image.png")).0, 2400);
    let svg = std::fs::read_to_string(out.join("good/image.svg")).expect("svg");
    assert!(svg.contains("x (normalized)"));
    let errors = std::fs::read_to_string(out.join("good/errors.svg")).expect("svg");
    assert!(errors.contains("e_i (normalized)"));
    // too narrow for its resolution: refused before anything is written
    let out = dir.join("narrow");
    let o = vs_sim(&[
        "run",
        f,
        "--out",
        out.to_str().expect("utf8"),
        "--figure-width",
        "500",
        "--dpi",
        "400",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--figure-width"));
    assert!(!out.exists());
}
