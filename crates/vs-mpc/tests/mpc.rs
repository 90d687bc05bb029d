//! The predictive controller on the paper's target: the constraints hold on
//! the solver's output, closed loops converge inside the window, infeasible
//! problems give the documented fallback, and the unconstrained one-step
//! problem is a Gauss-Newton step of the law (14).
#![allow(clippy::expect_used)]

use nalgebra::{DMatrix, Point3};
use proptest::prelude::*;
use vs_control::{Gain, Ibvs, IbvsConfig, IbvsData, InteractionChoice, Mount, StopRule, Task};
use vs_geom::{
    CameraIntrinsics, FeatureState, ImagePoint, ImageWindow, Pose, Twist, project_points,
};
use vs_mpc::{JointLimits, JointState, Mpc, MpcConfig, MpcData, MpcError, MpcInput, MpcOutcome};

fn square() -> Vec<Point3<f64>> {
    vec![
        Point3::new(-0.05, -0.05, 0.0),
        Point3::new(0.05, -0.05, 0.0),
        Point3::new(0.05, 0.05, 0.0),
        Point3::new(-0.05, 0.05, 0.0),
    ]
}

fn project(c_m_o: &Pose, o: &[Point3<f64>]) -> (Vec<ImagePoint>, Vec<f64>) {
    let mut s = vec![ImagePoint::default(); o.len()];
    let mut z = vec![0.0; o.len()];
    project_points(c_m_o, o, &mut s, &mut z).expect("in front");
    (s, z)
}

fn pose(x: [f64; 6]) -> Pose {
    Pose::from_vector6(&x).expect("finite")
}

const PAPER_X0: [f64; 6] = [-0.072, -0.035, 1.21, -0.35, 0.34, 0.050];

/// The paper's B: window +-0.12 normalized.
fn paper_b(config: MpcConfig) -> (Mpc, CameraIntrinsics, ImageWindow) {
    let cam = CameraIntrinsics::default();
    let window = ImageWindow::centered_normalized(&cam, 0.12, 0.12).expect("window");
    let mpc = Mpc::new(config, square(), cam, window, 0.04, JointLimits::default()).expect("model");
    (mpc, cam, window)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// On random starts whose features lie in the margin-narrowed window and
    /// random desired poses, every feature the solution predicts over the
    /// horizon (the nonlinear prediction at the returned twists, not its
    /// linearisation) lies in the narrowed window to 0.5 px: the SQP's
    /// accepted iterate satisfies the linearised rows to the QP's tolerance
    /// (1e-8), and the linearisation error of a step of at most
    /// `tau (v_max, w_max)` on features moves them by well under a pixel.
    /// With the 10 px margin, no feature ever reaches the real window.
    #[test]
    fn constraints_hold_on_the_solution(
        x in prop::array::uniform6(-1.0..1.0f64),
        d in prop::array::uniform6(-1.0..1.0f64),
        np in prop::sample::select(vec![5usize, 10, 20]),
        nc in 1usize..4) {
        let (mpc, cam, window) = paper_b(MpcConfig { np, nc, ..Default::default() });
        let o = square();
        let c_m_o = pose([0.1 * x[0], 0.1 * x[1], 0.9 + 0.3 * x[2], 0.3 * x[3], 0.3 * x[4], 0.5 * x[5]]);
        let (s, _) = project(&c_m_o, &o);
        let narrowed = ImageWindow::new(window.u_min + 10.0, window.v_min + 10.0, window.u_max - 10.0, window.v_max - 10.0).expect("window");
        prop_assume!(s.iter().all(|p| narrowed.contains(&cam, p)));
        let desired = pose([0.02 * d[0], 0.02 * d[1], 0.5 + 0.05 * d[2], 0.05 * d[3], 0.05 * d[4], 0.3 * d[5]]);
        let (s_star, _) = project(&desired, &o);
        let mut data = MpcData::new(&mpc).expect("data");
        let input = MpcInput { c_m_o, s_star: &s_star, s_current: None, joints: None };
        let sol = mpc.solve(&mut data, &input).expect("feasible: the start is inside");
        prop_assert!(sol.max_violation_px < 0.5, "{}", sol.max_violation_px);
        for k in 0..=np {
            for i in 0..4 {
                let p = cam.to_pixel(&data.predicted_feature(k, i).expect("in range"));
                prop_assert!(window.contains_pixel(&p), "k {k} i {i}: {p:?}");
            }
        }
        let c = sol.c_v.to_vector6();
        for j in 0..6 {
            let max = if j < 3 { 0.5 } else { 1.0 };
            // the QP's feasibility tolerance on a bound of order 1
            prop_assert!(c[j].abs() <= max + 1e-7);
        }
    }
}

/// A closed loop on the exact model (free-flying camera that moves as
/// commanded): from the paper's x(t0) the camera reaches the desired pose,
/// and the features never leave the +-0.12 window.
#[test]
fn closed_loop_paper_b_converges_inside_the_window() {
    let (mpc, cam, window) = paper_b(MpcConfig::default());
    let o = square();
    let desired = pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0]);
    let (s_star, _) = project(&desired, &o);
    let mut data = MpcData::new(&mpc).expect("data");
    let mut c_m_o = pose(PAPER_X0);
    let mut frames = 0;
    for k in 0..600 {
        let (s, _) = project(&c_m_o, &o);
        assert!(
            s.iter().all(|p| window.contains(&cam, p)),
            "frame {k}: {s:?}"
        );
        let input = MpcInput {
            c_m_o,
            s_star: &s_star,
            s_current: Some(&s),
            joints: None,
        };
        let sol = mpc.solve(&mut data, &input).expect("solves");
        c_m_o = sol.c_v.exp(0.04).inverse() * c_m_o;
        frames = k;
        let (dt, dr) = c_m_o.distance(&desired);
        if dt < 1e-4 && dr < 1e-3 {
            break;
        }
    }
    let (dt, dr) = c_m_o.distance(&desired);
    println!("converged in {frames} frames: {dt} m, {dr} rad");
    assert!(dt < 1e-3 && dr < 1e-2, "{dt} {dr} after {frames} frames");
}

/// The largest excursion of the features beyond the window narrowed by
/// `margin` pixels, pixels (0 inside).
fn excursion_px(
    cam: &CameraIntrinsics,
    window: &ImageWindow,
    margin: f64,
    s: &[ImagePoint],
) -> f64 {
    s.iter()
        .map(|p| {
            let q = cam.to_pixel(p);
            (window.u_min + margin - q.u)
                .max(q.u - window.u_max + margin)
                .max(window.v_min + margin - q.v)
                .max(q.v - window.v_max + margin)
                .max(0.0)
        })
        .fold(0.0, f64::max)
}

/// A feature already far outside the window cannot be brought back within
/// one step at the velocity bounds. With hard visibility rows
/// (`slack_weight = None`) the first QP is infeasible: `solve` says so and
/// `control` applies the fallback (saturated to the bounds, its direction
/// kept), which becomes the warm start. With the default soft rows the same
/// problem solves: a finite twist, a positive slack, and the features it
/// predicts one step ahead are nearer the window than they are now (the
/// exact penalty pulls them in as fast as the bounds allow).
#[test]
fn infeasible_problem_gives_the_documented_behaviour() {
    let slow = MpcConfig {
        v_max: 0.01,
        w_max: 0.01,
        ..Default::default()
    };
    let o = square();
    let (s_star, _) = project(&pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0]), &o);
    // the target off to the side: x ~ 0.3, far beyond 0.12
    let c_m_o = pose([0.35, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let input = MpcInput {
        c_m_o,
        s_star: &s_star,
        s_current: None,
        joints: None,
    };
    // soft (the default): solved, the violation reduced
    let (mpc, cam, window) = paper_b(slow);
    let mut data = MpcData::new(&mpc).expect("data");
    let sol = mpc
        .solve(&mut data, &input)
        .expect("soft rows are always feasible");
    assert!(sol.c_v.check_finite().is_ok());
    let (s0, _) = project(&c_m_o, &o);
    let before = excursion_px(&cam, &window, mpc.margin_px(), &s0);
    assert!(before > 100.0, "{before}");
    // more than 1 px of slack, hundreds of pixels in fact
    assert!(sol.slack_px > 1.0, "{}", sol.slack_px);
    let s1: Vec<ImagePoint> = (0..4)
        .map(|i| data.predicted_feature(1, i).expect("in range"))
        .collect();
    let predicted = excursion_px(&cam, &window, mpc.margin_px(), &s1);
    // the exact motion of the camera by that twist gives the same features
    let (s1_true, _) = project(&(sol.c_v.exp(0.04).inverse() * c_m_o), &o);
    let moved = excursion_px(&cam, &window, mpc.margin_px(), &s1_true);
    assert!((predicted - moved).abs() < 1e-9, "{predicted} vs {moved}");
    // at 0.01 rad/s about y for 0.04 s the features move by about 0.3 px
    // (x^2 + 1 times px tau w_max); translation adds a little: the step
    // must take most of it
    assert!(moved < before - 0.2, "{before} -> {moved}");
    // hard rows: Infeasible and the fallback, as before
    let (mpc, _, _) = paper_b(MpcConfig {
        slack_weight: None,
        ..slow
    });
    let mut data = MpcData::new(&mpc).expect("data");
    let e = mpc.solve(&mut data, &input).unwrap_err();
    assert!(matches!(e, MpcError::Infeasible { .. }), "{e}");
    let ibvs_twist = Twist::new([0.2, 0.0, 0.1], [0.0, 0.05, 0.0]);
    let out = mpc.control(&mut data, &input, &ibvs_twist);
    assert!(matches!(
        out.outcome,
        MpcOutcome::Fallback(MpcError::Infeasible { .. })
    ));
    // saturated by one factor: 0.01 / 0.2
    let expected = ibvs_twist.scaled(0.05);
    assert!((out.c_v.to_vector6() - expected.to_vector6()).norm() < 1e-15);
    assert_eq!(data.planned_twist(0), Some(Twist::zero()));
    // a NaN fallback gives the zero twist, not a NaN
    let out = mpc.control(
        &mut data,
        &input,
        &Twist::new([f64::NAN, 0.0, 0.0], [0.0; 3]),
    );
    assert_eq!(out.c_v, Twist::zero());
}

/// Soft rows still report what no twist can fix: joints beyond their
/// limits make the first QP infeasible, and `control` falls back.
#[test]
fn joints_beyond_their_limits_are_infeasible_with_soft_rows() {
    let cam = CameraIntrinsics::default();
    let window = ImageWindow::centered_normalized(&cam, 0.3, 0.3).expect("window");
    let limits = JointLimits {
        q_min: vec![-1.0],
        q_max: vec![0.01],
        q_dot_max: vec![0.2],
    };
    let mpc = Mpc::new(MpcConfig::default(), square(), cam, window, 0.04, limits).expect("model");
    let (s_star, _) = project(&pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0]), &square());
    let mut m = DMatrix::zeros(1, 6);
    m[(0, 2)] = 1.0;
    // 0.5 beyond q_max: at 0.2 per second, 0.004 per step, not back in one
    let q = [0.51];
    let input = MpcInput {
        c_m_o: pose([0.0, 0.0, 0.8, 0.0, 0.0, 0.0]),
        s_star: &s_star,
        s_current: None,
        joints: Some(JointState {
            q: &q,
            q_dot_from_c_v: &m,
        }),
    };
    let mut data = MpcData::new(&mpc).expect("data");
    let out = mpc.control(&mut data, &input, &Twist::zero());
    assert!(
        matches!(
            out.outcome,
            MpcOutcome::Fallback(MpcError::Infeasible { .. })
        ),
        "{:?}",
        out.outcome
    );
    assert_eq!(out.c_v, Twist::zero());
}

/// From a start with every feature outside the narrowed window (the target
/// off to the side, beyond the +-0.12 window), the closed loop on the exact
/// model with the default soft rows brings the features into the narrowed
/// window by itself (the excursion never grows, and is 0 within 2 s) and
/// then converges to the desired pose inside it.
#[test]
fn closed_loop_from_outside_the_window_comes_in_and_converges() {
    let (mpc, cam, window) = paper_b(MpcConfig::default());
    let o = square();
    let desired = pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0]);
    let (s_star, _) = project(&desired, &o);
    let mut data = MpcData::new(&mpc).expect("data");
    let mut c_m_o = pose([0.25, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let (s, _) = project(&c_m_o, &o);
    let mut last = excursion_px(&cam, &window, mpc.margin_px(), &s);
    assert!(last > 50.0, "{last}");
    let mut inside_at = None;
    for k in 0..600 {
        let (s, _) = project(&c_m_o, &o);
        let now = excursion_px(&cam, &window, mpc.margin_px(), &s);
        // never grows (0.1 px: the step acceptance's tolerance)
        assert!(now <= last + 0.1, "frame {k}: {last} -> {now}");
        last = now;
        if now == 0.0 && inside_at.is_none() {
            inside_at = Some(k);
        }
        if inside_at.is_some() {
            assert!(
                s.iter().all(|p| window.contains(&cam, p)),
                "frame {k}: {s:?}"
            );
        }
        let input = MpcInput {
            c_m_o,
            s_star: &s_star,
            s_current: Some(&s),
            joints: None,
        };
        let sol = mpc
            .solve(&mut data, &input)
            .expect("soft rows: always solved");
        c_m_o = sol.c_v.exp(0.04).inverse() * c_m_o;
        let (dt, dr) = c_m_o.distance(&desired);
        if dt < 1e-4 && dr < 1e-3 {
            break;
        }
    }
    let inside_at = inside_at.expect("the features come in");
    assert!(inside_at <= 50, "inside at frame {inside_at}");
    let (dt, dr) = c_m_o.distance(&desired);
    println!("inside at frame {inside_at}; final {dt} m, {dr} rad");
    assert!(dt < 1e-3 && dr < 1e-2, "{dt} {dr}");
}

/// With `Np = Nc = 1`, no effort weight and constraints far away, one SQP
/// iteration from rest minimises `|s + tau L_s(s, Z) u - s*|^2`: the
/// Gauss-Newton step `u = -(1/tau) L_s^+ (s - s*)`, the law (14) with
/// `lambda = 1/tau` and `Lhat = L(s, Z)` (ViSP's CURRENT). Agreement to
/// 1e-6 relative: the interior point's tolerance is 1e-8 on the
/// optimality conditions of a problem whose Hessian has singular values
/// from ~1e-4 to ~1 (relative accuracy ~ tol / sigma_min). The poses are
/// near the desired one, where the full Gauss-Newton step (`lambda = 1/tau`
/// reaches `s*` in one frame to first order) decreases the nonlinear cost
/// and the step acceptance takes it whole.
#[test]
fn one_step_unconstrained_is_the_gauss_newton_step_of_the_law() {
    let tau = 0.04;
    let cam = CameraIntrinsics::default();
    let window = ImageWindow::new(-1e5, -1e5, 1e5, 1e5).expect("window");
    let config = MpcConfig {
        np: 1,
        nc: 1,
        terminal_weight: 1.0,
        effort_v: 0.0,
        effort_w: 0.0,
        v_max: 1e3,
        w_max: 1e3,
        margin_px: 0.0,
        sqp_iterations: 1,
        ..Default::default()
    };
    let o = square();
    let mpc = Mpc::new(config, o.clone(), cam, window, tau, JointLimits::default()).expect("model");
    let desired = pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0]);
    let task = Task::from_pose(&desired, &o).expect("task");
    let law = IbvsConfig {
        gain: Gain::Constant(1.0 / tau),
        interaction: InteractionChoice::Current,
        v_max: 0.0,
        w_max: 0.0,
        ..Default::default()
    };
    let ibvs = Ibvs::new(law, vec![task.clone()], StopRule::default()).expect("law");
    for x in [
        [0.002, -0.001, 0.51, 0.005, -0.01, 0.02],
        [-0.001, 0.003, 0.495, -0.01, 0.004, -0.03],
        [0.0, 0.0, 0.52, 0.0, 0.0, 0.01],
    ] {
        let c_m_o = pose(x);
        let (s, z) = project(&c_m_o, &o);
        let mut idata = IbvsData::new(&ibvs);
        let features = FeatureState::from_points(&s, &z, &[true; 4]).expect("sizes");
        let law_v = ibvs
            .control(&mut idata, features.view(), 0.0, Mount::EyeInHand)
            .expect("law")
            .twist
            .to_vector6();
        let mut data = MpcData::new(&mpc).expect("data");
        let input = MpcInput {
            c_m_o,
            s_star: &task.s_star,
            s_current: None,
            joints: None,
        };
        let mpc_v = mpc
            .solve(&mut data, &input)
            .expect("solves")
            .c_v
            .to_vector6();
        let rel = (mpc_v - law_v).norm() / law_v.norm();
        assert!(rel < 1e-6, "{x:?}: {rel}\n{mpc_v}\n{law_v}");
    }
}

/// The joint rows: a joint 0.01 rad below its upper limit whose velocity the
/// unconstrained plan would drive upwards stays within the limit over the
/// horizon (to the QP's tolerance), and its velocity within its bound.
#[test]
fn joint_limits_hold_over_the_horizon() {
    let cam = CameraIntrinsics::default();
    let window = ImageWindow::centered_normalized(&cam, 0.3, 0.3).expect("window");
    let limits = JointLimits {
        q_min: vec![-1.0, -1.0],
        q_max: vec![0.01, 1.0],
        q_dot_max: vec![0.2, 0.2],
    };
    let tau = 0.04;
    let config = MpcConfig::default();
    let mpc = Mpc::new(config, square(), cam, window, tau, limits).expect("model");
    let o = square();
    let (s_star, _) = project(&pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0]), &o);
    let c_m_o = pose([0.0, 0.0, 0.8, 0.0, 0.0, 0.0]);
    // joint 0 moves with the camera's forward velocity, joint 1 with its yaw
    let mut m = DMatrix::zeros(2, 6);
    m[(0, 2)] = 1.0;
    m[(1, 5)] = 1.0;
    let q = [0.0, 0.0];
    let mut data = MpcData::new(&mpc).expect("data");
    let joints = Some(JointState {
        q: &q,
        q_dot_from_c_v: &m,
    });
    let input = MpcInput {
        c_m_o,
        s_star: &s_star,
        s_current: None,
        joints,
    };
    let sol = mpc.solve(&mut data, &input).expect("solves");
    // without the joint the camera would approach at up to v_max = 0.5 m/s
    let mut q0 = q[0];
    for k in 0..config.np {
        let j = k.min(config.nc - 1);
        let u = data.planned_twist(j).expect("in horizon");
        let qd = u.v.z;
        assert!(qd.abs() <= 0.2 + 1e-7, "step {k}: {qd}");
        q0 += tau * qd;
        assert!(q0 <= 0.01 + 1e-7, "step {k}: q0 = {q0}");
    }
    assert!(sol.c_v.v.z > 0.0 && sol.c_v.v.z <= 0.2 + 1e-7);
    // and without the joint state the model with joints refuses to solve
    let bad = MpcInput {
        joints: None,
        ..input
    };
    assert!(matches!(
        mpc.solve(&mut data, &bad),
        Err(MpcError::DimensionMismatch { .. })
    ));
}

#[test]
fn bad_inputs_are_named_errors() {
    let (mpc, _, _) = paper_b(MpcConfig::default());
    let mut data = MpcData::new(&mpc).expect("data");
    let s3 = [ImagePoint::default(); 3];
    let input = MpcInput {
        c_m_o: pose(PAPER_X0),
        s_star: &s3,
        s_current: None,
        joints: None,
    };
    assert!(matches!(
        mpc.solve(&mut data, &input),
        Err(MpcError::DimensionMismatch {
            what: "desired features",
            expected: 4,
            got: 3
        })
    ));
    let mut s4 = [ImagePoint::default(); 4];
    s4[2].y = f64::NAN;
    let input = MpcInput {
        s_star: &s4,
        ..input
    };
    assert!(matches!(
        mpc.solve(&mut data, &input),
        Err(MpcError::NonFinite {
            what: "desired features",
            index: 2,
            ..
        })
    ));
    // a target behind the camera
    let s4 = [ImagePoint::default(); 4];
    let input = MpcInput {
        c_m_o: pose([0.0, 0.0, -1.0, 0.0, 0.0, 0.0]),
        s_star: &s4,
        s_current: None,
        joints: None,
    };
    assert!(matches!(
        mpc.solve(&mut data, &input),
        Err(MpcError::PointBehindCamera { step: 0, .. })
    ));
    // a bad margin fraction is named
    let cam = CameraIntrinsics::default();
    let window = ImageWindow::centered_normalized(&cam, 0.12, 0.12).expect("window");
    let e = Mpc::new(
        MpcConfig {
            margin_fraction: 1.5,
            ..Default::default()
        },
        square(),
        cam,
        window,
        0.04,
        JointLimits::default(),
    )
    .unwrap_err();
    assert!(matches!(
        e,
        MpcError::InvalidParameter {
            what: "margin_fraction",
            ..
        }
    ));
}

/// The margin scales with the window: `min(margin_px, margin_fraction *
/// half-size)`, the half-size the window's smaller one in pixels.
#[test]
fn margin_is_capped_by_the_window() {
    let cam = CameraIntrinsics::default();
    for (half, margin_px, fraction, expected) in [
        // the paper's B: 96 px half-size, 10 % of it below 10 px
        (0.12, 10.0, 0.1, 9.6),
        // 8 px of half-size (once "a margin that leaves no window")
        (0.01, 10.0, 0.1, 0.8),
        // a wide window: the configured margin
        (0.3, 10.0, 0.1, 10.0),
        // no cap
        (0.12, 10.0, 0.0, 0.0),
        (0.12, 0.0, 0.5, 0.0),
    ] {
        let window = ImageWindow::centered_normalized(&cam, half, half).expect("window");
        let config = MpcConfig {
            margin_px,
            margin_fraction: fraction,
            ..Default::default()
        };
        let mpc =
            Mpc::new(config, square(), cam, window, 0.04, JointLimits::default()).expect("model");
        // 1e-12 px: one product and one min of numbers of order 100
        assert!(
            (mpc.margin_px() - expected).abs() < 1e-12,
            "{half} {margin_px} {fraction}: {}",
            mpc.margin_px()
        );
    }
}
