//! The default stop rule converges only on measured features; a servo whose
//! predictions reach `s*` while its points stay unmeasured ends `unconfirmed`
//! after the wait; the paper's printed rule (`require_measured = false`),
//! kept where a scenario says so, still converges on predictions.

#![allow(clippy::expect_used, clippy::unwrap_used)]

#[path = "common/good.rs"]
mod good;

use good::GOOD;
use std::path::Path;
use vs_sim::{RunOutcome, RunSummary, Scenario, Simulation, StopSpec};

/// The whole image hidden from the start (an occluder over 640 x 480).
const HIDDEN: &str =
    "[[visibility.occluder]]\nrect = { u_min = 0.0, v_min = 0.0, u_max = 640.0, v_max = 480.0 }\n";

/// GOOD with the pose prediction (8), so that hidden points are predicted
/// through the model, and `extra` in its `[stop]` table (the file's last).
fn pose_scenario(model: &str, stop_extra: &str, tail: &str) -> String {
    GOOD.replace(
        "model_c_m_o = [0.0, 0.0, 0.6, 0.0, 0.0, 0.1]",
        &format!("model_c_m_o = {model}"),
    )
    .replace(
        "prediction = \"image\"",
        "prediction = { pose = \"exact\" }",
    )
    .replace("eps = 1e-4", &format!("eps = 1e-4\n{stop_extra}"))
        + tail
}

/// The model of `cli.rs`'s off-target run: 5 cm, 0.3 m and 0.2 rad away
/// from the truth.
const WRONG: &str = "[0.05, 0.0, 0.9, 0.0, 0.0, 0.3]";
/// The model equal to the truth.
const RIGHT: &str = "[0.0, 0.0, 0.6, 0.0, 0.0, 0.1]";

fn run(text: &str) -> RunSummary {
    let path = Path::new("stop-rule.toml");
    let scn = Scenario::from_str_at(text, path).expect("parses");
    Simulation::new(&scn, path)
        .expect("builds")
        .run(false)
        .expect("runs")
        .summary
}

#[test]
fn default_is_measured_only() {
    let scn = Scenario::from_str_at(GOOD, Path::new("good.toml")).expect("parses");
    assert!(scn.stop.require_measured && scn.stop.rule().require_measured);
    assert_eq!(scn.stop.unconfirmed_wait, 250);
    let d = StopSpec::default();
    assert!(d.require_measured && d.unconfirmed_wait == scn.stop.unconfirmed_wait);
    // and the key is read: the paper's rule, and a wait
    let paper = Scenario::from_str_at(
        &pose_scenario(RIGHT, "require_measured = false\nunconfirmed_wait = 7", ""),
        Path::new("paper.toml"),
    )
    .expect("parses");
    assert!(!paper.stop.require_measured && !paper.stop.rule().require_measured);
    assert_eq!(paper.stop.unconfirmed_wait, 7);
    // a wait past the frame bound is refused by name
    let e = Scenario::from_str_at(
        &pose_scenario(RIGHT, "unconfirmed_wait = 10000000", ""),
        Path::new("bad.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("stop.unconfirmed_wait") && e.contains("bad.toml"),
        "{e}"
    );
}

/// A wrong model and every point out of sight: the predictions reach `s*`, the
/// real camera is elsewhere. The paper's rule calls it a convergence (off
/// target); the default rule waits, then ends the run `unconfirmed`, with the
/// four features unmeasured and predicted in view, at the frame where the
/// paper's rule stopped plus the wait.
#[test]
fn wrong_model_out_of_view_is_unconfirmed() {
    let paper = run(&pose_scenario(WRONG, "require_measured = false", HIDDEN));
    assert_eq!(paper.outcome.label(), "converged_off_target", "{paper:?}");
    for wait in [0, 30] {
        let s = run(&pose_scenario(
            WRONG,
            &format!("unconfirmed_wait = {wait}"),
            HIDDEN,
        ));
        match s.outcome {
            RunOutcome::Unconfirmed {
                unmeasured,
                in_view,
                frame,
            } => {
                assert_eq!((unmeasured, in_view), (4, 4), "{s:?}");
                // the paper's rule stopped on its frame `frame` (counting
                // from 0); the default one `wait` frames later
                assert_eq!(frame + 1, paper.frames, "{s:?}");
                assert_eq!(s.frames, paper.frames + wait, "{s:?}");
            }
            ref other => panic!("wait {wait}: {other:?}"),
        }
        assert!(!s.converged && s.frames_to_converge.is_none());
        assert!(s.final_pose_error_m > 0.05, "{s:?}");
        let text = s.outcome.to_string();
        assert!(
            text.contains("4 feature(s) unmeasured (4 predicted in view)"),
            "{text}"
        );
    }
    // the wait is bounded by the frame limit, which ends the run first
    let s = run(&pose_scenario(
        WRONG,
        &format!("max_iterations = {}", paper.frames + 10),
        HIDDEN,
    ));
    assert_eq!(s.outcome, RunOutcome::IterationLimit, "{s:?}");
}

/// The paper's printed rule, kept explicitly, converges on predictions: with
/// a right model and every point hidden the run converges on target on
/// predicted frames only. The default rule calls the same run unconfirmed
/// (the goal is hidden), and converges when the occlusion ends within the
/// wait (a transient occlusion of a right model).
#[test]
fn explicit_paper_rule_still_converges_on_predictions() {
    let paper = run(&pose_scenario(RIGHT, "require_measured = false", HIDDEN));
    assert_eq!(paper.outcome, RunOutcome::Converged, "{paper:?}");
    assert_eq!(paper.predicted_frames, paper.frames, "{paper:?}");
    let default = run(&pose_scenario(RIGHT, "", HIDDEN));
    assert_eq!(default.outcome.label(), "unconfirmed", "{default:?}");
    assert!(default.final_pose_error_m < 1e-3, "{default:?}");
    // the points come back 2 s after the predictions met the rule: within
    // the 250 frames (10 s) of the default wait
    let t_end = (paper.frames as f64) * 0.04 + 2.0;
    let transient = HIDDEN.to_string() + &format!("t_end = {t_end}\n");
    let s = run(&pose_scenario(RIGHT, "", &transient));
    assert_eq!(s.outcome, RunOutcome::Converged, "{s:?}");
    assert!(s.frames as f64 * 0.04 > t_end, "{s:?}");
}
