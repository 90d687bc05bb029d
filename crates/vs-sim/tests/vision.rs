//! The rendered measurement path on the paper's B experiment: rendered
//! images, dot detection and prediction-gated association, with the baseline
//! tracker (gating around the last seen positions) reported beside it.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::path::Path;
use vs_sim::TrackerMetrics;
use vs_sim::bundled::source_path as bundled_path;
use vs_sim::{MeasurementMode, TrackerKind};
use vs_sim::{RunOutput, Scenario, Simulation};

fn scenario(name: &str) -> (Scenario, std::path::PathBuf) {
    Scenario::from_file(&bundled_path(name)).expect("bundled scenario parses")
}

fn run(scn: &Scenario, path: &Path) -> RunOutput {
    Simulation::new(scn, path)
        .expect("builds")
        .run(false)
        .expect("runs")
}

fn print(label: &str, m: &TrackerMetrics) {
    println!(
        "{label:>28}: wrong {:3}, correct {:5}, missed {:4}, re-entries {:?}, re-acquisition frames {:?}, not re-acquired {:?}",
        m.wrong_associations,
        m.correct_associations,
        m.missed,
        m.features.iter().map(|f| f.re_entries).collect::<Vec<_>>(),
        m.features
            .iter()
            .map(|f| f.reacquisition_frames.clone())
            .collect::<Vec<_>>(),
        m.features
            .iter()
            .map(|f| f.not_reacquired)
            .collect::<Vec<_>>(),
    );
}

#[test]
fn paper_b_fov_pose_correction_with_the_rendered_camera() {
    let (mut scn, path) = scenario("paper-b-fov-pose-correction");
    let analytic = run(&scn, &path).summary;
    scn.measurement.mode = MeasurementMode::Rendered;
    let out = run(&scn, &path);
    let s = &out.summary;
    let v = s.vision.as_ref().expect("rendered path reports");
    println!(
        "paper-b-fov-pose-correction, rendered, tracker = predicted: {} in {} frames, final error {:.2e}, pose error {:.2e} m (analytic path: {} in {} frames, {:.2e} m); at most {} detections a frame",
        s.outcome,
        s.frames,
        s.final_error,
        s.final_pose_error_m,
        analytic.outcome,
        analytic.frames,
        analytic.final_pose_error_m,
        v.max_detections
    );
    print("predicted (used)", &v.tracker);
    print("last_seen (same images)", &v.shadow);

    assert_eq!(v.tracker.tracker, "predicted");
    assert_eq!(v.tracker.wrong_associations, 0, "{v:?}");
    let re_entries: usize = v.tracker.features.iter().map(|f| f.re_entries).sum();
    assert!(
        re_entries >= 2,
        "the features leave and re-enter the view: {v:?}"
    );
    for (i, f) in v.tracker.features.iter().enumerate() {
        assert_eq!(f.not_reacquired, 0, "feature {i}: {f:?}");
        assert_eq!(
            f.reacquisition_frames.len(),
            f.re_entries,
            "feature {i}: {f:?}"
        );
        assert!(
            f.max_reacquisition_frames.is_none_or(|m| m <= 1),
            "feature {i} re-acquired within 1 frame of re-entry: {f:?}"
        );
    }
    // the servo still converges, near where the analytic path ends
    assert!(s.converged, "{}", s.outcome);
    assert!(s.final_pose_error_m < 2e-3, "{}", s.final_pose_error_m);
    // the baseline, on the same images, re-acquires later or never
    let base = &v.shadow;
    assert_eq!(base.tracker, "last_seen");
    let base_late = base
        .features
        .iter()
        .any(|f| f.not_reacquired > 0 || f.max_reacquisition_frames.is_some_and(|m| m > 1));
    assert!(base_late || base.wrong_associations > 0, "{base:?}");
}

#[test]
fn baseline_tracker_in_the_loop() {
    let (mut scn, path) = scenario("paper-b-fov-pose-correction");
    scn.measurement.mode = MeasurementMode::Rendered;
    scn.measurement.tracker = TrackerKind::LastSeen;
    let out = run(&scn, &path);
    let s = &out.summary;
    let v = s.vision.as_ref().expect("rendered path reports");
    println!(
        "paper-b-fov-pose-correction, rendered, tracker = last_seen: {} in {} frames, final error {:.2e}, pose error {:.2e} m",
        s.outcome, s.frames, s.final_error, s.final_pose_error_m
    );
    print("last_seen (used)", &v.tracker);
    print("predicted (same images)", &v.shadow);
    assert_eq!(v.tracker.tracker, "last_seen");
    assert_eq!(v.shadow.wrong_associations, 0, "{v:?}");
}

#[test]
fn scenario_option_parses_validates_and_writes_a_sample() {
    let text = std::fs::read_to_string(bundled_path("paper-b-fov-pose-correction")).unwrap();
    let with = |extra: &str| format!("{text}\n[measurement]\n{extra}\n");
    let p = Path::new("rendered.toml");
    let scn = Scenario::from_str_at(
        &with("mode = \"rendered\"\ndot_radius = 0.006\ntracker = \"last_seen\"\ngate_px = 15.0\nclutter_px = [[10.0, 10.0, 3.0]]\nwrite_sample_image = true\nsample_frame = 3"),
        p,
    )
    .expect("parses");
    assert_eq!(scn.measurement.mode, MeasurementMode::Rendered);
    assert_eq!(scn.measurement.tracker, TrackerKind::LastSeen);
    let err = Scenario::from_str_at(&with("mode = \"rendered\"\ngate = 3.0"), p).unwrap_err();
    assert!(err.to_string().contains("unknown field `gate`"), "{err}");
    let err = Scenario::from_str_at(&with("gate_px = -1.0"), p).unwrap_err();
    assert!(err.to_string().contains("measurement.gate_px"), "{err}");
    let err = Scenario::from_str_at(&with("clutter_px = [[1.0, 2.0, 0.0]]"), p).unwrap_err();
    assert!(
        err.to_string().contains("measurement.clutter_px[0]"),
        "{err}"
    );
    // the default stays the analytic path, with no vision summary
    let (plain, path) = scenario("paper-a-reference");
    assert_eq!(plain.measurement.mode, MeasurementMode::Analytic);
    let out = run(&plain, &path);
    assert!(out.summary.vision.is_none() && out.sample_image.is_none());
    // a short run writes sample.png beside summary.json, which has the metrics
    let mut scn = scn;
    scn.stop.max_iterations = 10;
    let out = run(&scn, p);
    let img = out.sample_image.as_ref().expect("asked for");
    assert_eq!((img.width(), img.height()), (640, 480));
    let dir = std::env::temp_dir().join(format!("vs-sim-vision-{}", std::process::id()));
    let run_dir = vs_sim::write_run(&dir, &out, &scn, None).unwrap();
    let png = std::fs::read(run_dir.join("sample.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let json = std::fs::read_to_string(run_dir.join("summary.json")).unwrap();
    assert!(json.contains("\"wrong_associations\""), "{json}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn clutter_dot_and_noise_on_the_target() {
    // a fifth dot at the target's centre (5 cm from every feature: 30 px or
    // more at the start, 80 px at the end) and sensor noise: seen every frame,
    // never taken for a feature by the predicted tracker
    let (mut scn, path) = scenario("paper-b-fov-pose-correction");
    scn.measurement.mode = MeasurementMode::Rendered;
    scn.measurement.clutter = vec![[0.0, 0.0, 0.0]];
    scn.measurement.image_noise_sigma = 3.0;
    let out = run(&scn, &path);
    let s = &out.summary;
    let v = s.vision.as_ref().expect("rendered path reports");
    print("predicted, clutter + noise", &v.tracker);
    print("last_seen, clutter + noise", &v.shadow);
    assert_eq!(v.max_detections, 5, "the clutter dot is detected");
    assert_eq!(v.tracker.wrong_associations, 0, "{v:?}");
    assert!(s.converged, "{}", s.outcome);
}
