//! The paper's claims (section IV), asserted on the bundled scenarios.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use vs_sim::bundled::source_path as bundled_path;
use vs_sim::{RunOutput, Scenario, Simulation};

fn run(name: &str) -> RunOutput {
    let path = bundled_path(name);
    let (scn, path) = Scenario::from_file(&path).expect("bundled scenario parses");
    let out = Simulation::new(&scn, &path)
        .expect("bundled scenario builds")
        .run(true)
        .expect("runs");
    eprintln!("{name}: {:?}", out.summary);
    out
}

/// Frames with at least one feature predicted.
fn predicted_frames(out: &RunOutput) -> usize {
    out.log
        .frames
        .iter()
        .filter(|f| f.measured.iter().any(|m| !m))
        .count()
}

fn check_reference(name: &str) {
    let out = run(name);
    let s = &out.summary;
    assert!(s.converged, "{name}: {}", s.outcome);
    // the stop rule is ||e|| < 5e-5 for 5 frames: the claim is ||e|| < 1e-4
    assert!(
        s.final_error < 1e-4,
        "{name}: final error {}",
        s.final_error
    );
    assert_eq!(predicted_frames(&out), 0, "{name}: nothing is hidden");
    assert!(
        s.final_pose_error_m < 1e-3,
        "{name}: {} m",
        s.final_pose_error_m
    );
}

#[test]
fn a_reference_converges_free_flying() {
    check_reference("free-a-reference");
}

#[test]
fn a_reference_converges_eye_in_hand() {
    check_reference("paper-a-reference");
}

/// B with (11): converges, depth error below 1 mm, prediction error during the
/// occlusion below 2 px, and features really leave the window (>= 50 frames).
/// B with (9): the prediction drifts (>= 10 x the error of (11)) and the servo
/// ends away from the desired pose or fails to converge.
fn check_fov(pose_corr: &str, image_corr: &str) {
    let good = run(pose_corr);
    let g = &good.summary;
    assert!(g.converged, "{pose_corr}: {}", g.outcome);
    assert!(g.final_error < 1e-4, "{pose_corr}: {}", g.final_error);
    assert!(
        g.final_depth_error_m < 1e-3,
        "{pose_corr}: depth {}",
        g.final_depth_error_m
    );
    let g_pred = g.max_prediction_error_px.expect("features were predicted");
    assert!(g_pred < 2.0, "{pose_corr}: prediction error {g_pred} px");
    assert!(
        predicted_frames(&good) >= 50,
        "{pose_corr}: {} predicted frames",
        predicted_frames(&good)
    );

    let bad = run(image_corr);
    let b = &bad.summary;
    let b_pred = b.max_prediction_error_px.expect("features were predicted");
    assert!(
        b_pred >= 10.0 * g_pred,
        "{image_corr}: {b_pred} px vs {g_pred} px"
    );
    assert!(
        !b.converged || b.final_pose_error_m > 0.05,
        "{image_corr}: converged to {} m",
        b.final_pose_error_m
    );
}

#[test]
fn b_fov_free_flying() {
    check_fov("free-b-fov-pose-correction", "free-b-fov-image-correction");
}

#[test]
fn b_fov_eye_in_hand() {
    check_fov(
        "paper-b-fov-pose-correction",
        "paper-b-fov-image-correction",
    );
}

/// The long occlusion by a sheet: (11) still converges.
#[test]
fn b_sheet_converges() {
    let out = run("paper-b-sheet");
    let s = &out.summary;
    assert!(s.converged, "{}", s.outcome);
    assert!(s.final_error < 1e-4);
    // all four features hidden at once for a long stretch
    let all_hidden = out
        .log
        .frames
        .iter()
        .filter(|f| f.measured.iter().all(|m| !m))
        .count();
    assert!(all_hidden >= 50, "{all_hidden} frames fully occluded");
}

/// C: both tasks complete, with features outside the window during the first.
#[test]
fn c_eye_to_hand_grasp() {
    let out = run("paper-c-eye-to-hand-grasp");
    let s = &out.summary;
    assert!(s.converged, "{}", s.outcome);
    assert_eq!(s.tasks_completed, 2);
    let hidden_in_first = out
        .log
        .frames
        .iter()
        .filter(|f| f.task == 0 && f.measured.iter().any(|m| !m))
        .count();
    assert!(
        hidden_in_first > 0,
        "no feature left the window during task 1"
    );
}

/// Free-flying camera, exact motion, CURRENT interaction matrix with the true
/// depth (correct model, exact pose prediction): the error decays as
/// `(1 - lambda tau)^k` to first order. Per frame the ratio of successive
/// errors is `1 - lambda tau + O((lambda tau)^2)`: 4e-4 here, plus the
/// curvature of the feature trajectories; 2e-3 bounds both.
#[test]
fn current_decays_geometrically() {
    let text = r#"
        period = 0.04
        [target]
        points = [[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]]
        c_m_o = [-0.072, -0.035, 1.21, -0.35, 0.34, 0.050]
        model_c_m_o = [-0.072, -0.035, 1.21, -0.35, 0.34, 0.050]
        [[task]]
        desired_c_m_o = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]
        [scheme]
        prediction = { pose = "exact" }
        correction = { image_pose = {} }
        [control]

        interaction = "current"
        [stop]
        eps = 1e-6
        max_iterations = 300
    "#;
    let path = std::path::Path::new("current.toml");
    let scn = Scenario::from_str_at(text, path).expect("parses");
    let out = Simulation::new(&scn, path)
        .expect("builds")
        .run(true)
        .expect("runs");
    let e: Vec<f64> = out.log.frames.iter().map(|f| f.err_norm).collect();
    let expected = 1.0 - 0.5 * 0.04;
    for k in 0..200 {
        let ratio = e[k + 1] / e[k];
        assert!((ratio - expected).abs() < 2e-3, "frame {k}: ratio {ratio}");
    }
    let closed_form = e[0] * expected.powi(200);
    assert!(
        (e[200] / closed_form - 1.0).abs() < 0.1,
        "{} vs {}",
        e[200],
        closed_form
    );
}

/// The arm's joints are logged (`q{j}`, `qd{j}`), the URDF's velocity limits
/// hold on every frame, and a joint that leaves its position limits ends the
/// run with `joint_limit` naming it.
#[test]
fn joints_are_logged_limited_and_checked() {
    use vs_sim::RunOutcome;
    let (scn, path) = Scenario::from_file(&bundled_path("paper-a-reference")).expect("bundled");
    let out = Simulation::new(&scn, &path)
        .expect("builds")
        .run(true)
        .expect("runs");
    let log = &out.log;
    assert_eq!(log.joint_names.len(), 6);
    let header = log.header();
    assert!(header.contains(&"q0".to_string()) && header.contains(&"qd5".to_string()));
    let chain = vs_robot::BundledRobot::Ur5.chain().expect("ur5");
    let limits = chain.velocity_limits();
    let mut fastest: f64 = 0.0;
    for f in &log.frames {
        assert_eq!((f.q.len(), f.q_dot.len()), (6, 6));
        for (v, max) in f.q_dot.iter().zip(limits) {
            // the scaling divides by the largest ratio: a few ulps above at most
            assert!(v.abs() <= max * (1.0 + 1e-12), "{v} > {max}");
            fastest = fastest.max(v.abs());
        }
    }
    assert!(fastest > 0.0);
    // q of the next frame is q + tau q_dot of this one (the Euler step of the world)
    for w in log.frames.windows(2) {
        for j in 0..6 {
            let want = w[0].q[j] + scn.period * w[0].q_dot[j];
            assert!((w[1].q[j] - want).abs() < 1e-12, "joint {j}");
        }
    }

    // the same run with the shoulder pan limited to +-0.01 rad
    let dir = std::env::temp_dir().join(format!("vs-sim-joint-limit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let urdf = vs_robot::BundledRobot::Ur5.urdf().replacen(
        r#"lower="-6.28318530718" upper="6.28318530718" velocity="3.15""#,
        r#"lower="-0.01" upper="0.01" velocity="3.15""#,
        1,
    );
    std::fs::write(dir.join("tight.urdf"), urdf).expect("write");
    let mut tight = scn.clone();
    if let vs_sim::RigSpec::EyeInHand { robot, .. } = &mut tight.rig {
        *robot = "tight.urdf".to_string();
    }
    let file = dir.join("tight.toml");
    let out = Simulation::new(&tight, &file)
        .expect("builds")
        .run(true)
        .expect("runs");
    match &out.summary.outcome {
        RunOutcome::JointLimit {
            joint,
            position,
            lower,
            upper,
        } => {
            assert_eq!(joint, "shoulder_pan_joint");
            assert!(
                position.abs() > 0.01
                    && (*lower + 0.01).abs() < 1e-15
                    && (*upper - 0.01).abs() < 1e-15
            );
        }
        other => panic!("expected a joint limit, got {other}"),
    }
    assert!(!out.summary.converged && out.summary.frames < 580);
    std::fs::remove_dir_all(&dir).ok();
}

/// The main job's verdict: every bundled scenario ends as it expects (the
/// paper's failing scheme, B with correction (9), expects its failure), so
/// `vs-sim` with no command exits 0.
#[test]
fn every_bundled_scenario_ends_as_it_expects() {
    for f in vs_sim::bundled::SCENARIOS {
        let out = run(f.name);
        let s = &out.summary;
        assert!(
            s.as_expected(),
            "{}: {} (expected {:?})",
            f.name,
            s.outcome,
            s.expected
        );
        let fails = f.name.ends_with("b-fov-image-correction");
        assert_eq!(
            s.expected == ["converged"],
            !fails,
            "{}: {:?}",
            f.name,
            s.expected
        );
    }
}
