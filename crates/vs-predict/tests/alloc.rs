//! The per-frame steps allocate nothing once the estimator and its data are
//! built: a counting global allocator watches `correct`, `features` and
//! `predict` over many frames of every scheme, with random visibility
//! (including frames that fall back to (9) and frames with nothing measured)
//! and with several Gauss-Newton iterations.

// Test helpers outside #[test] functions unwrap fixtures built from constants.
#![allow(clippy::unwrap_used)]

use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vs_geom::{ImagePoint, Pose, Twist, project_points};
use vs_predict::{
    Correction, Estimator, EstimatorData, Measurements, Motion, PoseIntegrator, Prediction, Scheme,
};

#[global_allocator]
static GLOBAL: vs_testkit::CountingAllocator = vs_testkit::CountingAllocator;

#[test]
fn per_frame_steps_do_not_allocate() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let n = 64;
    let pts: Vec<Point3<f64>> = (0..n)
        .map(|_| {
            Point3::new(
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.03..0.03),
            )
        })
        .collect();
    let truth = Pose::from_vector6(&[0.01, -0.02, 1.0, 0.1, -0.1, 0.05]).unwrap();
    let model = Pose::from_vector6(&[0.03, 0.0, 1.1, 0.12, -0.05, 0.1]).unwrap();
    let mut s = vec![ImagePoint::default(); n];
    let mut z = vec![0.0; n];
    project_points(&truth, &pts, &mut s, &mut z).unwrap();
    let mut schemes = Scheme::PAPER.to_vec();
    schemes.push(Scheme::POSE_PRED_FILTER_CORR);
    schemes.push(Scheme {
        prediction: Prediction::Pose(PoseIntegrator::Euler),
        correction: Correction::ImagePose {
            iterations: 5,
            tolerance: 1e-12,
            robust: None,
            recovery: false,
        },
    });
    // step control, closed-form (re)initialisation and robust weights: the
    // wrong model makes the first frames solve the pose in closed form
    for (prediction, robust) in [
        (Prediction::Pose(PoseIntegrator::Exact), None),
        (
            Prediction::Pose(PoseIntegrator::Exact),
            Some(vs_geom::MEstimator::Tukey),
        ),
        (Prediction::Image, Some(vs_geom::MEstimator::Huber)),
    ] {
        schemes.push(Scheme {
            prediction,
            correction: Correction::ImagePose {
                iterations: 2,
                tolerance: 0.0,
                robust,
                recovery: true,
            },
        });
    }
    for scheme in schemes {
        let est = Estimator::new(pts.clone(), scheme).unwrap();
        let mut data = EstimatorData::new(&est, &model).unwrap();
        let mut meas = Measurements::new(n);
        // visibility patterns and twists drawn before counting
        let frames = 2000;
        let vis: Vec<Vec<bool>> = (0..frames)
            .map(|k| match k % 4 {
                0 => vec![true; n],
                1 => (0..n).map(|_| rng.random_bool(0.5)).collect(),
                2 => (0..n).map(|i| i < 2).collect(), // too few: fallback to (9)
                _ => vec![false; n],                  // nothing measured
            })
            .collect();
        let twists: Vec<Twist> = (0..frames)
            .map(|k| {
                let sign = if (k / 20) % 2 == 0 { 1.0 } else { -1.0 };
                Twist::new(
                    [
                        rng.random_range(-0.05..0.05),
                        rng.random_range(-0.05..0.05),
                        0.02,
                    ],
                    [
                        rng.random_range(-0.1..0.1),
                        0.0,
                        rng.random_range(-0.1..0.1),
                    ],
                )
                .scaled(sign)
            })
            .collect();
        let mut checksum = 0.0;
        let tracking = vs_testkit::track();
        for k in 0..frames {
            for i in 0..n {
                if vis[k][i] {
                    meas.set(i, s[i]);
                } else {
                    meas.hide(i);
                }
            }
            let report = est.correct(&mut data, &meas).unwrap();
            checksum += report.residual;
            checksum += data.estimate().iter().map(|f| f.s.x).sum::<f64>();
            est.predict(
                &mut data,
                &Motion::Twist {
                    c_v: twists[k],
                    tau: 0.01,
                },
            )
            .unwrap();
        }
        let allocations = tracking.count();
        drop(tracking);
        assert!(checksum.is_finite());
        assert_eq!(
            allocations,
            0,
            "{}: {allocations} allocations",
            scheme.name()
        );
    }
}
