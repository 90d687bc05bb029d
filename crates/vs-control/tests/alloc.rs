//! The per-frame law allocates nothing once the model and its data are built:
//! a counting global allocator over many frames of every interaction choice,
//! policy and inverse, both laws, the SVD fall-back, the continuity term,
//! task switches and finished frames.

// Test helpers outside #[test] functions panic on fixture errors by design.
#![allow(clippy::expect_used)]

mod common;

use common::*;
use nalgebra::Point3;
use vs_control::{
    Gain, Ibvs, IbvsConfig, IbvsData, InteractionChoice, Inverse, LawSolve, MissingPolicy, Mount,
    StopRule,
};
use vs_geom::{FeatureState, ImagePoint, ImageWindow, Pose, VelocityTwistMatrix, project_points};

#[global_allocator]
static GLOBAL: vs_testkit::CountingAllocator = vs_testkit::CountingAllocator;

/// Five points, three of them collinear (0, 1, 4): measuring only those three
/// leaves a rank-deficient system, which takes the SVD fall-back.
fn target() -> [Point3<f64>; 5] {
    let [a, b, c, d] = square();
    [a, b, c, d, Point3::new(0.0, -0.05, 0.0)]
}

#[test]
fn no_allocation_per_frame() {
    let o_points = target();
    let tasks = vec![
        task_at(
            &Pose::from_vector6(&[0.0, 0.0, 0.6, 0.0, 0.0, 0.0]).expect("finite"),
            &o_points,
        ),
        task_at(&c_m_o_desired(), &o_points),
    ];
    // everything built before counting
    let mut laws = Vec::new();
    for interaction in [
        InteractionChoice::Desired,
        InteractionChoice::Current,
        InteractionChoice::Mean,
    ] {
        for missing in [
            MissingPolicy::Predict,
            MissingPolicy::Drop,
            MissingPolicy::Weight,
        ] {
            for inverse in [Inverse::default(), Inverse::Dls { mu: 0.01 }] {
                for continuity_mu in [None, Some(2.0)] {
                    let config = IbvsConfig {
                        interaction,
                        missing,
                        inverse,
                        continuity_mu,
                        gain: Gain::Adaptive {
                            at_zero: 2.0,
                            at_infinity: 0.4,
                            slope_at_zero: 10.0,
                        },
                        weight_window: Some(
                            ImageWindow::centered_normalized(&Default::default(), 0.2, 0.2)
                                .expect("valid"),
                        ),
                        ..Default::default()
                    };
                    let sw = StopRule {
                        eps: 1e-4,
                        frames: 2,
                        max_iterations: 150,
                        diverge_above: 10.0,
                        require_measured: false,
                    };
                    let ibvs = Ibvs::new(config, tasks.clone(), sw).expect("valid");
                    let data = IbvsData::new(&ibvs);
                    laws.push((ibvs, data));
                }
            }
        }
    }
    let (mut s, mut z) = ([ImagePoint::default(); 5], [0.0; 5]);
    let masks = [
        [true; 5],
        [true, true, false, true, true],
        [true, true, false, false, true], // collinear: SVD fall-back
        [true, false, false, false, false],
    ];
    let mut features = FeatureState::new(5);
    let mut svd_frames = 0;
    let mut frames = 0;
    let tracking = vs_testkit::track();
    for (ibvs, data) in laws.iter_mut() {
        let mut c_m_o = c_m_o_initial();
        for k in 0..200 {
            project_points(&c_m_o, &o_points, &mut s, &mut z).expect("in front");
            let mask = &masks[(k / 40) % masks.len()];
            let t = k as f64 * 0.04;
            features.fill_from(&s, &z, mask).expect("one length");
            let out = if k % 2 == 0 {
                ibvs.control(data, features.view(), t, Mount::EyeInHand)
                    .expect("valid")
            } else {
                let e_v_c = VelocityTwistMatrix::from_pose(&c_m_o);
                let mount = Mount::EyeToHand { e_v_c: &e_v_c };
                ibvs.control(data, features.view(), t, mount)
                    .expect("valid")
            };
            if matches!(out.solve, LawSolve::Svd { .. }) {
                svd_frames += 1;
            }
            if out.status.is_finished() {
                data.resume();
            }
            frames += 1;
            if k % 2 == 0 {
                c_m_o = out.twist.exp(0.04).inverse() * c_m_o;
            }
        }
    }
    let allocations = tracking.count();
    assert_eq!(
        allocations, 0,
        "{allocations} allocations in {frames} frames"
    );
    assert!(svd_frames > 0, "the SVD fall-back was not exercised");
    // the counter is live: one allocation is seen
    let probe: Vec<u8> = Vec::with_capacity(std::hint::black_box(8));
    assert!(tracking.count() > allocations);
    drop(probe);
}
