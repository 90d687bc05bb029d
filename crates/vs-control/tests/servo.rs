//! The laws (14)(15) in closed loop with exact motion: a free-flying camera
//! (eye-in-hand) and a static camera watching a target moved by the effector
//! twist (eye-to-hand).

// Test helpers outside #[test] functions panic on fixture errors by design.
#![allow(clippy::expect_used)]

mod common;

use common::*;
use nalgebra::Point3;
use vs_control::{
    Gain, Ibvs, IbvsConfig, IbvsData, InteractionChoice, Inverse, LawSolve, Mount, Status,
    StopOutcome,
};
use vs_geom::{ImagePoint, Pose, VelocityTwistMatrix, project_points};

fn ibvs_with(config: IbvsConfig, eps: f64) -> Ibvs {
    Ibvs::new(
        config,
        vec![task_at(&c_m_o_desired(), &square())],
        stop_rule(eps),
    )
    .expect("valid")
}

fn ibvs(interaction: InteractionChoice, gain: f64, eps: f64) -> Ibvs {
    ibvs_with(
        unsaturated(IbvsConfig {
            interaction,
            gain: Gain::Constant(gain),
            ..Default::default()
        }),
        eps,
    )
}

/// With `Lhat = L(s, Z)` exact, `e_dot = -lambda L L^+ e`; the features of a
/// rigid motion stay (to first order) in the range of `L`, so the error decays
/// as `exp(-lambda t)`, and with one exact step of `tau` per frame as
/// `(1 - lambda tau)^k`. From the paper's initial pose the ratio of `||e_k||`
/// to `||e_0|| (1 - lambda tau)^k` stays within `2.5 lambda tau` of 1: the
/// worst deviations measured are 0.83, 1.7 and 1.8 `lambda tau` at
/// (lambda, tau) = (1, 1 ms), (0.5, 10 ms), (1, 10 ms). They come from the
/// motion within a frame (the twist is held while `L` changes: second-order
/// terms of relative size `O(lambda tau)`), and vanish with tau. The rate read
/// off the log-error is then within 0.5 % of lambda's
/// discrete rate `-ln(1 - lambda tau)/tau`.
#[test]
fn current_decays_exponentially_at_rate_lambda() {
    for (lambda, tau) in [(1.0, 0.001), (0.5, 0.01), (1.0, 0.01)] {
        let law = ibvs(InteractionChoice::Current, lambda, 1e-10);
        let run = fly(&law, &square(), c_m_o_initial(), tau, 200_000);
        let last = run.outputs.last().expect("frames");
        assert_eq!(last.status, Status::Finished(StopOutcome::Converged));
        let e0 = run.outputs[0].error_norm;
        let mut worst: f64 = 0.0;
        for (k, o) in run.outputs.iter().enumerate() {
            let expected = e0 * (1.0 - lambda * tau).powi(k as i32);
            worst = worst.max((o.error_norm / expected - 1.0).abs());
        }
        assert!(
            worst < 2.5 * lambda * tau,
            "lambda {lambda}, tau {tau}: worst ratio {worst}"
        );
        // the rate read off the log-error over the first 5 time constants
        let k5 = (5.0 / (lambda * tau)) as usize;
        let rate = -(run.outputs[k5].error_norm / e0).ln() / (k5 as f64 * tau);
        let discrete = -(1.0 - lambda * tau).ln() / tau;
        assert!(
            (rate - discrete).abs() < 5e-3 * lambda,
            "rate {rate} vs {discrete}"
        );
        let (dt, dr) = run.poses.last().expect("frames").distance(&c_m_o_desired());
        assert!(dt < 1e-8 && dr < 1e-7, "final pose off by {dt} m, {dr} rad");
    }
}

/// DESIRED (the paper's choice, precomputed inverse) and MEAN converge to the
/// desired pose from the paper's initial pose, and so do damped least squares
/// and an adaptive gain. eps = 1e-9 on ||e||: the pose is then within ~1e-9 m
/// (|L| ~ 1/Z* = 2).
#[test]
fn desired_and_mean_converge() {
    let cases = [
        (
            InteractionChoice::Desired,
            Inverse::default(),
            Gain::Constant(0.5),
        ),
        (
            InteractionChoice::Mean,
            Inverse::default(),
            Gain::Constant(0.5),
        ),
        (
            InteractionChoice::Desired,
            Inverse::Dls { mu: 0.005 },
            Gain::Constant(0.5),
        ),
        (
            InteractionChoice::Current,
            Inverse::Dls { mu: 0.005 },
            Gain::Constant(0.5),
        ),
        (
            InteractionChoice::Mean,
            Inverse::default(),
            Gain::Adaptive {
                at_zero: 2.0,
                at_infinity: 0.3,
                slope_at_zero: 10.0,
            },
        ),
    ];
    for (interaction, inverse, gain) in cases {
        let law = ibvs_with(
            IbvsConfig {
                interaction,
                inverse,
                gain,
                ..Default::default()
            },
            1e-9,
        );
        let run = fly(&law, &square(), c_m_o_initial(), 0.04, 5000);
        let last = run.outputs.last().expect("frames");
        assert_eq!(
            last.status,
            Status::Finished(StopOutcome::Converged),
            "{interaction:?} {inverse:?}"
        );
        let (dt, dr) = run.poses.last().expect("frames").distance(&c_m_o_desired());
        assert!(dt < 1e-7 && dr < 1e-6, "{interaction:?}: {dt} m, {dr} rad");
        // Desired with every feature measured uses the inverse computed once
        if interaction == InteractionChoice::Desired {
            assert_eq!(run.outputs[1].solve, LawSolve::Precomputed);
        } else {
            assert_eq!(run.outputs[1].solve, LawSolve::NormalEquations);
        }
    }
}

/// An adaptive gain with the same value at infinity as a constant gain needs
/// less than half its frames (its gain grows to 2 near the goal, against 0.3).
#[test]
fn adaptive_gain_speeds_up_the_end() {
    let frames = |gain| {
        let law = ibvs_with(
            IbvsConfig {
                gain,
                ..Default::default()
            },
            1e-6,
        );
        fly(&law, &square(), c_m_o_initial(), 0.04, 10_000)
            .outputs
            .len()
    };
    let constant = frames(Gain::Constant(0.3));
    let adaptive = frames(Gain::Adaptive {
        at_zero: 2.0,
        at_infinity: 0.3,
        slope_at_zero: 10.0,
    });
    assert!(adaptive < constant / 2, "{adaptive} vs {constant}");
}

/// Saturation scales the whole twist by one factor: the saturated twist is
/// parallel to the unsaturated one (1e-12: one scaling of each component) and
/// within the per-axis limits, and the factor reported is their ratio.
#[test]
fn saturation_keeps_the_direction() {
    let s_free = ibvs(InteractionChoice::Desired, 2.0, 1e-6);
    let limited = ibvs_with(
        IbvsConfig {
            gain: Gain::Constant(2.0),
            v_max: 0.05,
            w_max: 0.1,
            ..Default::default()
        },
        1e-6,
    );
    let (mut s, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
    project_points(&c_m_o_initial(), &square(), &mut s, &mut z).expect("in front");
    let free = s_free
        .control(
            &mut IbvsData::new(&s_free),
            features(&s, &z, &[true; 4]).view(),
            0.0,
            Mount::EyeInHand,
        )
        .expect("valid");
    let sat = limited
        .control(
            &mut IbvsData::new(&limited),
            features(&s, &z, &[true; 4]).view(),
            0.0,
            Mount::EyeInHand,
        )
        .expect("valid");
    assert!((free.saturation - 1.0).abs() < 1e-15);
    assert!(sat.saturation < 1.0);
    let (a, b) = (free.twist.to_vector6(), sat.twist.to_vector6());
    assert!((a * sat.saturation - b).norm() < 1e-12 * a.norm());
    assert!((a.normalize() - b.normalize()).norm() < 1e-12);
    assert!(b.fixed_rows::<3>(0).amax() <= 0.05 + 1e-15);
    assert!(b.fixed_rows::<3>(3).amax() <= 0.1 + 1e-15);
    // one of the limits is reached exactly
    let reached = (b.fixed_rows::<3>(0).amax() - 0.05).abs() < 1e-12
        || (b.fixed_rows::<3>(3).amax() - 0.1).abs() < 1e-12;
    assert!(reached);
}

/// Continuity: the twist starts from zero at the task start and tends to the
/// plain law as exp(-mu t) vanishes; the servo still converges.
#[test]
fn continuity_starts_from_zero() {
    let mu = 4.0;
    let smooth = ibvs_with(
        unsaturated(IbvsConfig {
            continuity_mu: Some(mu),
            ..Default::default()
        }),
        1e-9,
    );
    let plain = ibvs(InteractionChoice::Desired, 0.5, 1e-9);
    let run = fly(&smooth, &square(), c_m_o_initial(), 0.04, 5000);
    assert!(run.outputs[0].twist.to_vector6().norm() < 1e-15);
    assert!(run.outputs[1].twist.to_vector6().norm() > 1e-4);
    assert_eq!(
        run.outputs.last().expect("frames").status,
        Status::Finished(StopOutcome::Converged)
    );
    // frame k of the smooth run against the plain law at the same pose and
    // e(0) exp(-mu t) added back: they agree to rounding (1e-12)
    let k = 10;
    let t = k as f64 * 0.04;
    let (mut s, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
    project_points(&run.poses[k], &square(), &mut s, &mut z).expect("in front");
    let now = plain
        .control(
            &mut IbvsData::new(&plain),
            features(&s, &z, &[true; 4]).view(),
            t,
            Mount::EyeInHand,
        )
        .expect("valid");
    project_points(&run.poses[0], &square(), &mut s, &mut z).expect("in front");
    let first = plain
        .control(
            &mut IbvsData::new(&plain),
            features(&s, &z, &[true; 4]).view(),
            0.0,
            Mount::EyeInHand,
        )
        .expect("valid");
    let expected = now.twist.to_vector6() - first.twist.to_vector6() * (-mu * t).exp();
    assert!((run.outputs[k].twist.to_vector6() - expected).norm() < 1e-12);
}

/// Eye-to-hand (15): a static camera watches the paper's non-coplanar target
/// carried by the effector; the effector moves by its own twist,
/// `cMe <- cMe exp(tau e_v^)`, with `eVc` from the current `eMc`. The servo
/// converges to the desired pose of the effector in the camera frame.
#[test]
fn eye_to_hand_converges() {
    // target points in the effector frame (the paper's), eMo = I
    let e_points = [
        Point3::new(0.0, 0.023, -0.134),
        Point3::new(0.0, 0.023, -0.247),
        Point3::new(-0.057, 0.0, -0.132),
        Point3::new(-0.057, -0.113, -0.13),
    ];
    // desired: the effector 0.6 m in front of the camera, target facing it
    let c_m_e_star = Pose::from_vector6(&[0.05, 0.0, 0.6, 0.0, 0.0, 0.0]).expect("finite")
        * Pose::from_vector6(&[0.0, 0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0])
            .expect("finite");
    let task = task_at(&c_m_e_star, &e_points);
    for interaction in [InteractionChoice::Desired, InteractionChoice::Current] {
        let law = Ibvs::new(
            IbvsConfig {
                interaction,
                ..Default::default()
            },
            vec![task.clone()],
            stop_rule(1e-9),
        )
        .expect("valid");
        let mut data = IbvsData::new(&law);
        let mut c_m_e = c_m_e_star
            * Pose::from_vector6(&[0.04, -0.03, 0.05, 0.2, -0.15, 0.25]).expect("finite");
        let (mut s, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
        let tau = 0.04;
        let mut last = None;
        let e_first = {
            project_points(&c_m_e, &e_points, &mut s, &mut z).expect("in front");
            (0..4)
                .map(|i| (s[i].x - task.s_star[i].x).hypot(s[i].y - task.s_star[i].y))
                .sum::<f64>()
        };
        assert!(e_first > 0.05);
        for k in 0..5000 {
            project_points(&c_m_e, &e_points, &mut s, &mut z).expect("in front");
            let e_v_c = VelocityTwistMatrix::from_pose(&c_m_e.inverse());
            let out = law
                .control(
                    &mut data,
                    features(&s, &z, &[true; 4]).view(),
                    k as f64 * tau,
                    Mount::EyeToHand { e_v_c: &e_v_c },
                )
                .expect("valid");
            last = Some(out.status);
            if out.status.is_finished() {
                break;
            }
            c_m_e = c_m_e * out.twist.exp(tau);
        }
        assert_eq!(
            last,
            Some(Status::Finished(StopOutcome::Converged)),
            "{interaction:?}"
        );
        let (dt, dr) = c_m_e.distance(&c_m_e_star);
        assert!(dt < 1e-7 && dr < 1e-6, "{interaction:?}: {dt} m, {dr} rad");
    }
}

/// The eye-to-hand twist is the eye-in-hand one carried to the effector and
/// negated: `e_v = -eVc c_v` (rounding only, 1e-14).
#[test]
fn eye_to_hand_is_minus_e_v_c_times_eye_in_hand() {
    let law = ibvs(InteractionChoice::Mean, 0.7, 1e-6);
    let (mut s, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
    project_points(&c_m_o_initial(), &square(), &mut s, &mut z).expect("in front");
    let e_m_c = Pose::from_vector6(&[0.1, -0.2, 0.3, 0.4, -0.5, 0.6]).expect("finite");
    let e_v_c = VelocityTwistMatrix::from_pose(&e_m_c);
    let c_v = law
        .control(
            &mut IbvsData::new(&law),
            features(&s, &z, &[true; 4]).view(),
            0.0,
            Mount::EyeInHand,
        )
        .expect("valid")
        .twist;
    let e_v = law
        .control(
            &mut IbvsData::new(&law),
            features(&s, &z, &[true; 4]).view(),
            0.0,
            Mount::EyeToHand { e_v_c: &e_v_c },
        )
        .expect("valid")
        .twist;
    assert!((e_v.to_vector6() + e_v_c.apply(&c_v).to_vector6()).norm() < 1e-14);
}
