//! The log is streamed: the frames a run hands to its sink are the frames its
//! summary counts, `log.csv` has one row per counted frame, and a failed
//! frame is in neither.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::path::Path;
use vs_sim::FrameRecord;
use vs_sim::{Scenario, Simulation};

mod common;
use common::vs_sim;

const BASE: &str = r#"
[target]
points = [[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]]
c_m_o = [-0.072, -0.035, 1.21, -0.35, 0.34, 0.050]
model_c_m_o = [0.0, 0.0, 2.0, 0.0, 0.0, 0.79]
[[task]]
desired_c_m_o = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]
[scheme]
prediction = "image"
correction = "image"
[stop]
eps = 1e-4
max_iterations = 400
"#;

#[test]
fn frames_counted_are_frames_logged() {
    let mut variants = Vec::new();
    for scheme in [
        "prediction = \"image\"\ncorrection = \"image\"",
        "prediction = \"image\"\ncorrection = { image_pose = {} }",
        "prediction = { pose = \"exact\" }\ncorrection = { image_pose = {} }",
    ] {
        for vis in [
            "",
            "[visibility]\ndropout = 0.99\n",
            "[visibility]\ndropout = 1.0\n",
            "[visibility]\nwindow_normalized = [0.05, 0.05]\n",
        ] {
            variants.push(format!(
                "{}{vis}",
                BASE.replace("prediction = \"image\"\ncorrection = \"image\"", scheme)
            ));
        }
    }
    let mut failed = 0;
    for v in &variants {
        let scn = Scenario::from_str_at(v, Path::new("s.toml")).expect("valid");
        let sim = Simulation::new(&scn, Path::new("s.toml")).expect("builds");
        let mut frames: Vec<FrameRecord> = Vec::new();
        let out = sim.run_with(&mut frames).expect("runs");
        assert_eq!(
            out.summary.frames,
            frames.len(),
            "{v}: {:?}",
            out.summary.outcome
        );
        assert!(frames.iter().enumerate().all(|(i, f)| f.k == i));
        failed += usize::from(out.summary.outcome.to_string().starts_with("failed"));
        // the recording path agrees
        let rec = sim.run(true).expect("runs");
        assert_eq!(rec.log.frames.len(), rec.summary.frames);
    }
    // the issue's case: a run whose frame fails is among them
    assert!(
        failed >= 1,
        "no failing variant: the test would not catch the miscount"
    );
}

#[test]
fn the_cli_streams_one_row_per_counted_frame() {
    let dir = common::scratch("stream", "cli");
    let file = dir.join("drop.toml");
    std::fs::write(&file, format!("{BASE}[visibility]\ndropout = 0.99\n")).expect("write");
    let out = dir.join("out");
    let o = vs_sim([
        "run".as_ref(),
        file.as_os_str(),
        "--quiet".as_ref(),
        "--no-figures".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert!(
        o.status.code().is_some_and(|c| c <= 1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let csv = std::fs::read_to_string(out.join("drop/log.csv")).expect("log");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("drop/summary.json")).expect("json"),
    )
    .expect("json");
    assert_eq!(
        csv.lines().count() - 1,
        summary["frames"].as_u64().expect("frames") as usize
    );
    let _ = std::fs::remove_dir_all(&dir);
}
