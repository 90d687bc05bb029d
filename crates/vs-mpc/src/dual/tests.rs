use super::*;
use proptest::prelude::*;

/// The KKT residuals of the last optimal solve: stationarity
/// `|H x + f + A^T z|_inf`, primal `max (A x - b)`, dual `-min z`,
/// complementarity `max |z_i (b - A x)_i|`.
fn kkt(s: &DualActiveSet, h: &DMatrix<f64>, f: &[f64], a: &DMatrix<f64>, b: &[f64]) -> [f64; 4] {
    let x = nalgebra::DVector::from_column_slice(s.x());
    let z = nalgebra::DVector::from_column_slice(s.multipliers());
    let stat = (h * &x + nalgebra::DVector::from_column_slice(f) + a.transpose() * &z).amax();
    let slack = nalgebra::DVector::from_column_slice(b) - a * &x;
    let primal = slack.iter().fold(0.0f64, |m, &v| m.max(-v));
    let dual = z.iter().fold(0.0f64, |m, &v| m.max(-v));
    let comp = slack
        .iter()
        .zip(z.iter())
        .fold(0.0f64, |m, (s, z)| m.max((s * z).abs()));
    [stat, primal, dual, comp]
}

/// The certificate proves infeasibility: `y >= 0`, `A^T y = 0` (relative
/// to `|A|_inf`), `b^T y < 0`.
fn check_certificate(s: &DualActiveSet, a: &DMatrix<f64>, b: &[f64]) {
    let y = nalgebra::DVector::from_column_slice(s.certificate());
    assert!(y.iter().all(|&v| v >= 0.0), "{y}");
    let aty = (a.transpose() * &y).amax();
    // rounding of the active normals' combination: a few eps of |A| |y|
    assert!(aty <= 1e-10 * (1.0 + a.amax()) * y.sum(), "A^T y = {aty}");
    let bty = nalgebra::DVector::from_column_slice(b).dot(&y);
    assert!(bty < 0.0, "b^T y = {bty}");
}

fn solve(h: &DMatrix<f64>, f: &[f64], a: &DMatrix<f64>, b: &[f64]) -> (DualActiveSet, DualVerdict) {
    let mut s = DualActiveSet::new(h.nrows(), a.nrows(), DualSettings::default()).expect("sizes");
    let v = s.solve(h, f, a, b, false).expect("solves");
    (s, v)
}

/// min (x0 - 1)^2 + (x1 - 2)^2 s.t. x0 + x1 <= 1: x = (0, 1), z = 2.
#[test]
fn small_qp_and_its_multiplier() {
    let h = DMatrix::identity(2, 2) * 2.0;
    let f = [-2.0, -4.0];
    let a = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
    let (s, v) = solve(&h, &f, &a, &[1.0]);
    assert_eq!(v, DualVerdict::Optimal);
    // one add: exact to rounding
    assert!(
        s.x()[0].abs() < 1e-15 && (s.x()[1] - 1.0).abs() < 1e-15,
        "{:?}",
        s.x()
    );
    assert!((s.multipliers()[0] - 2.0).abs() < 1e-14);
    assert_eq!(s.active_set(), &[0]);
}

/// Bounds among general rows, a zero row, and `H` with a diagonal trailing
/// block: the rows' structure is found (bounds, each column's span of
/// general rows), and the solution meets the KKT conditions and is the
/// same with the rows in another order (the QP is strictly convex: its
/// solution is unique; rounding of a few eps apart).
#[test]
fn bounds_zero_rows_and_a_diagonal_block() {
    // x0, x1 coupled; x2, x3 on the diagonal only
    let h = DMatrix::from_row_slice(
        4,
        4,
        &[
            4.0, 1.0, 0.0, 0.0, //
            1.0, 3.0, 0.0, 0.0, //
            0.0, 0.0, 2.0, 0.0, //
            0.0, 0.0, 0.0, 5.0,
        ],
    );
    let f = [-8.0, -6.0, 4.0, 10.0];
    // general, bound -2 x3 <= 1 (x3 >= -0.5), zero row, bound x0 <= 0.5,
    // general, bound -x2 <= 0
    let rows = [
        ([1.0, 1.0, 0.0, 0.0], 1.5),
        ([0.0, 0.0, 0.0, -2.0], 1.0),
        ([0.0, 0.0, 0.0, 0.0], 1.0),
        ([1.0, 0.0, 0.0, 0.0], 0.5),
        ([0.0, 1.0, 1.0, 0.0], 1.0),
        ([0.0, 0.0, -1.0, 0.0], 0.0),
    ];
    let build = |order: &[usize]| {
        let mut a = DMatrix::zeros(order.len(), 4);
        let mut b = vec![0.0; order.len()];
        for (r, &i) in order.iter().enumerate() {
            for c in 0..4 {
                a[(r, c)] = rows[i].0[c];
            }
            b[r] = rows[i].1;
        }
        (a, b)
    };
    let (a, b) = build(&[0, 1, 2, 3, 4, 5]);
    let (s, v) = solve(&h, &f, &a, &b);
    assert_eq!(v, DualVerdict::Optimal);
    assert_eq!(
        s.bound,
        [NOT_A_BOUND, 3, NOT_A_BOUND, 0, NOT_A_BOUND, 2],
        "bounds"
    );
    // the general rows 0 and 4 (the zero row has no non-zero)
    assert_eq!(s.span, [(0, 1), (0, 5), (4, 5), (0, 0)], "spans");
    let [stat, primal, dual, comp] = kkt(&s, &h, &f, &a, &b);
    // a few roundings of entries of order 10
    assert!(
        stat < 1e-13 && primal < 1e-13 && dual <= 0.0 && comp < 1e-13,
        "{stat} {primal} {dual} {comp}"
    );
    // x3 at its bound -0.5 and x2 at 0 (their costs pull them below), x0
    // at 0.5
    assert!((s.x()[3] + 0.5).abs() < 1e-15 && s.x()[2].abs() < 1e-15);
    assert!((s.x()[0] - 0.5).abs() < 1e-15, "{:?}", s.x());
    let (a2, b2) = build(&[5, 3, 4, 2, 1, 0]);
    let (s2, v2) = solve(&h, &f, &a2, &b2);
    assert_eq!(v2, DualVerdict::Optimal);
    for (x, y) in s.x().iter().zip(s2.x()) {
        assert!((x - y).abs() < 1e-14, "{:?} {:?}", s.x(), s2.x());
    }
}

/// The same row three times, and a row implied by two others: one copy
/// enters the active set (the others are dependent and satisfied), the
/// solution is that of the row alone.
#[test]
fn redundant_rows() {
    let h = DMatrix::identity(2, 2) * 2.0;
    let f = [-2.0, -4.0];
    // x0 + x1 <= 1 thrice; x0 <= 0.5 and x1 <= 2 imply x0 + x1 <= 2.5
    let a = DMatrix::from_row_slice(
        6,
        2,
        &[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0],
    );
    let b = [1.0, 1.0, 1.0, 0.5, 2.0, 2.5];
    let (s, v) = solve(&h, &f, &a, &b);
    assert_eq!(v, DualVerdict::Optimal);
    assert!(
        s.x()[0].abs() < 1e-14 && (s.x()[1] - 1.0).abs() < 1e-14,
        "{:?}",
        s.x()
    );
    assert_eq!(s.active_set().len(), 1);
    let r = kkt(&s, &h, &f, &a, &b);
    assert!(r.iter().all(|&v| v < 1e-13), "{r:?}");
}

/// Parallel rows with different offsets (`x0 <= 1`, `2 x0 <= 1`), and an
/// equality written as two opposite rows (`x1 <= 0.3`, `-x1 <= -0.3`).
#[test]
fn parallel_rows() {
    let h = DMatrix::identity(2, 2);
    let f = [-3.0, -3.0];
    let a = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 2.0, 0.0, 0.0, 1.0, 0.0, -1.0]);
    let b = [1.0, 1.0, 0.3, -0.3];
    let (s, v) = solve(&h, &f, &a, &b);
    assert_eq!(v, DualVerdict::Optimal);
    assert!(
        (s.x()[0] - 0.5).abs() < 1e-14 && (s.x()[1] - 0.3).abs() < 1e-14,
        "{:?}",
        s.x()
    );
    let r = kkt(&s, &h, &f, &a, &b);
    assert!(r.iter().all(|&v| v < 1e-13), "{r:?}");
    // the tighter parallel row holds x0, the looser one is free
    assert!((s.multipliers()[1] - 1.25).abs() < 1e-13 && s.multipliers()[0] == 0.0);
}

/// `x0 + x1 <= -1`, `-x0 <= 0`, `-x1 <= 0`: empty; the dual ray is the sum
/// of the three rows (`A^T y = 0`, `b^T y = -1`). And two opposite parallel
/// rows that leave nothing between them.
#[test]
fn empty_feasible_set_gives_a_certificate() {
    let h = DMatrix::identity(2, 2);
    let a = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, -1.0, 0.0, 0.0, -1.0]);
    let b = [-1.0, 0.0, 0.0];
    let (s, v) = solve(&h, &[0.0, 0.0], &a, &b);
    assert_eq!(v, DualVerdict::Infeasible);
    check_certificate(&s, &a, &b);
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, -1.0, -1.0]);
    let b = [-10.0, -10.0];
    let (s, v) = solve(&h, &[0.0, 0.0], &a, &b);
    assert_eq!(v, DualVerdict::Infeasible);
    check_certificate(&s, &a, &b);
}

/// Rows active at the start: the unconstrained minimiser on the border of
/// two rows (`x = 0`, rows `x0 <= 0`, `x0 + x1 <= 0`: optimal at once, zero
/// multipliers); and a warm start from the optimal active set, which then
/// needs no iteration beyond re-adding it.
#[test]
fn rows_active_at_the_start_and_the_warm_start() {
    let h = DMatrix::identity(2, 2);
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 1.0, 1.0]);
    let (s, v) = solve(&h, &[0.0, 0.0], &a, &[0.0, 0.0]);
    assert_eq!(v, DualVerdict::Optimal);
    assert_eq!((s.x(), s.iterations()), (&[0.0, 0.0][..], 0));
    // a QP with four active rows out of 40
    let (h, f, a, b) = random_qp(6, 40, 7, 3.0);
    let mut s = DualActiveSet::new(6, 40, DualSettings::default()).expect("sizes");
    assert_eq!(
        s.solve(&h, &f, &a, &b, true).expect("solves"),
        DualVerdict::Optimal
    );
    let (cold, x) = (s.iterations(), s.x().to_vec());
    let q = s.active_set().len() as u32;
    assert!(q >= 2, "{q}");
    assert_eq!(
        s.solve(&h, &f, &a, &b, true).expect("solves"),
        DualVerdict::Optimal
    );
    assert_eq!(s.iterations(), q, "cold {cold}");
    for (u, v) in x.iter().zip(s.x()) {
        assert!((u - v).abs() < 1e-12, "{x:?} {:?}", s.x());
    }
    // a warm start whose rows are wrong for the new data: dropped, same optimum
    let b2: Vec<f64> = b.iter().map(|v| v + 5.0).collect();
    assert_eq!(
        s.solve(&h, &f, &a, &b2, true).expect("solves"),
        DualVerdict::Optimal
    );
    let (x_warm, warm_it) = (s.x().to_vec(), s.iterations());
    s.reset();
    assert_eq!(
        s.solve(&h, &f, &a, &b2, true).expect("solves"),
        DualVerdict::Optimal
    );
    for (u, v) in x_warm.iter().zip(s.x()) {
        assert!(
            (u - v).abs() < 1e-12,
            "warm {x_warm:?} ({warm_it} it) cold {:?}",
            s.x()
        );
    }
}

/// `H = Q diag(1, 1e-5, ..., 1e-10) Q^T` (condition 1e10) with a random
/// rotation `Q`, rows through the weak directions: the KKT conditions hold
/// to a stationarity relative to `|f|` and `|A^T z|` of 1e-9 (the weak
/// directions amplify the rounding of `J` by `sqrt(cond)`), and the solution
/// equals the one found with the problem in the eigenbasis.
#[test]
fn ill_conditioned_h() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let n = 5;
    let m = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0f64));
    let q = m.qr().q();
    let eig = [1.0, 1e-5, 1e-7, 1e-9, 1e-10];
    let d = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&eig));
    let h = &q * &d * q.transpose();
    let h = (&h + h.transpose()) * 0.5;
    let f_e = [-1.0, 1e-5, -2e-7, 1e-9, -3e-10];
    let a_e = DMatrix::from_row_slice(
        3,
        n,
        &[
            1.0, 0.0, 0.0, 1.0, 1.0, //
            0.0, 1.0, 1.0, 0.0, 0.0, //
            0.0, 0.0, 0.0, 1.0, -1.0,
        ],
    );
    let b = [0.5, 0.1, 0.2];
    // eigenbasis y = Q^T x
    let (s_e, v) = solve(&d, &f_e, &a_e, &b);
    assert_eq!(v, DualVerdict::Optimal);
    let f: Vec<f64> = (&q * nalgebra::DVector::from_column_slice(&f_e))
        .iter()
        .copied()
        .collect();
    let a = &a_e * q.transpose();
    let (s, v) = solve(&h, &f, &a, &b);
    assert_eq!(v, DualVerdict::Optimal);
    let [stat, primal, dual, comp] = kkt(&s, &h, &f, &a, &b);
    assert!(
        stat < 1e-9 && primal < 1e-12 && dual <= 0.0 && comp < 1e-9,
        "{stat} {primal} {dual} {comp}"
    );
    let x_e = q.transpose() * nalgebra::DVector::from_column_slice(s.x());
    for (u, v) in x_e.iter().zip(s_e.x()) {
        // entries up to 1 / 1e-10 scaled by f: relative 1e-6
        assert!(
            (u - v).abs() <= 1e-6 * (1.0 + v.abs()),
            "{x_e} vs {:?}",
            s_e.x()
        );
    }
}

#[test]
fn bad_input_is_a_named_error() {
    let mut s = DualActiveSet::new(2, 1, DualSettings::default()).expect("sizes");
    let a = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
    let h = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
    assert!(matches!(
        s.solve(&h, &[0.0, 0.0], &a, &[1.0], false),
        Err(MpcError::NotPositiveDefinite { index: 1, .. })
    ));
    let h = DMatrix::identity(2, 2);
    assert!(matches!(
        s.solve(&h, &[0.0], &a, &[1.0], false),
        Err(MpcError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        s.solve(&h, &[0.0, f64::NAN], &a, &[1.0], false),
        Err(MpcError::NonFinite { .. })
    ));
    // a non-finite entry of A or H, named with its place in the
    // column-major slice
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let a = DMatrix::from_row_slice(1, 2, &[1.0, bad]);
        assert!(matches!(
            s.solve(&h, &[0.0, 0.0], &a, &[1.0], false),
            Err(MpcError::NonFinite {
                what: "QP rows A",
                index: 1,
                ..
            })
        ));
        let mut h_bad = DMatrix::identity(2, 2);
        h_bad[(1, 0)] = bad;
        let a = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        assert!(matches!(
            s.solve(&h_bad, &[0.0, 0.0], &a, &[1.0], false),
            Err(MpcError::NonFinite {
                what: "QP matrix H",
                index: 1,
                ..
            })
        ));
    }
    assert!(DualActiveSet::new(0, 1, DualSettings::default()).is_err());
}

#[test]
fn the_iteration_cap_is_a_verdict() {
    let (h, f, a, b) = random_qp(6, 40, 11, 3.0);
    let settings = DualSettings {
        max_iterations: 1,
        ..Default::default()
    };
    let mut s = DualActiveSet::new(6, 40, settings).expect("sizes");
    assert_eq!(
        s.solve(&h, &f, &a, &b, false).expect("runs"),
        DualVerdict::IterationLimit
    );
}

/// A random QP: `H = M M^T + 0.1 I`, `f` of size `pull`, rows through a
/// ball around 0 (feasible at 0 when every `b_i > 0`).
fn random_qp(
    n: usize,
    m: usize,
    seed: u64,
    pull: f64,
) -> (DMatrix<f64>, Vec<f64>, DMatrix<f64>, Vec<f64>) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mm = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0f64));
    let h = &mm * mm.transpose() + DMatrix::identity(n, n) * 0.1;
    let f = (0..n)
        .map(|_| pull * rng.random_range(-1.0..1.0f64))
        .collect();
    let a = DMatrix::from_fn(m, n, |_, _| rng.random_range(-1.0..1.0f64));
    let b = (0..m).map(|_| rng.random_range(0.0..1.0f64)).collect();
    (h, f, a, b)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Random QPs (2 to 20 variables, up to 60 rows, offsets that may make
    /// the set empty, vertices with multipliers up to 1e6): an optimum meets
    /// the KKT conditions (stationarity relative to `|f|` and the largest
    /// multiplier, 1e-10: a handful of Givens rotations and
    /// substitutions on data of order 1; complementarity relative to the
    /// largest multiplier); an infeasible verdict carries a
    /// valid certificate; a warm start gives the same optimum.
    #[test]
    fn random_qps_meet_kkt_or_are_proven_infeasible(n in 2usize..20, m in 0usize..60, seed in any::<u64>(), shift in -1.0..0.5f64) {
        let (h, f, a, b) = random_qp(n, m, seed, 3.0);
        let b: Vec<f64> = b.iter().map(|v| v + shift).collect();
        let mut s = DualActiveSet::new(n, m, DualSettings::default()).expect("sizes");
        match s.solve(&h, &f, &a, &b, true).expect("solves") {
            DualVerdict::Optimal => {
                // entries of A below 1: |A^T z|_inf <= n z_max
                let z_max = s.multipliers().iter().fold(0.0f64, |m, &v| m.max(v));
                let scale = 1.0 + f.iter().fold(0.0f64, |m, v| m.max(v.abs())) + z_max;
                let [stat, primal, dual, comp] = kkt(&s, &h, &f, &a, &b);
                // complementarity: a rounding-level slack times the multiplier
                prop_assert!(stat < 1e-10 * scale && primal < 1e-11 && dual <= 0.0 && comp < 1e-11 * (1.0 + z_max),
                    "{stat} {primal} {dual} {comp}");
                let x = s.x().to_vec();
                prop_assert_eq!(s.solve(&h, &f, &a, &b, true).expect("solves"), DualVerdict::Optimal);
                for (u, v) in x.iter().zip(s.x()) {
                    prop_assert!((u - v).abs() < 1e-10 * (1.0 + u.abs()));
                }
            }
            DualVerdict::Infeasible => check_certificate(&s, &a, &b),
            DualVerdict::IterationLimit => prop_assert!(false, "iteration limit"),
        }
    }
}
