//! The `Desired` law with every feature used (below 16 features the stored
//! columns of `L*^+`, from 16 `P L*^T e` with `P = (L*^T L*)^+`; both
//! computed once), against `L*^+ e` computed by nalgebra
//! (implementations independent of vs-geom's faer SVD): Householder QR at full
//! rank for random targets, the SVD at rank 4 (two points), and for damped
//! least squares `(L*^T L* + mu^2 I)^-1 L*^T e` by Cholesky.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use nalgebra::{DMatrix, DVector, Point3, Vector6};
use proptest::prelude::*;
use vs_control::{Gain, Ibvs, IbvsConfig, IbvsData, Inverse, LawSolve, Mount, StopRule, Task};
use vs_geom::{FeatureState, ImagePoint, Pose, stack_point_interaction};

/// Gain 1, no saturation: the twist is `-q`.
fn config(inverse: Inverse, min_points: usize) -> IbvsConfig {
    IbvsConfig {
        gain: Gain::Constant(1.0),
        inverse,
        v_max: 0.0,
        w_max: 0.0,
        min_points,
        ..Default::default()
    }
}

/// The law's `q` for the features `s` (all measured) of `task`.
fn law_q(cfg: IbvsConfig, task: &Task, s: &[ImagePoint]) -> Vector6<f64> {
    let n = s.len();
    let stop = StopRule {
        max_iterations: usize::MAX,
        ..Default::default()
    };
    let ibvs = Ibvs::new(cfg, vec![task.clone()], stop).expect("valid");
    let mut data = IbvsData::new(&ibvs);
    let features = FeatureState::from_points(s, &vec![1.0; n], &vec![true; n]).expect("sizes");
    let out = ibvs
        .control(&mut data, features.view(), 0.0, Mount::EyeInHand)
        .expect("valid");
    assert_eq!(out.solve, LawSolve::Precomputed);
    -out.twist.to_vector6()
}

/// `L*` stacked and `e = s - s*` stacked.
fn stacked(task: &Task, s: &[ImagePoint]) -> (DMatrix<f64>, DVector<f64>) {
    let n = s.len();
    let mut l = DMatrix::zeros(2 * n, 6);
    stack_point_interaction(&task.s_star, &task.z_star, &mut l).expect("sizes");
    let e = DVector::from_fn(2 * n, |r, _| {
        let (a, b) = (s[r / 2], task.s_star[r / 2]);
        if r % 2 == 0 { a.x - b.x } else { a.y - b.y }
    });
    (l, e)
}

fn task_of(pose: [f64; 6], o_points: &[Point3<f64>]) -> Task {
    Task::from_pose(&Pose::from_vector6(&pose).expect("finite"), o_points).expect("in front")
}

proptest! {
    /// Full rank: the law with every weight 1 (the stored columns of `L*^+`
    /// below 16 features, `P L*^T e` from 16: the sizes drawn cover both)
    /// equals `L*^+ e`. (nalgebra's `pseudo_inverse` of
    /// the SVD was tried as the reference first and left residuals 1e-6 off
    /// orthogonal on a cond-18 case where `P L*^T e` was orthogonal to 1e-15;
    /// QR is the reference.) Rounding: `L*^T e` carries an
    /// error of about `n eps |L*| |e|`, which `P` (norm `1/sigma_min^2`)
    /// amplifies to `n eps cond |e| / sigma_min`; the SVD product has the same
    /// order. 100 times that bound leaves margin.
    #[test]
    fn equals_the_least_squares_solution(
        pts in prop::collection::vec(prop::array::uniform3(-0.15..0.15f64), 3..40),
        pose in prop::array::uniform6(-0.2..0.2f64),
        noise in prop::collection::vec(prop::array::uniform2(-0.05..0.05f64), 40),
    ) {
        let o_points: Vec<Point3<f64>> = pts.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
        let task = task_of([pose[0], pose[1], 0.8 + pose[2], pose[3], pose[4], pose[5]], &o_points);
        let s: Vec<ImagePoint> = task.s_star.iter().zip(&noise)
            .map(|(p, d)| ImagePoint::new(p.x + d[0], p.y + d[1])).collect();
        let (l, e) = stacked(&task, &s);
        let svd = l.clone().svd(true, true);
        let (smax, smin) = (svd.singular_values.max(), svd.singular_values.min());
        // three random points can sit on a degenerate configuration: keep the
        // well-posed cases (the rank-deficient one has its own test)
        prop_assume!(smin > 1e-6 * smax);
        // the least-squares solution by Householder QR (L* has full column
        // rank here, so it is L*^+ e)
        let qr = l.clone().qr();
        let q_ref = qr.r().solve_upper_triangular(&(qr.q().transpose() * &e)).expect("full rank");
        let q = law_q(config(Inverse::default(), 3), &task, &s);
        let tol = 100.0 * s.len() as f64 * f64::EPSILON * (smax / smin) * e.norm() / smin;
        for k in 0..6 {
            prop_assert!((q[k] - q_ref[k]).abs() <= tol, "{k}: {} vs {} (tol {tol}, cond {})", q[k], q_ref[k], smax / smin);
        }
    }

    /// Damped least squares: `P = (L*^T L* + mu^2 I)^-1`, against the normal
    /// equations solved by nalgebra's Cholesky (the same bound with
    /// `sigma_min >= mu`).
    #[test]
    fn equals_damped_least_squares(
        pts in prop::collection::vec(prop::array::uniform3(-0.15..0.15f64), 3..40),
        pose in prop::array::uniform6(-0.2..0.2f64),
        noise in prop::collection::vec(prop::array::uniform2(-0.05..0.05f64), 40),
        mu in 0.01..1.0f64,
    ) {
        let o_points: Vec<Point3<f64>> = pts.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
        let task = task_of([pose[0], pose[1], 0.8 + pose[2], pose[3], pose[4], pose[5]], &o_points);
        let s: Vec<ImagePoint> = task.s_star.iter().zip(&noise)
            .map(|(p, d)| ImagePoint::new(p.x + d[0], p.y + d[1])).collect();
        let (l, e) = stacked(&task, &s);
        let a = l.transpose() * &l + DMatrix::identity(6, 6) * (mu * mu);
        let q_ref = a.cholesky().expect("SPD").solve(&(l.transpose() * &e));
        let q = law_q(config(Inverse::Dls { mu }, 3), &task, &s);
        let smax = l.norm();
        let tol = 100.0 * s.len() as f64 * f64::EPSILON * (smax / mu) * e.norm() / mu;
        for k in 0..6 {
            prop_assert!((q[k] - q_ref[k]).abs() <= tol, "{k}: {} vs {}", q[k], q_ref[k]);
        }
    }
}

/// Two points: `L*` has rank 4. The truncated `P` still gives the minimum-norm
/// `L*^+ e` (here 1e-12: unit-size values, cond of the kept part about 10).
#[test]
fn rank_deficient_equals_the_truncated_pseudo_inverse() {
    let o_points = [Point3::new(-0.05, 0.0, 0.0), Point3::new(0.05, 0.02, 0.0)];
    let task = task_of([0.01, 0.0, 0.6, 0.0, 0.0, 0.0], &o_points);
    let s = [ImagePoint::new(-0.07, 0.01), ImagePoint::new(0.1, 0.05)];
    let (l, e) = stacked(&task, &s);
    let svd = l.clone().svd(true, true);
    let smax = svd.singular_values.max();
    let q_ref = svd.pseudo_inverse(1e-9 * smax).expect("SVD with U and V") * &e;
    let q = law_q(config(Inverse::default(), 2), &task, &s);
    assert!((DVector::from_column_slice(q.as_slice()) - &q_ref).norm() < 1e-12);
    // and the twist explains the error where it can: L q = e (4 rows, rank 4)
    let lq = &l * DVector::from_column_slice(q.as_slice());
    assert!((lq - e).norm() < 1e-12);
}
