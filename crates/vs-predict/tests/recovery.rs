//! A correction that cannot get lost: (10)(11) with step control and
//! closed-form (re)initialisation from any initial model, the planar ambiguity,
//! and robust weights against outliers.

// Test helpers outside #[test] functions unwrap fixtures built from constants.
#![allow(clippy::unwrap_used)]

use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vs_geom::{ImagePoint, MEstimator, Pose, Twist, solve_pnp};
mod common;

use common::{measure, square};
use vs_predict::{
    Correction, Estimator, EstimatorData, Measurements, Motion, PoseIntegrator, Prediction, Scheme,
};

use vs_testkit::fixtures::x_wrong;

/// The `[pose]` bounds of the bundled paper-conclusion campaign.
const POSE_MIN: [f64; 6] = [-0.172, -0.135, 0.9, -0.5, 0.19, -0.1];
const POSE_MAX: [f64; 6] = [0.028, 0.065, 1.5, -0.2, 0.49, 0.2];

fn campaign_pose(rng: &mut ChaCha8Rng) -> Pose {
    let v: [f64; 6] = core::array::from_fn(|k| rng.random_range(POSE_MIN[k]..POSE_MAX[k]));
    Pose::from_vector6(&v).unwrap()
}

fn scheme(correction: Correction) -> Scheme {
    Scheme {
        prediction: Prediction::Pose(PoseIntegrator::Exact),
        correction,
    }
}

/// A static camera, every point measured each frame: the frame (0-based) from
/// which the model stays within `1e-6` m and rad of the truth, if it does by
/// frame 50, and the largest number of refused frames in a row.
fn static_run(est: &Estimator, truth: &Pose, model: &Pose) -> (Option<usize>, usize) {
    let pts = est.o_points().to_vec();
    let mut data = EstimatorData::new(est, model).unwrap();
    let mut meas = Measurements::new(pts.len());
    measure(truth, &pts, &mut meas);
    let (mut from, mut refused, mut worst) = (None, 0, 0);
    for k in 0..50 {
        est.predict(
            &mut data,
            &Motion::Twist {
                c_v: Twist::zero(),
                tau: 0.04,
            },
        )
        .unwrap();
        let r = est.correct(&mut data, &meas).unwrap();
        refused = if r.pose_corrected { 0 } else { refused + 1 };
        worst = worst.max(refused);
        let (dt, dr) = data.c_m_o_model().unwrap().distance(truth);
        if dt < 1e-6 && dr < 1e-6 {
            from.get_or_insert(k);
        } else {
            from = None;
        }
    }
    (from, worst)
}

/// The 1,000 static cases of the campaign's pose range from the paper's wrong
/// model: with recovery every one converges (below 1e-6 m and rad within 50
/// frames; the closed form lands at the first frame), and no correction is
/// refused. The paper's plain step is run beside it and fails some (the count
/// is printed; the case of the issue diverges).
#[test]
fn static_1000_poses_from_the_paper_model() {
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    let plain = Estimator::new(square(), scheme(Correction::IMAGE_POSE)).unwrap();
    let rec = Estimator::new(square(), scheme(Correction::IMAGE_POSE_RECOVERY)).unwrap();
    let (mut plain_ok, mut rec_ok) = (0, 0);
    for case in 0..1000 {
        let truth = campaign_pose(&mut rng);
        let (from, worst) = static_run(&rec, &truth, &x_wrong());
        assert!(from.is_some(), "case {case}: {:?}", truth.to_vector6());
        assert_eq!(worst, 0, "case {case}");
        rec_ok += 1;
        if static_run(&plain, &truth, &x_wrong()).0.is_some() {
            plain_ok += 1;
        }
    }
    println!("static cases converged: plain (11) {plain_ok} / 1000, with recovery {rec_ok} / 1000");
    assert!(plain_ok < 1000, "the plain step is expected to lose some");
    // the case where plain (11) diverges (1.0471 m is a depth, not pi / 3)
    #[allow(clippy::approx_constant)]
    let bad = Pose::from_vector6(&[0.015, -0.0334, 1.0471, -0.4665, 0.3105, -0.0786]).unwrap();
    assert!(static_run(&plain, &bad, &x_wrong()).0.is_none());
    assert!(static_run(&rec, &bad, &x_wrong()).0.is_some());
}

/// A random pose within `t` m and `r` rad of `truth` that sees the target.
fn random_model(rng: &mut ChaCha8Rng, truth: &Pose, t: f64, r: f64, pts: &[Point3<f64>]) -> Pose {
    loop {
        let dir = |rng: &mut ChaCha8Rng| {
            let v: nalgebra::Vector3<f64> = nalgebra::Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            v / v.norm().max(1e-9)
        };
        let dt = dir(rng) * rng.random_range(0.0..t);
        let dr = dir(rng) * rng.random_range(0.0..r);
        let m =
            Pose::from_translation_theta_u(truth.translation() + dt, nalgebra::Vector3::zeros())
                .unwrap();
        let rot = Pose::from_translation_theta_u(nalgebra::Vector3::zeros(), dr).unwrap();
        let model = Pose::from_parts(m.translation(), rot.rotation() * truth.rotation());
        if pts.iter().all(|p| model.transform_point(p).z > 0.05) {
            return model;
        }
    }
}

/// From random initial models up to 0.8 m and 0.8 rad from the truth (that
/// see the target), every static case converges with recovery.
#[test]
fn static_random_initial_models() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let rec = Estimator::new(square(), scheme(Correction::IMAGE_POSE_RECOVERY)).unwrap();
    for case in 0..1000 {
        let truth = campaign_pose(&mut rng);
        let model = random_model(&mut rng, &truth, 0.8, 0.8, &square());
        let (from, worst) = static_run(&rec, &truth, &model);
        assert!(from.is_some(), "case {case}");
        assert_eq!(worst, 0, "case {case}");
    }
}

/// A moving camera, random visibility and random far models: whenever 4 points
/// are visible, an accepted update never raises the residual (static frames:
/// the innovation is the residual at the model before the update), and no
/// more than `reinit_after_refusals` frames in a row are refused.
#[test]
fn never_refused_forever_and_never_uphill() {
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let pts = square();
    let rec = Estimator::new(pts.clone(), scheme(Correction::IMAGE_POSE_RECOVERY)).unwrap();
    let limit = rec.thresholds().reinit_after_refusals;
    for _ in 0..200 {
        let mut truth = campaign_pose(&mut rng);
        let model = random_model(&mut rng, &truth, 0.8, 0.8, &pts);
        let mut data = EstimatorData::new(&rec, &model).unwrap();
        let mut meas = Measurements::new(4);
        let mut refused = 0;
        for _ in 0..100 {
            let c_v = if rng.random_bool(0.5) {
                Twist::zero()
            } else {
                Twist::new(
                    core::array::from_fn(|_| rng.random_range(-0.05..0.05)),
                    core::array::from_fn(|_| rng.random_range(-0.1..0.1)),
                )
            };
            let next = c_v.exp(-0.04) * truth;
            if pts.iter().any(|p| next.transform_point(p).z < 0.3) {
                continue;
            }
            truth = next;
            if rec
                .predict(&mut data, &Motion::Twist { c_v, tau: 0.04 })
                .is_err()
            {
                data.reset(&rec, &model).unwrap();
            }
            measure(&truth, &pts, &mut meas);
            let hidden = rng.random_range(0..4);
            let n_hidden = [0, 0, 0, 1, 2][rng.random_range(0..5)];
            for k in 0..n_hidden {
                meas.hide((hidden + k) % 4);
            }
            let r = rec.correct(&mut data, &meas).unwrap();
            if r.pose_corrected && !r.reinitialised && c_v == Twist::zero() {
                assert!(r.residual <= r.innovation * (1.0 + 1e-9) + 1e-15);
            }
            if r.measured == 4 {
                refused = if r.pose_corrected { 0 } else { refused + 1 };
                assert!(refused <= limit, "{r:?}");
            }
        }
    }
}

/// The planar ambiguity: a small target far away, seen almost frontally, with
/// 0.5 px of noise (at 800 px): the flipped pose can explain the first image
/// better than the true one. Recovery keeps both and, as the camera moves, the
/// hypothesis consistent with the motion wins.
#[test]
fn planar_ambiguity_resolved_by_the_motion() {
    let pts = square();
    let rec = Estimator::new(pts.clone(), scheme(Correction::IMAGE_POSE_RECOVERY)).unwrap();
    let truth0 = Pose::from_vector6(&[0.02, -0.01, 1.6, 0.12, -0.08, 0.3]).unwrap();
    // near frontal: the two minima have merged at the first frame
    let sigma = 0.5 / 800.0;
    let (mut found, mut plain_lost) = (0, 0);
    for seed in 0..400 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noisy = |c_m_o: &Pose, meas: &mut Measurements, rng: &mut ChaCha8Rng| {
            measure(c_m_o, &pts, meas);
            for i in 0..4 {
                let s = meas.get(i).unwrap();
                let nx: f64 = rng.random_range(-1.0..1.0) * sigma * 1.7;
                let ny: f64 = rng.random_range(-1.0..1.0) * sigma * 1.7;
                meas.set(i, ImagePoint::new(s.x + nx, s.y + ny));
            }
        };
        let mut meas = Measurements::new(4);
        noisy(&truth0, &mut meas, &mut rng);
        // the first frame's closed form picks the flip for this noise?
        let sol = solve_pnp(&pts, meas.x(), meas.y()).unwrap();
        let (_, dr) = sol.best().c_m_o.distance(&truth0);
        if dr < 0.1 {
            continue;
        }
        found += 1;
        let mut data = EstimatorData::new(&rec, &x_wrong()).unwrap();
        let r = rec.correct(&mut data, &meas).unwrap();
        assert!(r.reinitialised);
        let (_, dr0) = data.c_m_o_model().unwrap().distance(&truth0);
        assert!(dr0 > 0.1, "starts on the flip");
        // the camera turns about the target, noise-free from here on
        let mut truth = truth0;
        let c_v = Twist::new([0.05, 0.0, 0.0], [0.0, -0.05, 0.0]);
        for _ in 0..50 {
            truth = c_v.exp(-0.04) * truth;
            rec.predict(&mut data, &Motion::Twist { c_v, tau: 0.04 })
                .unwrap();
            measure(&truth, &pts, &mut meas);
            rec.correct(&mut data, &meas).unwrap();
        }
        let (dt, dr) = data.c_m_o_model().unwrap().distance(&truth);
        assert!(dt < 1e-6 && dr < 1e-6, "seed {seed}: {dt} {dr}");
        // the plain step started on the same flip stays on it
        let plain = Estimator::new(pts.clone(), scheme(Correction::IMAGE_POSE)).unwrap();
        let mut pd = EstimatorData::new(&plain, &sol.best().c_m_o).unwrap();
        let mut truth = truth0;
        for _ in 0..50 {
            truth = c_v.exp(-0.04) * truth;
            plain
                .predict(&mut pd, &Motion::Twist { c_v, tau: 0.04 })
                .unwrap();
            measure(&truth, &pts, &mut meas);
            plain.correct(&mut pd, &meas).unwrap();
        }
        let (_, dr_plain) = pd.c_m_o_model().unwrap().distance(&truth);
        println!("seed {seed}: recovery ends {dr:e} rad off, plain {dr_plain:e} rad off");
        plain_lost += usize::from(dr_plain > 0.1);
        if found >= 3 {
            break;
        }
    }
    assert!(found > 0, "no noise draw made the flip the better fit");
    // the case is a real trap: the plain step stays on the flip in some
    assert!(plain_lost > 0);
}

/// A 4 x 4 grid of 16 points (30 cm), static camera, 20 % of the measurements
/// (3 of 16, drawn anew each frame) replaced by outliers 20 to 100 px away
/// (focal 800 px): after 40 frames the robust (Tukey) pose error is below
/// 1 mm; least squares is not.
#[test]
fn outliers_on_a_16_point_target() {
    let pts: Vec<Point3<f64>> = (0..16)
        .map(|k| {
            Point3::new(
                -0.15 + 0.1 * (k % 4) as f64,
                -0.15 + 0.1 * (k / 4) as f64,
                0.0,
            )
        })
        .collect();
    let robust = |r: Option<MEstimator>| {
        Estimator::new(
            pts.clone(),
            scheme(Correction::ImagePose {
                iterations: 1,
                tolerance: 0.0,
                robust: r,
                recovery: true,
            }),
        )
        .unwrap()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let (mut worst_robust, mut best_plain) = (0.0f64, f64::INFINITY);
    for _ in 0..20 {
        let truth = campaign_pose(&mut rng);
        let mut errs = [0.0; 2];
        for (k, est) in [robust(Some(MEstimator::Tukey)), robust(None)]
            .iter()
            .enumerate()
        {
            let mut r2 = ChaCha8Rng::seed_from_u64(rng.random());
            let mut data = EstimatorData::new(est, &x_wrong()).unwrap();
            let mut meas = Measurements::new(16);
            for _ in 0..40 {
                measure(&truth, &pts, &mut meas);
                for _ in 0..3 {
                    let i = r2.random_range(0..16);
                    let s = meas.get(i).unwrap();
                    let a = r2.random_range(0.0..core::f64::consts::TAU);
                    let d = r2.random_range(20.0..100.0) / 800.0;
                    meas.set(i, ImagePoint::new(s.x + d * a.cos(), s.y + d * a.sin()));
                }
                est.predict(
                    &mut data,
                    &Motion::Twist {
                        c_v: Twist::zero(),
                        tau: 0.04,
                    },
                )
                .unwrap();
                est.correct(&mut data, &meas).unwrap();
            }
            errs[k] = data.c_m_o_model().unwrap().distance(&truth).0;
        }
        worst_robust = worst_robust.max(errs[0]);
        best_plain = best_plain.min(errs[1]);
    }
    println!(
        "pose error with 20 % outliers: robust at most {worst_robust:e} m, least squares at least {best_plain:e} m"
    );
    assert!(worst_robust < 1e-3, "{worst_robust}");
    assert!(best_plain > 1e-3, "{best_plain}");
}
