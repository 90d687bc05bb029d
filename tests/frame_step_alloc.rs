//! The whole per-frame step (correct, control law (14) or (15) with DESIRED
//! `Lhat`, predict with a twist or a displacement) allocates nothing once the
//! estimator, the law and their data are built: a counting global allocator
//! watches the test thread over many frames of every scheme, at N = 4 and
//! N = 1024, with every feature measured, one hidden, and none.

// Fixtures are built from constants: a failure is a bug of the test itself.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vs_control::{Ibvs, IbvsConfig, IbvsData, Mount, StopRule, Task};
use vs_geom::{ImagePoint, VelocityTwistMatrix, project_points};
use vs_predict::{Estimator, EstimatorData, Measurements, Motion, Scheme};
use vs_testkit::fixtures;

#[global_allocator]
static GLOBAL: vs_testkit::CountingAllocator = vs_testkit::CountingAllocator;

#[test]
fn whole_frame_step_does_not_allocate() {
    let tau = 1e-3;
    for n in [4usize, 1024] {
        let o_points = fixtures::target(n);
        let (truth, model, star) = fixtures::frame_poses();
        let mut s_true = vec![ImagePoint::default(); n];
        let mut z_true = vec![0.0; n];
        project_points(&truth, &o_points, &mut s_true, &mut z_true).unwrap();
        let task = Task::from_pose(&star, &o_points).unwrap();
        let stop = StopRule {
            max_iterations: usize::MAX,
            ..Default::default()
        };
        let ibvs = Ibvs::new(IbvsConfig::default(), vec![task], stop).unwrap();
        for scheme in Scheme::PAPER {
            let est = Estimator::new(o_points.clone(), scheme).unwrap();
            let mut data = EstimatorData::new(&est, &model).unwrap();
            let mut law = IbvsData::new(&ibvs);
            let mut meas = Measurements::new(n);
            let frames = 600;
            let e_v_c = VelocityTwistMatrix::identity();
            let mut checksum = 0.0;
            let mut pose_corrected = 0;
            let tracking = vs_testkit::track();
            for k in 0..frames {
                // all measured, then one hidden, then none, in turn
                meas.set_all(&s_true);
                match k % 3 {
                    0 => {}
                    1 => meas.hide(k % n),
                    _ => meas.hide_all(),
                }
                let report = est.correct(&mut data, &meas).unwrap();
                pose_corrected += usize::from(report.pose_corrected);
                // eye-in-hand, and every fourth frame eye-to-hand with a
                // static camera whose frame is the effector's
                let eye_to_hand = k % 4 == 3;
                let mount = if eye_to_hand {
                    Mount::EyeToHand { e_v_c: &e_v_c }
                } else {
                    Mount::EyeInHand
                };
                let out = ibvs
                    .control(&mut law, data.estimate(), k as f64 * tau, mount)
                    .unwrap();
                checksum += out.error_norm + report.residual;
                let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                // the camera twist: c_v, or -cVe e_v for the effector's twist
                let c_v = out.twist.scaled(if eye_to_hand { -sign } else { sign });
                // the twist over the period, or the displacement it gives
                let motion = if k % 5 < 2 {
                    Motion::Displacement {
                        c0_m_c1: c_v.exp(tau),
                    }
                } else {
                    Motion::Twist { c_v, tau }
                };
                est.predict(&mut data, &motion).unwrap();
            }
            let allocations = tracking.count();
            drop(tracking);
            assert!(checksum.is_finite(), "{} N = {n}", scheme.name());
            // the step really ran its pose correction where the scheme has one
            // (frames with all or all but one measured: two frames in three)
            if scheme.keeps_pose() && !matches!(scheme.correction, vs_predict::Correction::Image) {
                assert_eq!(pose_corrected, 2 * frames / 3, "{} N = {n}", scheme.name());
            }
            assert_eq!(
                allocations,
                0,
                "{} N = {n}: {allocations} allocations",
                scheme.name()
            );
        }
    }
}
