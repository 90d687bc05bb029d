//! Bad input and the state it leaves: errors naming the value with the data
//! unchanged, a point ending behind the camera, thousands of frames with every
//! feature missing, a diverging image prediction.

// Test helpers outside #[test] functions unwrap fixtures built from constants.
#![allow(clippy::unwrap_used)]

use nalgebra::Point3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use vs_geom::{GeomError, ImagePoint, Pose, Twist};
mod common;

use common::{cloud, project, random_twist, square};
use vs_predict::{Estimator, EstimatorData, Measurements, Motion, PredictError, Scheme};
use vs_testkit::fixtures::x_true;

/// Bad input is an error naming the value, and leaves the data unchanged.
#[test]
fn bad_input_is_an_error() {
    let pts = square();
    for scheme in Scheme::PAPER {
        let est = Estimator::new(pts.clone(), scheme).unwrap();
        let mut data = EstimatorData::new(&est, &x_true()).unwrap();
        let before = data.clone();
        let nan_twist = Twist::new([0.0, f64::NAN, 0.0], [0.0; 3]);
        assert!(matches!(
            est.predict(
                &mut data,
                &Motion::Twist {
                    c_v: nan_twist,
                    tau: 0.04
                }
            ),
            Err(PredictError::NonFinite { index: 1, .. })
        ));
        let inf_twist = Twist::new([0.0; 3], [0.0, 0.0, f64::INFINITY]);
        assert!(matches!(
            est.predict(
                &mut data,
                &Motion::Twist {
                    c_v: inf_twist,
                    tau: 0.04
                }
            ),
            Err(PredictError::NonFinite { index: 5, .. })
        ));
        for tau in [0.0, -0.04, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                est.predict(
                    &mut data,
                    &Motion::Twist {
                        c_v: Twist::zero(),
                        tau
                    }
                ),
                Err(PredictError::BadPeriod { .. })
            ));
        }
        let c0_m_c1 = Pose::from_parts(
            nalgebra::Vector3::new(f64::NAN, 0.0, 0.0),
            nalgebra::UnitQuaternion::identity(),
        );
        assert!(matches!(
            est.predict(&mut data, &Motion::Displacement { c0_m_c1 }),
            Err(PredictError::NonFinite { index: 0, .. })
        ));
        let mut meas = Measurements::new(3);
        assert!(matches!(
            est.correct(&mut data, &meas),
            Err(PredictError::DimensionMismatch {
                expected: 4,
                got: 3,
                ..
            })
        ));
        meas = Measurements::new(4);
        meas.set(2, ImagePoint::new(f64::NAN, 0.0));
        assert!(matches!(
            est.correct(&mut data, &meas),
            Err(PredictError::NonFinite { index: 2, .. })
        ));
        assert_eq!(
            data,
            before,
            "{}: errors leave the data unchanged",
            scheme.name()
        );
        // every feature visible, one of them NaN or infinite (the
        // all-visible passes, and with pose prediction the check on the
        // normal equations' sum that replaces the innovation pass)
        let (s_true, _) = project(&x_true(), &pts);
        for bad in [f64::NAN, f64::INFINITY] {
            let mut all = Measurements::new(4);
            all.set_all(&s_true);
            all.set(2, ImagePoint::new(0.0, bad));
            assert!(
                matches!(
                    est.correct(&mut data, &all),
                    Err(PredictError::NonFinite { index: 2, .. })
                ),
                "{}",
                scheme.name()
            );
            assert_eq!(data, before, "{}: all visible, {bad}", scheme.name());
        }
        // a hidden NaN is not read
        meas.hide(2);
        assert!(est.correct(&mut data, &meas).is_ok());
        // data of another estimator
        let other = Estimator::new(cloud(), scheme).unwrap();
        let mut other_data = EstimatorData::new(&other, &x_true()).unwrap();
        assert!(matches!(
            est.predict(
                &mut other_data,
                &Motion::Twist {
                    c_v: Twist::zero(),
                    tau: 0.04
                }
            ),
            Err(PredictError::DimensionMismatch { .. })
        ));
    }
    // a model with a point behind the camera
    let est = Estimator::new(pts.clone(), Scheme::POSE_PRED_POSE_CORR).unwrap();
    let behind = Pose::from_vector6(&[0.0, 0.0, -1.0, 0.0, 0.0, 0.0]).unwrap();
    let e = EstimatorData::new(&est, &behind).unwrap_err();
    assert_eq!(e.point_behind_camera(), Some(0), "{e}");
    assert!(Estimator::new(vec![], Scheme::POSE_PRED_POSE_CORR).is_err());
    assert!(
        Estimator::new(
            vec![Point3::new(f64::NAN, 0.0, 0.0)],
            Scheme::POSE_PRED_POSE_CORR
        )
        .is_err()
    );
}

/// A prediction that carries a model point to or behind the camera is an error
/// naming the point, and leaves the data unchanged; never a NaN.
#[test]
fn point_ending_behind_the_camera() {
    let pts = square();
    for scheme in Scheme::PAPER {
        let est = Estimator::new(pts.clone(), scheme).unwrap();
        let mut data = EstimatorData::new(&est, &x_true()).unwrap();
        let before = data.clone();
        // 1.5 m forward in one 40 ms frame: the target is 1.21 m away
        let c_v = Twist::new([0.0, 0.0, 1.5 / 0.04], [0.0; 3]);
        let e = est
            .predict(&mut data, &Motion::Twist { c_v, tau: 0.04 })
            .unwrap_err();
        assert!(
            matches!(
                e,
                PredictError::Geom {
                    source: GeomError::PointBehindCamera { .. },
                    ..
                }
            ),
            "{}: {e}",
            scheme.name()
        );
        assert!(e.point_behind_camera().is_some());
        // the estimate and the pose model stay the last consistent ones (an
        // image model is then marked lost until reset: image_model_recovery.rs)
        assert_eq!(data.estimate(), before.estimate());
        assert_eq!(data.c_m_o_model(), before.c_m_o_model());
    }
}

/// Thousands of frames with every feature missing: the predictions stay finite
/// and no step panics, for each scheme, under a bounded zero-mean random
/// motion.
#[test]
fn all_missing_for_thousands_of_frames() {
    let pts = cloud();
    for scheme in Scheme::PAPER {
        let est = Estimator::new(pts.clone(), scheme).unwrap();
        let mut data = EstimatorData::new(&est, &x_true()).unwrap();
        let mut meas = Measurements::new(pts.len());
        meas.hide_all();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for k in 0..5000 {
            let r = est.correct(&mut data, &meas).unwrap();
            assert_eq!(r.measured, 0);
            // a random motion that stays near the start (spring back to zero
            // mean: the sign alternates every 50 frames)
            let sign = if (k / 50) % 2 == 0 { 1.0 } else { -1.0 };
            let c_v = random_twist(&mut rng, 0.02, 0.05).scaled(sign);
            est.predict(&mut data, &Motion::Twist { c_v, tau: 0.01 })
                .unwrap();
            assert!(
                data.estimate()
                    .iter()
                    .all(|f| f.s.is_finite() && f.z.is_finite() && f.z > 0.0),
                "{}: frame {k}",
                scheme.name()
            );
        }
    }
}

/// Euler image prediction under a long fast rotation with nothing measured
/// eventually diverges: the step reports an error (a point at or behind the
/// camera, or a non-finite prediction) and the data stays finite.
#[test]
fn diverging_image_prediction_is_an_error_not_a_nan() {
    let pts = square();
    let est = Estimator::new(pts, Scheme::IMAGE_PRED_IMAGE_CORR).unwrap();
    let mut data = EstimatorData::new(&est, &x_true()).unwrap();
    let c_v = Twist::new([0.0; 3], [0.0, 2.0, 0.0]);
    let mut failed = None;
    for k in 0..100_000 {
        if let Err(e) = est.predict(&mut data, &Motion::Twist { c_v, tau: 0.04 }) {
            failed = Some((k, e));
            break;
        }
    }
    eprintln!("diverged: {failed:?}");
    let (_, e) = failed.expect("the Euler prediction of a 2 rad/s rotation leaves the image");
    assert!(
        matches!(
            e,
            PredictError::NonFinite { .. }
                | PredictError::Geom {
                    source: GeomError::PointBehindCamera { .. },
                    ..
                }
        ),
        "{e}"
    );
    assert!(
        data.estimate()
            .iter()
            .all(|f| f.s.is_finite() && f.z.is_finite() && f.z > 0.0)
    );
}
