//! An image-prediction estimator fed one feature (feature 0, every frame or
//! one frame in 100) while the law (14) servoes a free-flying camera on its
//! estimate, with divergence detection off: the image prediction (4)(5)
//! fails after a few tens of frames (a model point reaches the camera
//! plane). A caller that ignores every error still gets finite features and
//! a finite law for 10^4 frames: the estimator keeps its last consistent
//! estimate and refuses to predict (`PredictError::ModelLost`) until it is
//! re-initialised, after which it predicts again.

// Fixtures are built from constants: a failure is a bug of the test itself.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vs_control::{Ibvs, IbvsConfig, IbvsData, Mount, StopRule, Task};
use vs_geom::{ImagePoint, project_points};
use vs_predict::{Estimator, EstimatorData, Measurements, Motion, PredictError, Scheme};
use vs_testkit::fixtures;

#[test]
fn one_feature_ignoring_errors_stays_finite_for_10_000_frames() {
    let o_points = fixtures::square().to_vec();
    let tau = 0.04;
    let task = Task::from_pose(&fixtures::x_desired(), &o_points).unwrap();
    let stop = StopRule {
        max_iterations: usize::MAX,
        diverge_above: f64::INFINITY,
        ..Default::default()
    };
    let ibvs = Ibvs::new(IbvsConfig::default(), vec![task], stop).unwrap();
    for (scheme, every) in [
        (Scheme::IMAGE_PRED_IMAGE_CORR, 1),
        (Scheme::IMAGE_PRED_IMAGE_CORR, 100),
        (Scheme::IMAGE_PRED_POSE_CORR, 1),
        (Scheme::IMAGE_PRED_POSE_CORR, 100),
    ] {
        let name = format!("{} fed every {every} frames", scheme.name());
        let est = Estimator::new(o_points.clone(), scheme).unwrap();
        let mut c_m_o = fixtures::x_true();
        let mut data = EstimatorData::new(&est, &fixtures::x_wrong()).unwrap();
        let mut law = IbvsData::new(&ibvs);
        let mut meas = Measurements::new(4);
        let (mut s, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
        let mut first_failure = None;
        for k in 0..10_000 {
            meas.hide_all();
            // feature 0 while the true camera still sees the target in front
            if project_points(&c_m_o, &o_points, &mut s, &mut z).is_ok() && k % every == 0 {
                meas.set(0, s[0]);
            }
            // errors ignored, as a careless caller would
            let _ = est.correct(&mut data, &meas);
            let f = data.estimate();
            assert!(
                f.x()
                    .iter()
                    .chain(f.y())
                    .chain(f.z())
                    .all(|v| v.is_finite()),
                "{name}, frame {k}"
            );
            let Ok(out) = ibvs.control(&mut law, data.estimate(), k as f64 * tau, Mount::EyeInHand)
            else {
                continue;
            };
            assert!(
                out.error_norm.is_finite() && out.twist.to_vector6().iter().all(|v| v.is_finite()),
                "{name}, frame {k}"
            );
            c_m_o = out.twist.exp(tau).inverse() * c_m_o;
            match est.predict(
                &mut data,
                &Motion::Twist {
                    c_v: out.twist,
                    tau,
                },
            ) {
                Ok(()) => assert!(
                    first_failure.is_none(),
                    "{name}: a prediction after the model was lost"
                ),
                Err(PredictError::ModelLost { .. }) => assert!(first_failure.is_some(), "{name}"),
                Err(e) => {
                    assert!(first_failure.is_none(), "{name}, frame {k}: {e}");
                    first_failure = Some(k);
                }
            }
        }
        // the failure of the report happens (from frame ~25 here)
        let k = first_failure.expect("the one-feature run loses its image model");
        assert!((10..200).contains(&k), "{name}: lost at frame {k}");
        // re-initialised from a pose in front of the camera, it predicts again
        data.reset(&est, &fixtures::x_true()).unwrap();
        let c_v = vs_geom::Twist::new([0.0, 0.0, 0.01], [0.0; 3]);
        est.predict(&mut data, &Motion::Twist { c_v, tau }).unwrap();
    }
}
