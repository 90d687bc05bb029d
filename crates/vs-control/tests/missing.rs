//! The missing-feature policies: DROP (rows removed, its stop outcome) and
//! WEIGHT (Garcia-Aracil's continuous weighting), against pseudo-inverses
//! computed directly, and the continuity of WEIGHT at a window border.

// Test helpers outside #[test] functions panic on fixture errors by design.
#![allow(clippy::expect_used)]

mod common;

use common::*;
use nalgebra::{DMatrix, DVector, Point3};
use proptest::prelude::*;
use vs_control::{
    Gain, Ibvs, IbvsConfig, IbvsData, InteractionChoice, LawSolve, MissingPolicy, Mount, Status,
    StopOutcome, StopRule, visibility_weight,
};
use vs_geom::{
    CameraIntrinsics, DEFAULT_RCOND, ImagePoint, ImageWindow, Pose, Twist, pinv, point_interaction,
    project_points,
};

const CHOICES: [InteractionChoice; 3] = [
    InteractionChoice::Desired,
    InteractionChoice::Current,
    InteractionChoice::Mean,
];

fn law(interaction: InteractionChoice, missing: MissingPolicy, o_points: &[Point3<f64>]) -> Ibvs {
    Ibvs::new(
        unsaturated(IbvsConfig {
            interaction,
            missing,
            gain: Gain::Constant(0.5),
            ..Default::default()
        }),
        vec![task_at(&c_m_o_desired(), o_points)],
        StopRule::default(),
    )
    .expect("valid")
}

/// The weighted system `(W Lhat, W e)` of the law, built directly.
fn weighted_system(
    ibvs: &Ibvs,
    s: &[ImagePoint],
    z: &[f64],
    weights: &[f64],
) -> (DMatrix<f64>, DVector<f64>) {
    let n = s.len();
    let task = ibvs.task(0).expect("task");
    let mut a = DMatrix::zeros(2 * n, 6);
    let mut b = DVector::zeros(2 * n);
    for i in 0..n {
        let l_star = *ibvs.desired_interaction(0, i).expect("feature");
        let l = match ibvs.config().interaction {
            InteractionChoice::Desired => l_star,
            InteractionChoice::Current => point_interaction(&s[i], z[i]),
            InteractionChoice::Mean => (point_interaction(&s[i], z[i]) + l_star) * 0.5,
        };
        a.fixed_view_mut::<2, 6>(2 * i, 0)
            .copy_from(&(l * weights[i]));
        b[2 * i] = weights[i] * (s[i].x - task.s_star[i].x);
        b[2 * i + 1] = weights[i] * (s[i].y - task.s_star[i].y);
    }
    (a, b)
}

/// `-lambda (W Lhat)^+ W e` written out with an allocating SVD pseudo-inverse.
fn reference(
    ibvs: &Ibvs,
    s: &[ImagePoint],
    z: &[f64],
    weights: &[f64],
    lambda: f64,
) -> nalgebra::Vector6<f64> {
    let (a, b) = weighted_system(ibvs, s, z, weights);
    let (p, _) = pinv(&a, DEFAULT_RCOND).expect("finite");
    let q = p * b;
    nalgebra::Vector6::from_column_slice(q.as_slice()) * -lambda
}

/// Condition number of the kept part of `W Lhat` (singular values above
/// `DEFAULT_RCOND` times the largest), to scale tolerances: the law's normal
/// equations lose `cond^2 eps` against the reference SVD.
fn weighted_condition(ibvs: &Ibvs, s: &[ImagePoint], z: &[f64], weights: &[f64]) -> f64 {
    let (a, _) = weighted_system(ibvs, s, z, weights);
    let sv = a.singular_values();
    let smax = sv.max();
    let smin = sv
        .iter()
        .copied()
        .filter(|&v| v > DEFAULT_RCOND * smax)
        .fold(f64::INFINITY, f64::min);
    smax / smin
}

/// Fewer than min_points = 3 measured points: the documented outcome is a
/// zero twist with `Finished(TooFewFeatures)`, latched until `resume`.
#[test]
fn drop_with_two_points_stops_with_too_few_features() {
    for interaction in CHOICES {
        let ibvs = law(interaction, MissingPolicy::Drop, &square());
        let mut data = IbvsData::new(&ibvs);
        let (mut s, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
        project_points(&c_m_o_initial(), &square(), &mut s, &mut z).expect("in front");
        let measured = [true, false, true, false];
        let out = ibvs
            .control(
                &mut data,
                features(&s, &z, &measured).view(),
                0.0,
                Mount::EyeInHand,
            )
            .expect("valid");
        assert_eq!(out.status, Status::Finished(StopOutcome::TooFewFeatures));
        assert_eq!(out.twist, Twist::zero());
        assert_eq!(out.used_features, 2);
        assert_eq!(out.solve, LawSolve::Stopped);
        // latched, even with every point back
        let again = ibvs
            .control(
                &mut data,
                features(&s, &z, &[true; 4]).view(),
                0.04,
                Mount::EyeInHand,
            )
            .expect("valid");
        assert_eq!(again.status, Status::Finished(StopOutcome::TooFewFeatures));
        assert_eq!(again.twist, Twist::zero());
        // resume: the law goes on
        data.resume();
        let back = ibvs
            .control(
                &mut data,
                features(&s, &z, &[true; 4]).view(),
                0.08,
                Mount::EyeInHand,
            )
            .expect("valid");
        assert_eq!(back.status, Status::Running);
        assert!(back.twist.to_vector6().norm() > 1e-3);
        // the unmeasured features may hold garbage: they are not read
        let mut s_bad = s;
        s_bad[3] = ImagePoint::new(f64::NAN, 0.0);
        let mut data = IbvsData::new(&ibvs);
        assert!(
            ibvs.control(
                &mut data,
                features(&s_bad, &z, &[true, true, true, false]).view(),
                0.0,
                Mount::EyeInHand
            )
            .is_ok()
        );
        assert!(
            ibvs.control(
                &mut data,
                features(&s_bad, &z, &[true; 4]).view(),
                0.04,
                Mount::EyeInHand
            )
            .is_err()
        );
    }
}

/// With one point dropped, the law is the pseudo-inverse of the other rows
/// (normal equations against an SVD: 1e-9 relative, cond(L) ~ 1e2 here).
#[test]
fn drop_equals_pinv_of_measured_rows() {
    for interaction in CHOICES {
        let ibvs = law(interaction, MissingPolicy::Drop, &square());
        let (mut s, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
        project_points(&c_m_o_initial(), &square(), &mut s, &mut z).expect("in front");
        let measured = [true, true, false, true];
        let out = ibvs
            .control(
                &mut IbvsData::new(&ibvs),
                features(&s, &z, &measured).view(),
                0.0,
                Mount::EyeInHand,
            )
            .expect("valid");
        assert_eq!(out.solve, LawSolve::NormalEquations);
        assert_eq!(out.used_features, 3);
        let expected = reference(&ibvs, &s, &z, &[1.0, 1.0, 0.0, 1.0], 0.5);
        let got = out.twist.to_vector6();
        assert!(
            (got - expected).norm() < 1e-9 * expected.norm(),
            "{interaction:?}: {got} vs {expected}"
        );
        // the reported error is over the measured features only
        let task = ibvs.task(0).expect("task");
        let e2: f64 = [0, 1, 3]
            .iter()
            .map(|&i| (s[i].x - task.s_star[i].x).powi(2) + (s[i].y - task.s_star[i].y).powi(2))
            .sum();
        assert!((out.error_norm - e2.sqrt()).abs() < 1e-15);
    }
}

fn pentagon() -> [Point3<f64>; 6] {
    let [a, b, c, d] = square();
    [
        a,
        b,
        c,
        d,
        Point3::new(0.0, 0.03, 0.02),
        Point3::new(0.03, -0.01, -0.03),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// DROP and WEIGHT against the directly computed `(W L)^+ W e`, for random
    /// poses near the goal, random masks (>= 3 measured) and every `Lhat`
    /// (relative tolerance scaled by the conditioning: the normal equations
    /// square it, and three-point subsets can reach cond ~ 1e4).
    #[test]
    fn policies_equal_weighted_pinv(
        x in prop::array::uniform6(-0.1..0.1f64),
        mask in prop::array::uniform6(any::<bool>()),
        choice in 0usize..3,
    ) {
        prop_assume!(mask.iter().filter(|&&m| m).count() >= 3);
        let o_points = pentagon();
        let c_m_o = Pose::from_vector6(&[x[0], x[1], 0.6 + x[2], x[3], x[4], x[5]]).expect("finite");
        let (mut s, mut z) = ([ImagePoint::default(); 6], [0.0; 6]);
        project_points(&c_m_o, &o_points, &mut s, &mut z).expect("in front");
        for missing in [MissingPolicy::Drop, MissingPolicy::Weight] {
            let mut ibvs_config = unsaturated(IbvsConfig {
                interaction: CHOICES[choice],
                missing,
                ..Default::default()
            });
            // a window whose border band the points of this pose reach
            ibvs_config.weight_window = Some(ImageWindow::centered_normalized(&ibvs_config.camera, 0.13, 0.13).expect("valid"));
            ibvs_config.weight_border = 30.0;
            let ibvs = Ibvs::new(ibvs_config, vec![task_at(&c_m_o_desired(), &o_points)], StopRule::default()).expect("valid");
            let mut data = IbvsData::new(&ibvs);
            let out = ibvs.control(&mut data, features(&s, &z, &mask).view(), 0.0, Mount::EyeInHand).expect("valid");
            if out.status.is_finished() {
                prop_assert_eq!(out.status, Status::Finished(StopOutcome::TooFewFeatures));
                prop_assert!(out.used_features < 3);
                continue;
            }
            let w = data.weights().to_vec();
            for i in 0..6 {
                let expected = if !mask[i] { 0.0 } else if missing == MissingPolicy::Drop { 1.0 } else {
                    visibility_weight(&ibvs_config.weight_window.expect("set"), &ibvs_config.camera, 30.0, &s[i])
                };
                prop_assert!((w[i] - expected).abs() < 1e-15);
            }
            let expected = reference(&ibvs, &s, &z, &w, 0.5);
            let got = out.twist.to_vector6();
            // 1e-8, or 100 cond^2 eps when three-point subsets are worse
            // conditioned (cond up to ~1e4: the pivot-ratio test's limit)
            let cond = weighted_condition(&ibvs, &s, &z, &w);
            let tol = 1e-8_f64.max(100.0 * cond * cond * f64::EPSILON);
            prop_assert!((got - expected).norm() <= tol * expected.norm().max(1e-12),
                "{:?} {:?}: {} vs {} (cond {})", CHOICES[choice], missing, got, expected, cond);
        }
    }
}

/// Open-loop sweep: the camera, 0.6 m from the target and turned away from
/// the goal (so that the error is not in the range of `L*`, and removing a
/// feature changes the least-squares twist), translates along x at 6 cm/s for
/// 1 s; the fifth point of the target crosses the right border of a +-0.25
/// window (the other four stay inside, out of the weighting band). Returns the
/// largest change of the twist between consecutive frames.
fn largest_jump(ibvs: &Ibvs, tau: f64) -> f64 {
    let [a, b, c, d] = square();
    let o_points = [a, b, c, d, Point3::new(0.12, 0.0, 0.0)];
    let cam = ibvs.config().camera;
    let window = ImageWindow::centered_normalized(&cam, 0.25, 0.25).expect("valid");
    let c_m_o0 = Pose::from_vector6(&[0.0, 0.0, 0.6, 0.1, -0.1, 0.2]).expect("finite");
    let c_v = Twist::new([-0.06, 0.0, 0.0], [0.0; 3]);
    let mut data = IbvsData::new(ibvs);
    let (mut s, mut z) = ([ImagePoint::default(); 5], [0.0; 5]);
    let mut previous: Option<nalgebra::Vector6<f64>> = None;
    let mut jump: f64 = 0.0;
    let frames = (1.0 / tau).round() as usize;
    for k in 0..=frames {
        let t = k as f64 * tau;
        let c_m_o = c_v.exp(t).inverse() * c_m_o0;
        project_points(&c_m_o, &o_points, &mut s, &mut z).expect("in front");
        let mut measured = [true; 5];
        for i in 0..5 {
            measured[i] = window.contains(&cam, &s[i]);
        }
        assert_eq!(measured[..4], [true; 4]);
        let out = ibvs
            .control(
                &mut data,
                features(&s, &z, &measured).view(),
                t,
                Mount::EyeInHand,
            )
            .expect("valid");
        assert!(!out.status.is_finished());
        let v = out.twist.to_vector6();
        if let Some(p) = previous {
            jump = jump.max((v - p).norm());
        }
        previous = Some(v);
    }
    // the sweep did cross: the fifth point ends outside
    assert!(!window.contains(&cam, &s[4]));
    jump
}

/// WEIGHT is continuous across the border: the largest twist change between
/// frames is proportional to the frame period (a quarter of the period gives
/// a quarter of the jump, within 20 %), while DROP's jump, a discontinuity,
/// does not shrink with the period and is far larger.
#[test]
fn weight_is_continuous_across_the_border() {
    let [a, b, c, d] = square();
    let o_points = [a, b, c, d, Point3::new(0.12, 0.0, 0.0)];
    for interaction in CHOICES {
        let make = |missing| {
            let mut config = unsaturated(IbvsConfig {
                interaction,
                missing,
                ..Default::default()
            });
            config.weight_window = Some(
                ImageWindow::centered_normalized(&CameraIntrinsics::default(), 0.25, 0.25)
                    .expect("valid"),
            );
            config.weight_border = 20.0;
            Ibvs::new(
                config,
                vec![task_at(&c_m_o_desired(), &o_points)],
                StopRule::default(),
            )
            .expect("valid")
        };
        let weight = make(MissingPolicy::Weight);
        let drop = make(MissingPolicy::Drop);
        let (w1, w4) = (largest_jump(&weight, 0.01), largest_jump(&weight, 0.0025));
        let (d1, d4) = (largest_jump(&drop, 0.01), largest_jump(&drop, 0.0025));
        assert!(
            (w4 / w1 - 0.25).abs() < 0.05,
            "{interaction:?}: weight jumps {w1} then {w4}"
        );
        assert!(d4 / d1 > 0.8, "{interaction:?}: drop jumps {d1} then {d4}");
        assert!(d4 > 10.0 * w4, "{interaction:?}: drop {d4} vs weight {w4}");
    }
}
