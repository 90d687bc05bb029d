//! The predictive controller (`[control] law = "mpc"`) on the paper's
//! experiments: in the +-0.12 window of B no feature ever leaves the field
//! of view (no frame with a predicted feature) and the servo reaches the
//! desired pose, eye-in-hand and free-flying; under the sheet (an occlusion
//! no motion avoids) it still converges, the hidden features predicted.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use vs_sim::bundled::source_path;
use vs_sim::{RunOutput, Scenario, Simulation};

fn run(name: &str) -> RunOutput {
    let path = source_path(name);
    let (scn, path) = Scenario::from_file(&path).expect("scenario parses");
    let out = Simulation::new(&scn, &path)
        .expect("scenario builds")
        .run(false)
        .expect("runs");
    eprintln!("{name}: {:?}\n{:?}", out.summary, out.mpc);
    out
}

fn check_b(name: &str) {
    let out = run(name);
    let s = &out.summary;
    assert!(s.converged, "{name}: {:?}", s.outcome);
    assert_eq!(s.predicted_frames, 0, "{name}: a feature left the window");
    assert!(
        s.final_pose_error_m < 1e-3,
        "{name}: {} m",
        s.final_pose_error_m
    );
    assert!(
        s.final_pose_error_rad < 1e-2,
        "{name}: {} rad",
        s.final_pose_error_rad
    );
    let mpc = out.mpc.expect("the MPC drove the run");
    assert!(mpc.solved_frames > 0, "{name}: {mpc:?}");
}

#[test]
fn b_eye_in_hand_keeps_every_feature_in_the_window() {
    check_b("mpc-b-eye-in-hand");
}

#[test]
fn b_free_flying_keeps_every_feature_in_the_window() {
    check_b("mpc-b-free");
}

#[test]
fn sheet_still_converges() {
    let out = run("mpc-b-sheet");
    let s = &out.summary;
    assert!(s.converged, "{:?}", s.outcome);
    // the sheet hides all four points from t = 0.6 s: they are predicted
    // meanwhile (the servo converges under the sheet, on the predictions)
    assert!(s.predicted_frames >= 20, "{}", s.predicted_frames);
    assert!(s.final_pose_error_m < 1e-3, "{} m", s.final_pose_error_m);
}

#[test]
fn eye_to_hand_grasp_converges() {
    let out = run("mpc-c-eye-to-hand");
    let s = &out.summary;
    assert!(s.converged, "{:?}", s.outcome);
    assert_eq!(s.tasks_completed, 2);
    assert!(s.final_pose_error_m < 1e-3, "{} m", s.final_pose_error_m);
}

#[test]
fn law_mpc_needs_a_pose_model() {
    let path = source_path("mpc-b-free");
    let (mut scn, path) = Scenario::from_file(&path).expect("scenario parses");
    scn.scheme = vs_predict::Scheme::IMAGE_PRED_POSE_CORR;
    let e = Simulation::new(&scn, &path).unwrap_err();
    assert!(e.to_string().contains("control.law"), "{e}");
}
