//! The dual active-set solver against clarabel on the MPC's own QPs: random
//! problems of the MPC's shapes (`Np` 1..20, `Nc` 1..3, hard or soft
//! visibility rows, with and without a 6-joint arm, windows and starts that
//! make some of them infeasible), each QP built by the crate's assembly at a
//! random linearisation point and solved by both.

use crate::config::{JointLimits, MpcConfig, QpSolver};
use crate::data::{JointState, MpcData, MpcInput};
use crate::dual::{DualActiveSet, DualSettings, DualVerdict};
use crate::mpc::Mpc;
use crate::qp::{QpOutcome, QpWorkspace};
use nalgebra::{DMatrix, DVector, Point3};
use proptest::prelude::*;
use vs_geom::{CameraIntrinsics, ImagePoint, ImageWindow, Pose, project_points};

/// One random QP of the MPC: `(P, q, A, b)`.
struct Qp {
    p: DMatrix<f64>,
    q: Vec<f64>,
    a: DMatrix<f64>,
    b: Vec<f64>,
    structure: DMatrix<bool>,
}

/// The parameters of one draw.
#[derive(Clone, Debug)]
struct Draw {
    x: [f64; 6],
    d: [f64; 6],
    u: Vec<f64>,
    np: usize,
    nc: usize,
    arm: bool,
    soft: bool,
    half: f64,
    q_scale: f64,
    effort: f64,
    m: Vec<f64>,
}

fn draw() -> impl Strategy<Value = Draw> {
    (
        prop::array::uniform6(-1.0..1.0f64),
        prop::array::uniform6(-1.0..1.0f64),
        prop::collection::vec(-1.0..1.0f64, 18),
        1usize..=20,
        1usize..4,
        any::<bool>(),
        any::<bool>(),
        0.08..0.25f64,
        0.0..1.5f64,
        prop::sample::select(vec![1e-6, 1e-3]),
        prop::collection::vec(-1.0..1.0f64, 36),
    )
        .prop_map(
            |(x, d, u, np, nc, arm, soft, half, q_scale, effort, m)| Draw {
                x,
                d,
                u,
                np,
                nc: nc.min(np),
                arm,
                soft,
                half,
                q_scale,
                effort,
                m,
            },
        )
}

/// The QP of the first SQP iteration at the linearisation point `u` (a
/// third of the velocity bounds at most), or `None` when a model point
/// reaches the camera plane over the horizon.
fn build(dr: &Draw) -> Option<Qp> {
    let o = vec![
        Point3::new(-0.05, -0.05, 0.0),
        Point3::new(0.05, -0.05, 0.0),
        Point3::new(0.05, 0.05, 0.0),
        Point3::new(-0.05, 0.05, 0.0),
    ];
    let cam = CameraIntrinsics::default();
    let window = ImageWindow::centered_normalized(&cam, dr.half, dr.half).ok()?;
    let limits = if dr.arm {
        JointLimits {
            q_min: vec![-0.5; 6],
            q_max: vec![0.5; 6],
            q_dot_max: vec![0.8; 6],
        }
    } else {
        JointLimits::default()
    };
    let config = MpcConfig {
        np: dr.np,
        nc: dr.nc,
        slack_weight: dr.soft.then_some(1e3),
        effort_v: dr.effort,
        effort_w: dr.effort,
        solver: QpSolver::DualActiveSet,
        ..Default::default()
    };
    let mpc = Mpc::new(config, o.clone(), cam, window, 0.04, limits).ok()?;
    let mut data = MpcData::new(&mpc).ok()?;
    let x = dr.x;
    let c_m_o = Pose::from_vector6(&[
        0.15 * x[0],
        0.15 * x[1],
        0.9 + 0.3 * x[2],
        0.3 * x[3],
        0.3 * x[4],
        0.5 * x[5],
    ])
    .ok()?;
    let d = dr.d;
    let desired = Pose::from_vector6(&[
        0.05 * d[0],
        0.05 * d[1],
        0.5 + 0.1 * d[2],
        0.2 * d[3],
        0.2 * d[4],
        0.5 * d[5],
    ])
    .ok()?;
    let (mut s_star, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
    project_points(&desired, &o, &mut s_star, &mut z).ok()?;
    let m = DMatrix::from_column_slice(6, 6, &dr.m);
    let q: Vec<f64> = (0..6).map(|l| dr.q_scale * 0.5 * dr.x[l]).collect();
    let joints = dr.arm.then_some(JointState {
        q: &q,
        q_dot_from_c_v: &m,
    });
    let input = MpcInput {
        c_m_o,
        s_star: &s_star,
        s_current: None,
        joints,
    };
    mpc.check_input(&mut data, &input).ok()?;
    mpc.feature_bounds(&mut data, &s_star);
    let nx = 6 * dr.nc;
    for c in 0..nx {
        data.u[c] = dr.u[c] * if c % 6 < 3 { 0.5 } else { 1.0 } / 3.0;
    }
    data.horizon
        .predict(&c_m_o, &mpc.o_points, &data.u, mpc.tau, true)
        .ok()?;
    mpc.offset_and_reference(&mut data, &input);
    mpc.fill_linear_rows(&mut data);
    mpc.fill_linearisation(&mut data);
    let qp = match data.qp_soft.as_mut() {
        Some(soft) => {
            mpc.fill_soft(&data.qp, soft, 1e3);
            soft
        }
        None => &data.qp,
    };
    Some(Qp {
        p: qp.p.clone(),
        q: qp.q.clone(),
        a: qp.a.clone(),
        b: qp.b.clone(),
        structure: mpc.structure(dr.soft),
    })
}

fn objective(qp: &Qp, x: &[f64]) -> f64 {
    let x = DVector::from_column_slice(x);
    0.5 * x.dot(&(&qp.p * &x)) + DVector::from_column_slice(&qp.q).dot(&x)
}

/// The number of random QPs: 1000 by default (about 7 s in release on the
/// shared 2-core machine at load 9, nine tenths of it in clarabel), more
/// with `VS_MPC_AGREEMENT_CASES`.
fn cases() -> u32 {
    std::env::var("VS_MPC_AGREEMENT_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000)
}

/// The dual active set's KKT residuals: stationarity relative to the data
/// (`1 + |q|_inf + |A^T z|_inf`), primal feasibility, complementarity.
fn kkt(qp: &Qp, dual: &DualActiveSet) -> [f64; 3] {
    let x = DVector::from_column_slice(dual.x());
    let z = DVector::from_column_slice(dual.multipliers());
    let atz = qp.a.transpose() * &z;
    let q = DVector::from_column_slice(&qp.q);
    let scale = 1.0 + q.amax() + atz.amax();
    let stat = (&qp.p * &x + q + atz).amax() / scale;
    let slack = DVector::from_column_slice(&qp.b) - &qp.a * &x;
    let primal = slack.iter().fold(0.0f64, |m, &v| m.max(-v));
    let comp = slack
        .iter()
        .zip(z.iter())
        .fold(0.0f64, |m, (s, z)| m.max((s * z).abs()))
        / scale;
    [stat, primal, comp]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    /// Both solvers give the same verdict, and on the feasible QPs the same
    /// solution:
    ///
    /// - the dual active set's KKT residuals are at rounding level (below
    ///   1e-9 relative; largest seen 1.3e-11 stationarity, 4.9e-14
    ///   feasibility), so its `x_d` is the optimum to rounding;
    /// - clarabel's `x_c` is then held to its own accuracy in the cost's
    ///   metric: for the optimum `x*` with multipliers `z*`,
    ///   `1/2 |x_c - x*|_P^2 = f(x_c) - f(x*) + z*^T (A x_c - b)` exactly
    ///   (the expansion of the quadratic at `x*`, `grad f(x*) = -A^T z*`),
    ///   the suboptimality plus the weighted infeasibility that clarabel's
    ///   stopping rule bounds at 1e-8 relative: the test asserts
    ///   `1/2 |x_c - x_d|_P^2 <= 1e-8 (1 + |f(x_d)|)` (largest seen 3.9e-10).
    ///   The twists themselves can differ by up to about 3e-3 along the
    ///   weak direction of `P` (eigenvalue 2e-6 with the effort weights
    ///   1e-6), which the cost hardly sees and clarabel's tolerance leaves
    ///   free; the objectives differ by up to about 1e-5 relative, clarabel's
    ///   rows being met to 1e-8 only, with multipliers up to `rho = 1e3`.
    /// - On the infeasible QPs the dual ray is a certificate: `y >= 0`,
    ///   `A^T y = 0` (1e-9 relative to `|A| |y|`), `b^T y < 0`.
    /// - Where clarabel reaches no verdict (its iteration limit, 200, on a
    ///   QP at the edge of infeasibility: about 1 in 2000 draws), the dual
    ///   active set's own proof (KKT or certificate) is what is checked.
    #[test]
    fn dual_active_set_agrees_with_clarabel(dr in draw()) {
        let Some(qp) = build(&dr) else { return Ok(()) };
        let (n, m) = (qp.p.nrows(), qp.a.nrows());
        let mut dual = DualActiveSet::new(n, m, DualSettings::default()).expect("sizes");
        let verdict = dual.solve(&qp.p, &qp.q, &qp.a, &qp.b, false).expect("solves");
        let mut cl = QpWorkspace::new(n, &qp.structure, 200, Vec::new(), 0).expect("setup");
        cl.p.copy_from(&qp.p);
        cl.q.copy_from_slice(&qp.q);
        cl.a.copy_from(&qp.a);
        cl.b.copy_from_slice(&qp.b);
        let outcome = cl.solve(&vec![0.0; n]).expect("runs");
        // the dual active set's own proof first
        match verdict {
            DualVerdict::Optimal => {
                let [stat, primal, comp] = kkt(&qp, &dual);
                prop_assert!(stat < 1e-9 && primal < 1e-9 && comp < 1e-9, "{stat} {primal} {comp}");
                prop_assert!(dual.multipliers().iter().all(|&z| z >= 0.0));
            }
            DualVerdict::Infeasible => {
                let y = DVector::from_column_slice(dual.certificate());
                prop_assert!(y.iter().all(|&v| v >= 0.0));
                let aty = (qp.a.transpose() * &y).amax();
                prop_assert!(aty <= 1e-9 * qp.a.amax() * y.sum(), "A^T y = {aty}");
                prop_assert!(DVector::from_column_slice(&qp.b).dot(&y) < 0.0);
            }
            DualVerdict::IterationLimit => prop_assert!(false, "iteration limit"),
        }
        match (verdict, outcome) {
            (DualVerdict::Optimal, QpOutcome::Solved) => {
                let fd = objective(&qp, dual.x());
                let dx = DVector::from_column_slice(dual.x()) - DVector::from_column_slice(&cl.x);
                let dist = 0.5 * dx.dot(&(&qp.p * &dx));
                prop_assert!(dist <= 1e-8 * (1.0 + fd.abs()), "1/2 |dx|_P^2 = {dist}, f = {fd}");
            }
            (DualVerdict::Infeasible, QpOutcome::Infeasible(_)) => {}
            // clarabel without a verdict (its iteration limit on a QP at
            // the edge of infeasibility): the dual's proof above stands
            (_, QpOutcome::Failed(_)) => {}
            (v, o) => prop_assert!(false, "dual {v:?}, clarabel {o:?}"),
        }
    }
}
