//! The estimator against exact motion and the paper's scenario: consistency of
//! the predictions, order of the Euler integrators, convergence of (11) from the
//! paper's wrong model, (9) leaving depth errors, partial visibility, bad input.

// Test helpers outside #[test] functions unwrap fixtures built from constants.
#![allow(clippy::unwrap_used)]

use nalgebra::Point3;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vs_geom::{ImagePoint, Pose, Twist};
mod common;

use common::{cloud, measured_all, project, random_twist, square};
use vs_predict::{
    Correction, Estimator, EstimatorData, FallbackReason, Measurements, Motion, PoseIntegrator,
    Prediction, Scheme,
};

use vs_testkit::fixtures::{x_true, x_wrong};

fn max_feature_error(data: &EstimatorData, s: &[ImagePoint], z: &[f64]) -> (f64, f64) {
    let mut es: f64 = 0.0;
    let mut ez: f64 = 0.0;
    for (f, (si, zi)) in data.estimate().iter().zip(s.iter().zip(z)) {
        es = es.max((f.s.x - si.x).abs()).max((f.s.y - si.y).abs());
        ez = ez.max((f.z - zi).abs());
    }
    (es, ez)
}

/// Exact-motion consistency: a correct initial model and the exact integrator
/// follow the truth over 1000 frames of random bounded camera motion. The truth
/// moves the camera in a world frame (`wMc <- wMc exp(tau v^)`), a different
/// composition order from the estimator's `exp(-tau v^) cMo`, so agreement is
/// not by construction. 1e-9: each frame adds a few eps of rounding to poses of
/// order 1, and 1000 frames stay below 1e-12 in practice; 1e-9 is the issue's
/// bound.
#[test]
fn exact_motion_consistency_1000_frames() {
    let pts = cloud();
    for scheme in [
        Scheme::POSE_PRED_POSE_CORR,
        Scheme::POSE_PRED_IMAGE_CORR,
        Scheme::IMAGE_PRED_POSE_CORR,
    ] {
        let est = Estimator::new(pts.clone(), scheme).unwrap();
        let mut data = EstimatorData::new(&est, &x_true()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let w_m_o = Pose::from_vector6(&[0.3, -0.2, 0.5, 0.2, 0.1, -0.3]).unwrap();
        let mut w_m_c = w_m_o * x_true().inverse();
        let mut meas = Measurements::new(pts.len());
        let tau = 0.04;
        let mut worst: f64 = 0.0;
        for _ in 0..1000 {
            meas.hide_all();
            let r = est.correct(&mut data, &meas).unwrap();
            assert_eq!(r.measured, 0);
            let c_v = random_twist(&mut rng, 0.05, 0.2);
            est.predict(&mut data, &Motion::Twist { c_v, tau }).unwrap();
            w_m_c = w_m_c * c_v.exp(tau);
            let c_m_o = w_m_c.inverse() * w_m_o;
            let (dt, dr) = data.c_m_o_model().unwrap().distance(&c_m_o);
            worst = worst.max(dt).max(dr);
            if matches!(scheme.prediction, Prediction::Pose(_)) {
                let (s, z) = project(&c_m_o, &pts);
                let (es, ez) = max_feature_error(&data, &s, &z);
                worst = worst.max(es).max(ez);
            }
        }
        eprintln!("exact motion, {}: worst error {worst:e}", scheme.name());
        assert!(worst < 1e-9, "{}: {worst:e}", scheme.name());
    }
}

/// Runs the model over a total time of 1 s of piecewise-constant random twists
/// (20 segments of 50 ms), with `substeps` prediction steps per segment, and
/// returns the final max feature error against the exact motion.
fn euler_error(scheme: Scheme, substeps: usize) -> f64 {
    let pts = cloud();
    let est = Estimator::new(pts.clone(), scheme).unwrap();
    let mut data = EstimatorData::new(&est, &x_true()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut c_m_o = x_true();
    let seg = 0.05;
    let tau = seg / substeps as f64;
    for _ in 0..20 {
        let c_v = random_twist(&mut rng, 0.2, 0.5);
        for _ in 0..substeps {
            est.predict(&mut data, &Motion::Twist { c_v, tau }).unwrap();
        }
        c_m_o = c_v.exp(seg).inverse() * c_m_o;
    }
    let (s, z) = project(&c_m_o, &pts);
    let (es, ez) = max_feature_error(&data, &s, &z);
    es.max(ez)
}

/// The Euler integrators, (4)(5) and the paper's first-order (8), are first
/// order: halving tau halves the error, within 10 %. The exact integrator has no
/// discretisation error at all.
#[test]
fn euler_integrators_are_first_order() {
    let image = Scheme::IMAGE_PRED_IMAGE_CORR;
    let euler = Scheme {
        prediction: Prediction::Pose(PoseIntegrator::Euler),
        correction: Correction::Image,
    };
    for scheme in [image, euler] {
        let e1 = euler_error(scheme, 4);
        let e2 = euler_error(scheme, 8);
        let e4 = euler_error(scheme, 16);
        let (r1, r2) = (e1 / e2, e2 / e4);
        eprintln!(
            "{}: errors {e1:e} {e2:e} {e4:e}, ratios {r1:.3} {r2:.3}",
            scheme.name()
        );
        assert!(
            e1 > 1e-6,
            "{}: error {e1:e} too small to measure",
            scheme.name()
        );
        assert!(
            (1.8..=2.2).contains(&r1) && (1.8..=2.2).contains(&r2),
            "{}: errors {e1:e} {e2:e} {e4:e}, ratios {r1} {r2}",
            scheme.name()
        );
    }
    // the exact integrator: rounding only, whatever the step
    let exact = euler_error(Scheme::POSE_PRED_IMAGE_CORR, 4);
    assert!(exact < 1e-12, "{exact:e}");
}

/// From the paper's wrong model, repeated (11) with a static camera converge to
/// the true pose (1e-9 within 50 frames), for both predictions; the depth
/// errors vanish too.
#[test]
fn wrong_model_converges_under_11() {
    let pts = square();
    let (meas, s, z) = measured_all(&x_true(), &pts);
    for scheme in [Scheme::POSE_PRED_POSE_CORR, Scheme::IMAGE_PRED_POSE_CORR] {
        let est = Estimator::new(pts.clone(), scheme).unwrap();
        let mut data = EstimatorData::new(&est, &x_wrong()).unwrap();
        let (_, ez0) = max_feature_error(&data, &s, &z);
        assert!(ez0 > 0.5, "the wrong model starts 0.8 m off in depth");
        let mut converged_at = None;
        let mut last_err = f64::INFINITY;
        for k in 0..50 {
            let r = est.correct(&mut data, &meas).unwrap();
            assert!(r.pose_corrected, "frame {k}: {r:?}");
            assert_eq!(r.iterations, 1);
            let (dt, dr) = data.c_m_o_model().unwrap().distance(&x_true());
            last_err = dt.max(dr);
            if last_err < 1e-9 && converged_at.is_none() {
                converged_at = Some(k);
            }
            // measured features are the measurements; depths come from the pose
            assert!(data.estimate().iter().all(|f| f.measured));
            est.predict(
                &mut data,
                &Motion::Twist {
                    c_v: Twist::zero(),
                    tau: 0.04,
                },
            )
            .unwrap();
        }
        assert!(last_err < 1e-9, "{}: {last_err:e}", scheme.name());
        let at = converged_at.unwrap();
        eprintln!(
            "{}: pose error < 1e-9 after frame {at}, final {last_err:e}",
            scheme.name()
        );
        assert!(at < 50, "{}", scheme.name());
        let (_, ez) = max_feature_error(&data, &s, &z);
        assert!(ez < 1e-9, "{}: depth error {ez:e}", scheme.name());
    }
}

/// Several Gauss-Newton iterations per frame converge within one frame.
#[test]
fn iterated_11_converges_in_one_frame() {
    let pts = square();
    let (meas, _, _) = measured_all(&x_true(), &pts);
    let scheme = Scheme {
        prediction: Prediction::Pose(PoseIntegrator::Exact),
        correction: Correction::ImagePose {
            iterations: 50,
            tolerance: 1e-13,
            robust: None,
            recovery: false,
        },
    };
    let est = Estimator::new(pts, scheme).unwrap();
    let mut data = EstimatorData::new(&est, &x_wrong()).unwrap();
    let r = est.correct(&mut data, &meas).unwrap();
    eprintln!("iterated: {r:?}");
    assert!(
        r.pose_corrected && r.iterations > 1 && r.iterations < 50,
        "{r:?}"
    );
    assert!(r.residual <= 1e-13 && r.innovation > 1e-2, "{r:?}");
    let (dt, dr) = data.c_m_o_model().unwrap().distance(&x_true());
    assert!(dt < 1e-9 && dr < 1e-9);
}

/// (9) leaves the depth errors exactly as they were (static camera, all
/// measured): the image is corrected, the depth is not.
#[test]
fn correction_9_leaves_depth_errors() {
    let pts = square();
    let (meas, s, z) = measured_all(&x_true(), &pts);
    for scheme in [Scheme::IMAGE_PRED_IMAGE_CORR, Scheme::POSE_PRED_IMAGE_CORR] {
        let est = Estimator::new(pts.clone(), scheme).unwrap();
        let mut data = EstimatorData::new(&est, &x_wrong()).unwrap();
        let z0: Vec<f64> = data.estimate().iter().map(|f| f.z).collect();
        for _ in 0..50 {
            let r = est.correct(&mut data, &meas).unwrap();
            assert!(!r.pose_corrected && r.fallback.is_none() && r.iterations == 0);
            let (es, _) = max_feature_error(&data, &s, &z);
            assert!(es < 1e-15, "measured features are the measurements");
            est.predict(
                &mut data,
                &Motion::Twist {
                    c_v: Twist::zero(),
                    tau: 0.04,
                },
            )
            .unwrap();
        }
        for (f, (z0i, zi)) in data.estimate().iter().zip(z0.iter().zip(&z)) {
            // a zero twist leaves the depth model bit for bit
            assert!((f.z - z0i).abs() < 1e-15, "{}", scheme.name());
            assert!((f.z - zi).abs() > 0.5, "the depth error is still there");
        }
        if let Some(p) = data.c_m_o_model() {
            let (dt, _) = p.distance(&x_wrong());
            assert!(dt < 1e-15, "(9) never moves the pose model");
        }
    }
}

/// The sign of the pose update: one step of (10)(11) from a small error
/// shrinks it quadratically (a wrong sign would double it).
#[test]
fn pose_update_sign() {
    let pts = cloud();
    let (meas, _, _) = measured_all(&x_true(), &pts);
    let est = Estimator::new(pts, Scheme::POSE_PRED_POSE_CORR).unwrap();
    let off = Twist::new([0.01, -0.005, 0.02], [0.01, -0.02, 0.005]).exp(1.0);
    let model = off.inverse() * x_true();
    let mut data = EstimatorData::new(&est, &model).unwrap();
    let (dt0, dr0) = model.distance(&x_true());
    est.correct(&mut data, &meas).unwrap();
    let (dt1, dr1) = data.c_m_o_model().unwrap().distance(&x_true());
    assert!(
        dt1 < 0.02 * dt0 && dr1 < 0.02 * dr0,
        "{dt0} {dr0} -> {dt1} {dr1}"
    );
}

/// Partial visibility: 3 of 4 measured still correct the pose; 2 measured, the
/// pose correction is skipped and reported; 0 measured, prediction only.
#[test]
fn partial_visibility_3_2_0() {
    let pts = square();
    let (s, z) = project(&x_true(), &pts);
    let est = Estimator::new(pts.clone(), Scheme::POSE_PRED_POSE_CORR).unwrap();
    // a model 2 cm and ~0.05 rad off
    let off = Twist::new([0.02, -0.01, 0.015], [0.03, -0.04, 0.02]).exp(1.0);
    let model = off.inverse() * x_true();
    let mut meas = Measurements::new(4);

    // 3 measured: the pose converges, and so does the hidden feature's prediction
    let mut data = EstimatorData::new(&est, &model).unwrap();
    for i in 0..3 {
        meas.set(i, s[i]);
    }
    meas.hide(3);
    for _ in 0..20 {
        let r = est.correct(&mut data, &meas).unwrap();
        assert!(
            r.pose_corrected && r.fallback.is_none() && r.measured == 3,
            "{r:?}"
        );
        est.predict(
            &mut data,
            &Motion::Twist {
                c_v: Twist::zero(),
                tau: 0.04,
            },
        )
        .unwrap();
    }
    let (dt, dr) = data.c_m_o_model().unwrap().distance(&x_true());
    assert!(dt < 1e-9 && dr < 1e-9, "{dt:e} {dr:e}");
    let (es, ez) = max_feature_error(&data, &s, &z);
    assert!(es < 1e-9 && ez < 1e-9, "{es:e} {ez:e}");

    // 2 measured: fallback to (9), reported; the pose is untouched
    let mut data = EstimatorData::new(&est, &model).unwrap();
    meas.hide(2);
    let before = data.clone();
    let r = est.correct(&mut data, &meas).unwrap();
    assert_eq!(
        r.fallback,
        Some(FallbackReason::TooFewPoints {
            visible: 2,
            required: 3
        })
    );
    assert!(!r.pose_corrected && r.measured == 2);
    assert_eq!(data.last_correction(), Some(&r));
    assert_eq!(data.c_m_o_model(), before.c_m_o_model());
    for i in 0..4 {
        let f = data.estimate().get(i);
        assert_eq!(f.measured, i < 2);
        if i < 2 {
            assert_eq!(f.s, s[i]);
        } else {
            assert_eq!(f.s, before.estimate().get(i).s);
        }
        assert_eq!(f.z, before.estimate().get(i).z, "(9) leaves depths");
    }

    // 0 measured: prediction only
    meas.hide_all();
    let before = data.clone();
    let r = est.correct(&mut data, &meas).unwrap();
    assert_eq!(
        r.fallback,
        Some(FallbackReason::TooFewPoints {
            visible: 0,
            required: 3
        })
    );
    assert_eq!(r.residual, 0.0);
    for (a, b) in data.estimate().iter().zip(before.estimate().iter()) {
        assert_eq!((a.s, a.z, a.measured), (b.s, b.z, false));
    }
}

/// Collinear measured points cannot constrain the pose: the pivot test
/// refuses them and the frame falls back to (9).
#[test]
fn collinear_subset_is_ill_conditioned() {
    let pts = vec![
        Point3::new(-0.05, 0.0, 0.0),
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(0.05, 0.0, 0.0),
        Point3::new(0.0, 0.05, 0.0),
    ];
    let (s, _) = project(&x_true(), &pts);
    let est = Estimator::new(pts, Scheme::POSE_PRED_POSE_CORR).unwrap();
    let mut data = EstimatorData::new(&est, &x_true()).unwrap();
    let mut meas = Measurements::new(4);
    for i in 0..3 {
        meas.set(i, ImagePoint::new(s[i].x + 1e-3, s[i].y));
    }
    let r = est.correct(&mut data, &meas).unwrap();
    assert!(
        matches!(r.fallback, Some(FallbackReason::IllConditioned { pivot_ratio, .. }) if pivot_ratio < 1e-8),
        "{r:?}"
    );
    assert!(!r.pose_corrected);
    assert!(
        data.estimate().get(0).measured
            && (data.estimate().get(0).s.x - s[0].x - 1e-3).abs() < 1e-15
    );
    // all four: fine
    meas.set(3, s[3]);
    let r = est.correct(&mut data, &meas).unwrap();
    assert!(r.pose_corrected, "{r:?}");
}

/// Image prediction with pose correction: missing features keep their (4)(5)
/// values, their depth comes from the corrected pose model.
#[test]
fn image_pred_pose_corr_missing_features() {
    let pts = cloud();
    let (s, z) = project(&x_true(), &pts);
    let est = Estimator::new(pts.clone(), Scheme::IMAGE_PRED_POSE_CORR).unwrap();
    let mut data = EstimatorData::new(&est, &x_wrong()).unwrap();
    let mut meas = Measurements::new(pts.len());
    meas.set_all(&s);
    meas.hide(5);
    let before = data.estimate().get(5);
    for _ in 0..30 {
        est.correct(&mut data, &meas).unwrap();
    }
    let f = data.estimate().get(5);
    assert!(!f.measured);
    assert_eq!(f.s, before.s, "no (4)(5) step was taken: s_m unchanged");
    assert!(
        (f.z - z[5]).abs() < 1e-9,
        "Z_m <- f_Z(x_m) of the corrected pose"
    );
}

proptest! {
    /// Gauss-Newton contracts: from a random model error of up to ~3 cm and
    /// ~0.1 rad on a non-planar target, one step of (10)(11) reduces the pose
    /// error by at least a factor 5 (it is quadratic near the solution).
    #[test]
    fn one_step_contracts(d in prop::array::uniform6(-0.03..0.03f64),
                          x in prop::array::uniform6(-0.3..0.3f64)) {
        let pts = cloud();
        let truth = Pose::from_vector6(&[x[0] * 0.3, x[1] * 0.3, 1.0 + x[2], x[3], x[4], x[5]]).unwrap();
        let (meas, _, _) = measured_all(&truth, &pts);
        let off = Twist::new([d[0], d[1], d[2]], [d[3] * 3.0, d[4] * 3.0, d[5] * 3.0]).exp(1.0);
        let model = off.inverse() * truth;
        let est = Estimator::new(pts, Scheme::POSE_PRED_POSE_CORR).unwrap();
        let mut data = EstimatorData::new(&est, &model).unwrap();
        let (dt0, dr0) = model.distance(&truth);
        let r = est.correct(&mut data, &meas).unwrap();
        prop_assert!(r.pose_corrected);
        let (dt1, dr1) = data.c_m_o_model().unwrap().distance(&truth);
        prop_assert!(dt1 + dr1 <= 0.2 * (dt0 + dr0) + 1e-12, "{} {} -> {} {}", dt0, dr0, dt1, dr1);
    }
}

/// What (9) and (11) leave in the features, frame after frame, for every
/// scheme under random visibility: the data keeps its values in several
/// buffers and switches between them, so each step's result is checked
/// against its definition (module docs of `estimator.rs`), not against a
/// previous run.
///
/// - after `correct`: a visible feature is its measurement (exactly) and
///   flagged; a hidden one is not flagged; with (11) applied, every `Z_m` is
///   `f_Z(x_m)` and, with pose prediction, every hidden `s_m` is `f_s(x_m)`;
///   otherwise hidden `s_m` and every `Z_m` are what they were before;
/// - after `predict` with pose prediction: every feature is `f_s(x_m)`,
///   `f_Z(x_m)`, all flagged predicted.
///
/// 1e-12: `f_s`, `f_Z` of the same pose by the scalar and the vectorised
/// projection (values of order 1, a few roundings apart).
#[test]
fn features_follow_their_definitions_under_random_visibility() {
    let pts = cloud();
    let n = pts.len();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for scheme in Scheme::PAPER {
        let est = Estimator::new(pts.clone(), scheme).unwrap();
        let model0 = Pose::from_vector6(&[0.01, -0.01, 1.02, 0.02, -0.01, 0.0]).unwrap();
        let mut data = EstimatorData::new(&est, &model0).unwrap();
        let mut truth = Pose::from_vector6(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]).unwrap();
        let mut meas = Measurements::new(n);
        let (mut corrected_partial, mut kept_partial) = (0, 0);
        for k in 0..200 {
            let (s, _) = project(&truth, &pts);
            // all, none, or a random subset of at least 3 or fewer
            let mode = rng.random_range(0..4);
            for (i, si) in s.iter().enumerate() {
                match mode {
                    0 => meas.set(i, *si),
                    1 => meas.hide(i),
                    _ if rng.random_bool(0.5) => meas.set(i, *si),
                    _ => meas.hide(i),
                }
            }
            if k % 5 == 0 {
                // a correction on a corrected model (nothing cached after a
                // correction with every feature measured): the second one is
                // checked
                est.correct(&mut data, &meas).unwrap();
            }
            let before: Vec<_> = data.estimate().iter().collect();
            let report = est.correct(&mut data, &meas).unwrap();
            // the innovation: RMS of s - s_m over the visible features, s_m
            // before the correction (1e-12: sums of a few squares of order 1e-2)
            let (mut sq, mut m) = (0.0, 0);
            for (i, b) in before.iter().enumerate() {
                if let Some(s) = meas.get(i) {
                    sq += (s.x - b.s.x).powi(2) + (s.y - b.s.y).powi(2);
                    m += 1;
                }
            }
            let expected = if m == 0 {
                0.0
            } else {
                (sq / (2 * m) as f64).sqrt()
            };
            assert!(
                (report.innovation - expected).abs() <= 1e-12 * (1.0 + expected),
                "{} frame {k}",
                scheme.name()
            );
            let partial = report.measured > 0 && report.measured < n;
            corrected_partial += usize::from(report.pose_corrected && partial);
            kept_partial += usize::from(!report.pose_corrected && partial);
            let model = data.c_m_o_model();
            let at_model = model.map(|m| project(&m, &pts));
            if report.pose_corrected {
                // the residual after the correction: RMS of s - f_s(x_m) over
                // the visible features, at the corrected model
                let (ms, _) = at_model.as_ref().unwrap();
                let (mut sq, mut m) = (0.0, 0);
                for (i, p) in ms.iter().enumerate() {
                    if let Some(s) = meas.get(i) {
                        sq += (s.x - p.x).powi(2) + (s.y - p.y).powi(2);
                        m += 1;
                    }
                }
                let expected = (sq / (2 * m) as f64).sqrt();
                assert!(
                    (report.residual - expected).abs() <= 1e-12 * (1.0 + expected),
                    "{} frame {k}",
                    scheme.name()
                );
            }
            for i in 0..n {
                let f = data.estimate().get(i);
                match meas.get(i) {
                    Some(m) => assert!(f.measured && same(f.s, m), "{} frame {k}", scheme.name()),
                    None => {
                        assert!(!f.measured);
                        let pose_pred = matches!(scheme.prediction, Prediction::Pose(_));
                        if report.pose_corrected && pose_pred {
                            let (ms, _) = at_model.as_ref().unwrap();
                            assert!(
                                (f.s.x - ms[i].x).abs() < 1e-12 && (f.s.y - ms[i].y).abs() < 1e-12
                            );
                        } else {
                            assert!(
                                same(f.s, before[i].s),
                                "{} frame {k}: hidden s_m kept",
                                scheme.name()
                            );
                        }
                    }
                }
                if report.pose_corrected {
                    let (_, mz) = at_model.as_ref().unwrap();
                    assert!(
                        (f.z - mz[i]).abs() < 1e-12,
                        "{} frame {k}: Z_m = f_Z",
                        scheme.name()
                    );
                } else {
                    assert!(
                        f.z.to_bits() == before[i].z.to_bits(),
                        "{} frame {k}: Z_m kept by (9)",
                        scheme.name()
                    );
                }
            }
            let c_v = random_twist(&mut rng, 0.05, 0.1).scaled(if k % 2 == 0 { 1.0 } else { -1.0 });
            est.predict(&mut data, &Motion::Twist { c_v, tau: 0.01 })
                .unwrap();
            truth = c_v.exp(0.01).inverse() * truth;
            if let (Prediction::Pose(_), Some(m)) = (scheme.prediction, data.c_m_o_model()) {
                let (ms, mz) = project(&m, &pts);
                for (i, f) in data.estimate().iter().enumerate() {
                    assert!(!f.measured);
                    assert!((f.s.x - ms[i].x).abs() < 1e-12 && (f.s.y - ms[i].y).abs() < 1e-12);
                    assert!((f.z - mz[i]).abs() < 1e-12);
                }
            } else {
                assert!(data.estimate().iter().all(|f| !f.measured));
            }
        }
        // both kinds of partial frames were seen
        assert!(kept_partial > 0, "{}", scheme.name());
        if matches!(scheme.correction, Correction::ImagePose { .. }) {
            assert!(corrected_partial > 0, "{}", scheme.name());
        }
    }
}

/// Bitwise the same point (a copy, not a recomputation).
fn same(a: ImagePoint, b: ImagePoint) -> bool {
    a.x.to_bits() == b.x.to_bits() && a.y.to_bits() == b.y.to_bits()
}

/// The two forms of one motion predict the same features, depths and pose
/// model, for every scheme: the encoders' displacement `c0Mc1` given as it
/// is, or the twist held over tau with `exp(tau c_v^) = c0Mc1`. 1e-12: the
/// twist path forms `exp(-tau c_v^)`, the displacement path `c0Mc1^-1` and
/// `log(c0Mc1)`, each exact to a few ulps on unit-size values, over 20 frames.
#[test]
fn displacement_and_twist_predict_alike() {
    let pts = square();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let euler = Scheme {
        prediction: Prediction::Pose(PoseIntegrator::Euler),
        ..Scheme::POSE_PRED_IMAGE_CORR
    };
    for scheme in Scheme::PAPER.into_iter().chain([euler]) {
        let est = Estimator::new(pts.clone(), scheme).unwrap();
        let mut by_twist = EstimatorData::new(&est, &x_true()).unwrap();
        let mut by_disp = by_twist.clone();
        for _ in 0..20 {
            let c_v = random_twist(&mut rng, 0.2, 0.3);
            let tau = 0.04;
            est.predict(&mut by_twist, &Motion::Twist { c_v, tau })
                .unwrap();
            let c0_m_c1 = c_v.exp(tau);
            est.predict(&mut by_disp, &Motion::Displacement { c0_m_c1 })
                .unwrap();
        }
        for (a, b) in by_twist.estimate().iter().zip(by_disp.estimate().iter()) {
            assert!((a.s.x - b.s.x).abs() < 1e-12 && (a.s.y - b.s.y).abs() < 1e-12);
            assert!((a.z - b.z).abs() < 1e-12, "{}", scheme.name());
        }
        if let (Some(a), Some(b)) = (by_twist.c_m_o_model(), by_disp.c_m_o_model()) {
            let (dt, dr) = a.distance(&b);
            assert!(dt < 1e-12 && dr < 1e-12, "{}: {dt} {dr}", scheme.name());
        }
    }
}
