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
    // the sheet hides all four points for t in [0.6, 3.6) s: they are
    // predicted meanwhile (the servo reaches the goal under the sheet, on the
    // predictions), and the default rule converges once they are measured
    assert!(s.predicted_frames >= 20, "{}", s.predicted_frames);
    assert!(s.frames as f64 * 0.04 > 3.6, "{} frames", s.frames);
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

/// `[output] mpc_horizons` keeps the controller's planned feature
/// trajectories of the frames it names (each `Np` steps, each one period
/// from the previous, so a few pixels; at frame 10, once the pose model has
/// been corrected, the first step is near the frame's features) and the
/// image-plane figure draws them; without `law = "mpc"` it is refused.
#[test]
fn planned_horizons_are_kept_and_drawn() {
    let path = source_path("mpc-b-free");
    let text = std::fs::read_to_string(&path).expect("reads");
    let text = format!("{text}\n[output]\nmpc_horizons = [0, 10, 1000000]\n");
    let scn = Scenario::from_str_at(&text, &path).expect("parses");
    let sim = Simulation::new(&scn, &path).expect("builds");
    let out = sim.run(true).expect("runs");
    // frame 10^6 is never reached
    let ks: Vec<usize> = out.log.horizons.iter().map(|h| h.k).collect();
    assert_eq!(ks, [0, 10]);
    let np = scn.mpc.unwrap_or_default().np;
    let cam = out.log.camera;
    for h in &out.log.horizons {
        assert_eq!(h.steps.len(), np);
        let px = |a: &vs_geom::ImagePoint, b: &vs_geom::ImagePoint| {
            (cam.px * (a.x - b.x)).hypot(cam.py * (a.y - b.y))
        };
        // one period of a servo moves a feature by a few pixels, far below 20 px
        for w in h.steps.windows(2) {
            for (a, b) in w[0].iter().zip(&w[1]) {
                assert!(a.is_finite() && b.is_finite());
                assert!(px(a, b) < 20.0, "frame {}: a step of {} px", h.k, px(a, b));
            }
        }
        if h.k == 10 {
            let frame = &out.log.frames[h.k];
            for (i, s) in h.steps[0].iter().enumerate() {
                let d = px(s, &frame.s[i]);
                assert!(d < 20.0, "frame 10: feature {i} planned {d} px away");
            }
        }
    }
    let dir = std::env::temp_dir().join(format!("vs-sim-mpc-plans-{}", std::process::id()));
    vs_sim::figures::write_figures(&out.log, &dir).expect("figures");
    let svg = std::fs::read_to_string(dir.join("image.svg")).expect("svg");
    assert!(svg.contains("MPC plan"));
    let _ = std::fs::remove_dir_all(&dir);

    let ibvs = std::fs::read_to_string(source_path("paper-b-fov-pose-correction")).expect("reads");
    let ibvs = format!("{ibvs}\n[output]\nmpc_horizons = [0]\n");
    let err = Scenario::from_str_at(&ibvs, &path).unwrap_err().to_string();
    assert!(err.contains("output.mpc_horizons"), "{err}");
}
