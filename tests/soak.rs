//! Soak of the library's per-frame loop (vs-predict's correct and predict,
//! vs-control's law (14)) over many frames of each of the paper's four schemes
//! and of the pose correction with recovery, while the features flicker
//! (each hidden at random) and then all go missing for stretches, and the
//! target drifts so that the camera never stops moving: every output stays
//! finite and nothing is allocated after setup (vs-testkit's counting
//! allocator over the whole run).
//!
//! The short version (10^4 frames per scheme) is in the normal suite; the
//! full one (10^6 frames per scheme) is ignored by default:
//!
//! `nice -n 10 cargo test --release --test soak -- --ignored`
//!
//! (its time is in docs/limits.md).

// Fixtures are built from constants: a failure is a bug of the test itself.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vs_control::{Ibvs, IbvsConfig, IbvsData, Mount, Status, StopOutcome, StopRule, Task};
use vs_geom::{ImagePoint, Pose, Twist, project_points};
use vs_predict::{
    Correction, Estimator, EstimatorData, Measurements, Motion, PoseIntegrator, Prediction, Scheme,
};

#[global_allocator]
static GLOBAL: vs_testkit::CountingAllocator = vs_testkit::CountingAllocator;

/// What a soak of one scheme saw.
#[derive(Debug, Default)]
struct Soak {
    frames: usize,
    /// `correct` or `predict` refused the frame (a model point behind the
    /// camera, too few features...): the loop goes on from the last estimate,
    /// re-initialising the estimator from the true pose's neighbourhood as a
    /// caller would.
    refused: usize,
    /// Frames the law finished (converged, diverged...) and was resumed.
    resumed: usize,
    /// Of those, the frames it finished as diverged (`||e||` above
    /// `diverge_above`).
    diverged: usize,
    /// Frames whose twist the law saturated (its saturation factor below 1).
    saturated: usize,
    /// Frames where a true point was at or behind the camera (the camera
    /// lost the target in the world): the episode restarts from the initial
    /// pose, estimator re-initialised, as a new run would.
    lost: usize,
    allocations: u64,
    largest_twist: f64,
}

/// The paper's square, metres.
fn square() -> Vec<Point3<f64>> {
    vec![
        Point3::new(-0.05, -0.05, 0.0),
        Point3::new(0.05, -0.05, 0.0),
        Point3::new(0.05, 0.05, 0.0),
        Point3::new(-0.05, 0.05, 0.0),
    ]
}

fn schemes() -> Vec<Scheme> {
    let mut s = Scheme::PAPER.to_vec();
    s.push(Scheme {
        prediction: Prediction::Pose(PoseIntegrator::Exact),
        correction: Correction::IMAGE_POSE_RECOVERY,
    });
    s
}

/// Runs `frames` frames of `scheme`: 200 frames all measured, 300 flickering
/// (each point measured with probability 0.6), 100 with nothing measured, in
/// turn; the target drifts on a slow circle (1 cm/s, 0.05 rad/s) that the
/// estimator does not know about.
fn soak(scheme: Scheme, frames: usize) -> Soak {
    let tau = 0.04;
    let o_points = square();
    let n = o_points.len();
    let c_m_o0 = Pose::from_vector6(&[-0.072, -0.035, 1.21, -0.35, 0.34, 0.05]).unwrap();
    let star = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]).unwrap();
    let task = Task::from_pose(&star, &o_points).unwrap();
    let stop = StopRule {
        max_iterations: usize::MAX,
        ..Default::default()
    };
    let ibvs = Ibvs::new(IbvsConfig::default(), vec![task], stop).unwrap();
    let est = Estimator::new(o_points.clone(), scheme).unwrap();
    let mut data = EstimatorData::new(&est, &c_m_o0).unwrap();
    let mut law = IbvsData::new(&ibvs);
    let mut meas = Measurements::new(n);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut s = vec![ImagePoint::default(); n];
    let mut z = vec![0.0; n];
    let mut c_m_o = c_m_o0;
    let mut soak = Soak::default();
    let tracking = vs_testkit::track();
    for k in 0..frames {
        // the true features; a point behind the camera restarts the episode
        if project_points(&c_m_o, &o_points, &mut s, &mut z).is_err() {
            soak.lost += 1;
            c_m_o = c_m_o0;
            data.reset(&est, &c_m_o).unwrap();
            project_points(&c_m_o, &o_points, &mut s, &mut z).unwrap();
        }
        meas.set_all(&s);
        match k % 600 {
            0..200 => {}
            200..500 => {
                for i in 0..n {
                    if !rng.random_bool(0.6) {
                        meas.hide(i);
                    }
                }
            }
            _ => meas.hide_all(),
        }
        let corrected = est.correct(&mut data, &meas);
        let twist = match corrected {
            Ok(_) => {
                let f = data.estimate();
                for i in 0..n {
                    let p = f.point(i);
                    assert!(
                        p.x.is_finite() && p.y.is_finite(),
                        "{} frame {k}",
                        scheme.name()
                    );
                }
                let out = ibvs
                    .control(&mut law, f, k as f64 * tau, Mount::EyeInHand)
                    .unwrap();
                assert!(out.error_norm.is_finite(), "{} frame {k}", scheme.name());
                if out.status == Status::Finished(StopOutcome::Diverged) {
                    soak.diverged += 1;
                }
                if out.saturation < 1.0 {
                    soak.saturated += 1;
                }
                if out.status.is_finished() {
                    law.resume();
                    soak.resumed += 1;
                }
                out.twist
            }
            Err(_) => {
                soak.refused += 1;
                data.reset(&est, &c_m_o).unwrap();
                Twist::zero()
            }
        };
        let v = twist.to_vector6();
        assert!(
            v.iter().all(|x| x.is_finite()),
            "{} frame {k}",
            scheme.name()
        );
        soak.largest_twist = soak.largest_twist.max(v.amax());
        if est
            .predict(&mut data, &Motion::Twist { c_v: twist, tau })
            .is_err()
        {
            soak.refused += 1;
            data.reset(&est, &c_m_o).unwrap();
        }
        // the camera moves with the twist, the target drifts
        let t = k as f64 * tau;
        let drift = Twist::new(
            [0.01 * (0.3 * t).cos(), 0.01 * (0.3 * t).sin(), 0.0],
            [0.0, 0.0, 0.05 * (0.1 * t).sin()],
        );
        c_m_o = twist.exp(tau).inverse() * c_m_o * drift.exp(tau);
        soak.frames += 1;
    }
    soak.allocations = tracking.count() as u64;
    drop(tracking);
    soak
}

fn check(frames: usize) {
    for scheme in schemes() {
        let r = soak(scheme, frames);
        eprintln!("{}: {r:?}", scheme.name());
        assert_eq!(r.frames, frames);
        assert_eq!(r.allocations, 0, "{}: {r:?}", scheme.name());
        // the law's output is saturated (0.5 m/s, 1 rad/s by default, with
        // margin): a finite but runaway estimate would show here
        assert!(r.largest_twist < 10.0, "{}: {r:?}", scheme.name());
        // every scheme that corrects the pose, and the image scheme whose
        // model the measurements reset, holds: no loss, no refused frame, no
        // divergence, no saturated frame. Correction (9) with pose prediction
        // (8) is not meant to: it never corrects the pose model, so the
        // target's unmodelled drift accumulates in it (docs/limits.md); its
        // counts are printed, not asserted.
        if scheme != Scheme::POSE_PRED_IMAGE_CORR {
            assert_eq!(
                (r.lost, r.refused, r.diverged, r.saturated),
                (0, 0, 0, 0),
                "{}: {r:?}",
                scheme.name()
            );
        }
    }
}

/// 10^4 frames per scheme (16 cycles of measured, flickering and missing).
#[test]
fn soak_short() {
    check(10_000);
}

/// 10^6 frames per scheme; the command and its time are in docs/limits.md.
#[test]
#[ignore = "10^6 frames per scheme: run with --ignored (docs/limits.md)"]
fn soak_million_frames() {
    check(1_000_000);
}
