//! The filter correction inside the estimator (`pose_pred_filter_corr`): the
//! same estimate and covariance as the filter alone, the features it hands
//! to the law, and the schemes it refuses.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vs_geom::{ImagePoint, Pose, Twist};
use vs_predict::{
    Correction, Estimator, EstimatorData, FilterConfig, Measurements, Motion, PoseFilter,
    PoseIntegrator, PredictError, Prediction, Scheme,
};

fn square() -> Vec<Point3<f64>> {
    vs_testkit::fixtures::square().to_vec()
}

fn pose(v: [f64; 6]) -> Pose {
    Pose::from_vector6(&v).unwrap()
}

fn measure(c_m_o: &Pose, o_points: &[Point3<f64>], visible: &[bool]) -> Measurements {
    let mut meas = Measurements::new(o_points.len());
    for (i, o_p) in o_points.iter().enumerate().filter(|(i, _)| visible[*i]) {
        let c_p = c_m_o.transform_point(o_p);
        meas.set(i, ImagePoint::new(c_p.x / c_p.z, c_p.y / c_p.z));
    }
    meas
}

/// A run of the estimator beside the filter alone, with the same frames: a
/// translating and turning camera, visibility drawn per frame (0 to 4
/// points), exact measurements.
#[test]
fn the_estimator_carries_the_filter_bit_for_bit() {
    let o_points = square();
    let config = FilterConfig::default();
    let est = Estimator::new(o_points.clone(), Scheme::POSE_PRED_FILTER_CORR)
        .unwrap()
        .with_filter(config)
        .unwrap();
    let filter = PoseFilter::new(o_points.clone(), config).unwrap();
    let mut truth = pose([0.01, -0.02, 0.7, 0.05, -0.04, 0.1]);
    let model = pose([0.06, 0.02, 0.8, 0.15, 0.05, -0.05]);
    let mut data = EstimatorData::new(&est, &model).unwrap();
    let mut alone = filter.data(&model).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let c_v = Twist::new([0.03, -0.02, 0.01], [0.02, 0.01, -0.03]);
    let motion = Motion::Twist { c_v, tau: 0.04 };
    for frame in 0..300 {
        let visible: Vec<bool> = (0..4).map(|_| rng.random_bool(0.4)).collect();
        let meas = measure(&truth, &o_points, &visible);
        let report = est.correct(&mut data, &meas).unwrap();
        let alone_report = filter.update(&mut alone, &meas).unwrap();
        let fd = data.filter().unwrap();
        assert_eq!(fd.c_m_o(), alone.c_m_o(), "frame {frame}");
        assert_eq!(fd.covariance(), alone.covariance(), "frame {frame}");
        assert_eq!(fd.report(), &alone_report);
        assert_eq!(data.c_m_o_model().as_ref(), Some(alone.c_m_o()));
        assert_eq!(report.measured, visible.iter().filter(|&&v| v).count());
        // the features the law reads: the measurement where measured, the
        // estimate's projection elsewhere
        let f = data.estimate();
        for i in 0..4 {
            let c_p = alone.c_m_o().transform_point(&o_points[i]);
            let (x, y) = if visible[i] {
                (meas.x()[i], meas.y()[i])
            } else {
                (c_p.x / c_p.z, c_p.y / c_p.z)
            };
            // the same pose projected by the target's kernel, which
            // multiplies by 1/Z (two roundings against one here): a few ulps
            // of coordinates below 1
            assert!(
                (f.x()[i] - x).abs() <= 1e-14 && (f.y()[i] - y).abs() <= 1e-14,
                "frame {frame} feature {i}: ({}, {}) against ({x}, {y}), visible {}",
                f.x()[i],
                f.y()[i],
                visible[i]
            );
            assert!((f.z()[i] - c_p.z).abs() <= 1e-14);
            assert_eq!(f.measured()[i], visible[i]);
        }
        est.predict(&mut data, &motion).unwrap();
        filter.predict(&mut alone, &motion).unwrap();
        truth = c_v.exp(-0.04) * truth;
    }
    // 300 frames of 0 to 4 points: the pose is known. The truth moves with
    // the reported motion exactly, so the error is the estimate's alone: the
    // iterations stop a thousandth of a posterior standard deviation from the
    // frame's optimum, and the process noise keeps that deviation near the
    // pixel noise's 1e-3, so the error is some 1e-4 and well inside the
    // 99 % ellipsoid (chi-square 6 dof: 16.8)
    let err = Twist::log(&data.c_m_o_model().unwrap().inv_mul(&truth)).to_vector6();
    assert!(err.norm() < 1e-3, "error {err}");
    let nees = data.filter().unwrap().nees(&truth).unwrap();
    assert!(nees < vs_predict::chi_square_6(0.99), "nees {nees}");
    assert_eq!(
        data.filter()
            .unwrap()
            .known_directions(est.filter().unwrap()),
        6
    );
}

/// One point, then two, never three: the filter learns what they can teach
/// (3 then 5 directions), and the estimate's features follow.
#[test]
fn one_and_two_points_are_used() {
    let o_points = square();
    let est = Estimator::new(o_points.clone(), Scheme::POSE_PRED_FILTER_CORR).unwrap();
    let mut truth = pose([0.0, 0.0, 0.6, 0.0, 0.0, 0.1]);
    let model = pose([0.02, -0.01, 0.65, 0.05, 0.0, 0.15]);
    let mut data = EstimatorData::new(&est, &model).unwrap();
    let c_v = Twist::new([0.05, 0.02, 0.0], [0.0; 3]);
    let motion = Motion::Twist { c_v, tau: 0.04 };
    for (frames, visible, known) in [
        (100, [true, false, false, false], 3),
        (150, [true, true, false, false], 5),
    ] {
        for _ in 0..frames {
            let meas = measure(&truth, &o_points, &visible);
            let report = est.correct(&mut data, &meas).unwrap();
            assert!(report.fallback.is_none());
            est.predict(&mut data, &motion).unwrap();
            truth = c_v.exp(-0.04) * truth;
        }
        let fd = data.filter().unwrap();
        assert_eq!(fd.known_directions(est.filter().unwrap()), known);
    }
    // the measured points' 3-D positions are right (to the linearisation's
    // residual: micrometres after hundreds of exact frames)
    let m = data.c_m_o_model().unwrap();
    for o_p in &o_points[..2] {
        let d = (m.transform_point(o_p) - truth.transform_point(o_p)).norm();
        assert!(d < 1e-5, "point off by {d} m");
    }
}

#[test]
fn schemes_and_parameters_that_do_not_fit_are_refused() {
    let euler = Scheme {
        prediction: Prediction::Pose(PoseIntegrator::Euler),
        correction: Correction::Filter,
    };
    let image = Scheme {
        prediction: Prediction::Image,
        correction: Correction::Filter,
    };
    for s in [euler, image] {
        assert!(matches!(
            Estimator::new(square(), s),
            Err(PredictError::FilterNeedsExactPose)
        ));
    }
    assert_eq!(
        Scheme::from_name("pose_pred_filter_corr"),
        Some(Scheme::POSE_PRED_FILTER_CORR)
    );
    assert_eq!(Scheme::from_name("image_pred_filter_corr"), None);
    assert_eq!(Scheme::from_name("pose_euler_pred_filter_corr"), None);
    // filter parameters on a scheme without the filter would be ignored
    let e = Estimator::new(square(), Scheme::POSE_PRED_POSE_CORR)
        .unwrap()
        .with_filter(FilterConfig::default());
    assert!(matches!(e, Err(PredictError::InvalidParameter { .. })));
    let bad = FilterConfig {
        prior_sigma_t: -1.0,
        ..FilterConfig::default()
    };
    let e = Estimator::new(square(), Scheme::POSE_PRED_FILTER_CORR)
        .unwrap()
        .with_filter(bad);
    assert!(matches!(e, Err(PredictError::InvalidParameter { .. })));
    // data of a filter estimator is not data of another scheme
    let est = Estimator::new(square(), Scheme::POSE_PRED_FILTER_CORR).unwrap();
    let other = Estimator::new(square(), Scheme::POSE_PRED_POSE_CORR).unwrap();
    let model = pose([0.0, 0.0, 0.6, 0.0, 0.0, 0.0]);
    let mut data = EstimatorData::new(&other, &model).unwrap();
    assert!(est.correct(&mut data, &Measurements::new(4)).is_err());
}

/// `reset` puts the filter back at the prior.
#[test]
fn reset_restarts_the_filter() {
    let o_points = square();
    let est = Estimator::new(o_points.clone(), Scheme::POSE_PRED_FILTER_CORR).unwrap();
    let truth = pose([0.0, 0.0, 0.6, 0.0, 0.0, 0.1]);
    let model = pose([0.02, -0.01, 0.65, 0.05, 0.0, 0.15]);
    let mut data = EstimatorData::new(&est, &model).unwrap();
    est.correct(&mut data, &measure(&truth, &o_points, &[true; 4]))
        .unwrap();
    let prior = est.filter().unwrap().config().prior();
    assert!(data.filter().unwrap().covariance().trace() < prior.trace());
    data.reset(&est, &model).unwrap();
    assert_eq!(data.filter().unwrap().covariance(), &prior);
    assert_eq!(data.c_m_o_model(), Some(model));
}
