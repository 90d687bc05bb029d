//! The 6 x 6 symmetric positive definite solve of the normal equations, by a
//! block `L D L^T` with 3 x 3 blocks.
//!
//! With `M = [A B; B^T C]` (for a camera's normal equations: the translation
//! block `A`, the rotation block `C`),
//!
//! `M = [I 0; X^T I] [A 0; 0 S] [I X; 0 I]`, `X = A^-1 B`, `S = C - B^T X`
//!
//! (`S` is the Schur complement of `A`), so that `M x = b` is
//!
//! `x_2 = S^-1 (b_2 - B^T A^-1 b_1)`, `x_1 = A^-1 b_1 - X x_2`.
//!
//! `A^-1` and `S^-1` are their adjugates over their determinants: one
//! division per block, where the scalar `L D L^T` waits on six divisions one
//! after the other. The pivots `D_i` of the scalar `L D L^T` are the ratios of
//! the leading principal minors, `D_i = Delta_i+1 / Delta_i`, and the
//! adjugates hold those minors: `D = (a_00, c_22 / a_00, det A / c_22, s_00,
//! c'_22 / s_00, det S / c'_22)` with `c`, `c'` the cofactors of `A` and `S`.
//! The refusal test reads them; its divisions wait on nothing downstream.

use nalgebra::{Matrix6, Vector6};

/// Why [`ldlt_solve6`] refused a system.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IllConditioned {
    /// Index of the first pivot that is not positive, or else of the
    /// smallest pivot.
    pub index: usize,
    /// `min D_i / max D_i` (0 when the matrix is singular, indefinite or not
    /// finite; NaN never).
    pub pivot_ratio: f64,
}

/// Number of entries of a packed 6 x 6 triangle.
pub(crate) const PACKED: usize = 21;

/// Where the entry `(i, j)`, `i >= j`, of the lower triangle of a symmetric
/// 6 x 6 matrix sits when the triangle is stored column after column:
/// `a_00 .. a_50, a_11 .. a_51, ..., a_55`. The same array read row after row
/// is the upper triangle, `(j, i)`.
#[inline(always)]
pub(crate) const fn packed_index(i: usize, j: usize) -> usize {
    // column j starts after the 6 + 5 + ... + (7 - j) entries of columns < j
    j * (13 - j) / 2 + (i - j)
}

/// Solves `A x = b` for a symmetric positive definite 6 x 6 `A` by the block
/// `L D L^T` of the module docs (only the lower triangle of `A` is read).
/// Refuses, with the pivot ratio, when a pivot `D_i` of `L D L^T` is not
/// positive or `min D_i <= min_pivot_ratio * max D_i`.
///
/// ```
/// use nalgebra::{Matrix6, Vector6};
/// let a = Matrix6::from_fn(|i, j| if i == j { 4.0 } else { 0.5 });
/// let b = Vector6::from_fn(|i, _| i as f64);
/// let x = vs_geom::ldlt_solve6(&a, &b, 1e-8).unwrap();
/// assert!((a * x - b).norm() < 1e-14);
/// ```
pub fn ldlt_solve6(
    a: &Matrix6<f64>,
    b: &Vector6<f64>,
    min_pivot_ratio: f64,
) -> core::result::Result<Vector6<f64>, IllConditioned> {
    let mut c = [0.0; PACKED];
    for j in 0..6 {
        for i in j..6 {
            c[packed_index(i, j)] = a[(i, j)];
        }
    }
    solve_packed(&c, &b.data.0[0], min_pivot_ratio)
}

/// A symmetric 3 x 3 matrix by its lower triangle:
/// `(0,0), (1,0), (2,0), (1,1), (2,1), (2,2)`.
type Sym3 = [f64; 6];

/// The adjugate (the matrix of cofactors, symmetric) and the determinant.
#[inline(always)]
fn adjugate(s: &Sym3) -> (Sym3, f64) {
    let [a00, a10, a20, a11, a21, a22] = *s;
    let c = [
        a11 * a22 - a21 * a21,
        a20 * a21 - a10 * a22,
        a10 * a21 - a20 * a11,
        a00 * a22 - a20 * a20,
        a10 * a20 - a00 * a21,
        a00 * a11 - a10 * a10,
    ];
    (c, a00 * c[0] + a10 * c[1] + a20 * c[2])
}

/// `s v` for a symmetric `s`.
#[inline(always)]
fn sym_mul(s: &Sym3, v: [f64; 3]) -> [f64; 3] {
    [
        s[0] * v[0] + s[1] * v[1] + s[2] * v[2],
        s[1] * v[0] + s[3] * v[1] + s[4] * v[2],
        s[2] * v[0] + s[4] * v[1] + s[5] * v[2],
    ]
}

/// `v k`.
#[inline(always)]
fn scaled(v: [f64; 3], k: f64) -> [f64; 3] {
    [v[0] * k, v[1] * k, v[2] * k]
}

/// The pivots of the scalar `L D L^T` of a symmetric 3 x 3 block from its
/// leading minors: `(s_00, c_22 / s_00, det / c_22)`.
#[inline(always)]
fn pivots(s: &Sym3, adj: &Sym3, det: f64) -> [f64; 3] {
    [s[0], adj[5] / s[0], det / adj[5]]
}

/// [`ldlt_solve6`] on the packed lower triangle `m` (see [`packed_index`]).
#[inline(always)]
pub(crate) fn solve_packed(
    m: &[f64; PACKED],
    b: &[f64; 6],
    min_pivot_ratio: f64,
) -> core::result::Result<Vector6<f64>, IllConditioned> {
    let e = |i: usize, j: usize| m[packed_index(i, j)];
    let a: Sym3 = [e(0, 0), e(1, 0), e(2, 0), e(1, 1), e(2, 1), e(2, 2)];
    // bt[k][i] = B_ik = M_i,3+k (the arrays are written out: `map` is not
    // always inlined)
    let bt_row = |k: usize| [e(3 + k, 0), e(3 + k, 1), e(3 + k, 2)];
    let bt = [bt_row(0), bt_row(1), bt_row(2)];
    let (adj_a, det_a) = adjugate(&a);
    let inv_a = 1.0 / det_a;
    // columns of X = A^-1 B, and z = A^-1 b_1
    let x_col = |k: usize| scaled(sym_mul(&adj_a, bt[k]), inv_a);
    let x_cols = [x_col(0), x_col(1), x_col(2)];
    let z = scaled(sym_mul(&adj_a, [b[0], b[1], b[2]]), inv_a);
    let dot = |p: &[f64; 3], q: &[f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
    // S = C - B^T X (lower triangle) and y = b_2 - B^T z
    let s_kl = |k: usize, l: usize| e(3 + k, 3 + l) - dot(&bt[k], &x_cols[l]);
    let s: Sym3 = [
        s_kl(0, 0),
        s_kl(1, 0),
        s_kl(2, 0),
        s_kl(1, 1),
        s_kl(2, 1),
        s_kl(2, 2),
    ];
    let y_k = |k: usize| b[3 + k] - dot(&bt[k], &z);
    let y = [y_k(0), y_k(1), y_k(2)];
    let (adj_s, det_s) = adjugate(&s);
    let x2 = scaled(sym_mul(&adj_s, y), 1.0 / det_s);
    // x_1 = z - X x_2
    let x1_i =
        |i: usize| z[i] - (x_cols[0][i] * x2[0] + x_cols[1][i] * x2[1] + x_cols[2][i] * x2[2]);
    let x1 = [x1_i(0), x1_i(1), x1_i(2)];
    let [d0, d1, d2] = pivots(&a, &adj_a, det_a);
    let [d3, d4, d5] = pivots(&s, &adj_s, det_s);
    check_pivots(&[d0, d1, d2, d3, d4, d5], min_pivot_ratio)?;
    Ok(Vector6::new(x1[0], x1[1], x1[2], x2[0], x2[1], x2[2]))
}

/// The refusal test on the pivots: the first one that is not positive (or
/// NaN), then the ratio of the smallest to the largest.
#[inline(always)]
fn check_pivots(d: &[f64; 6], min_pivot_ratio: f64) -> core::result::Result<(), IllConditioned> {
    let (mut positive, mut dmin, mut dmax) = (true, d[0], d[0]);
    for &dj in d {
        positive &= dj > 0.0;
        dmin = dmin.min(dj);
        dmax = dmax.max(dj);
    }
    if !positive {
        let index = d.iter().position(|&dj| !(dj > 0.0)).unwrap_or(0);
        return Err(IllConditioned {
            index,
            pivot_ratio: 0.0,
        });
    }
    let ratio = dmin / dmax;
    if !(ratio > min_pivot_ratio) {
        let imin = d.iter().position(|&dj| dj <= dmin).unwrap_or(0);
        return Err(IllConditioned {
            index: imin,
            pivot_ratio: if ratio.is_finite() { ratio } else { 0.0 },
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The oracle: the scalar `L D L^T`, column after column, and its pivots.
    fn scalar_ldlt(a: &Matrix6<f64>, b: &Vector6<f64>) -> (Vector6<f64>, [f64; 6]) {
        let mut l = Matrix6::<f64>::identity();
        let mut d = [0.0; 6];
        for j in 0..6 {
            d[j] = a[(j, j)] - (0..j).map(|k| l[(j, k)] * l[(j, k)] * d[k]).sum::<f64>();
            for i in (j + 1)..6 {
                l[(i, j)] =
                    (a[(i, j)] - (0..j).map(|k| l[(i, k)] * l[(j, k)] * d[k]).sum::<f64>()) / d[j];
            }
        }
        let mut y = *b;
        for i in 0..6 {
            for k in 0..i {
                y[i] -= l[(i, k)] * y[k];
            }
        }
        for i in 0..6 {
            y[i] /= d[i];
        }
        for i in (0..6).rev() {
            for k in (i + 1)..6 {
                y[i] -= l[(k, i)] * y[k];
            }
        }
        (y, d)
    }

    /// A random symmetric positive definite matrix, `M M^T + I` (cond below
    /// ~1e3), with its blocks scaled apart by `scale` as a camera's are.
    fn spd(m: &[f64; 32], scale: f64) -> Matrix6<f64> {
        let mm =
            Matrix6::from_fn(|i, j| m[(6 * i + j) % 32] * if (i + j) % 3 == 0 { 1.0 } else { 0.5 });
        let s = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, scale, scale, scale));
        s * (mm * mm.transpose() + Matrix6::identity()) * s
    }

    /// The packed layout: the 21 entries of the lower triangle, column after
    /// column, each once.
    #[test]
    fn packed_index_walks_the_columns() {
        let mut next = 0;
        for j in 0..6 {
            for i in j..6 {
                assert_eq!(packed_index(i, j), next, "({i}, {j})");
                next += 1;
            }
        }
        assert_eq!(next, PACKED);
    }

    proptest! {
        /// The solve of a random symmetric positive definite system leaves a
        /// residual at rounding level (1e-11 relative: cond up to ~1e3 for
        /// the explicit 3 x 3 inverses, ~1e6 between blocks scaled 1e-3 apart),
        /// and equals the scalar `L D L^T` (1e-9 relative: both solutions are
        /// within cond * eps of the truth).
        #[test]
        fn solves_spd(m in prop::array::uniform32(-1.0..1.0f64), b in prop::array::uniform6(-1.0..1.0f64),
                      scale in prop::sample::select(vec![1.0, 10.0, 1e-3])) {
            let a = spd(&m, scale);
            let b = Vector6::from_column_slice(&b);
            let x = ldlt_solve6(&a, &b, 1e-14).expect("positive definite");
            prop_assert!((a * x - b).norm() <= 1e-11 * (a.norm() * x.norm() + b.norm()));
            let (oracle, _) = scalar_ldlt(&a, &b);
            prop_assert!((x - oracle).norm() <= 1e-9 * oracle.norm(), "{x} {oracle}");
        }

        /// The pivots of the test are those of the scalar `L D L^T`: the
        /// refusal comes at the same threshold, with the same index and ratio
        /// (1e-9 relative: minors of a matrix with cond up to ~1e6).
        #[test]
        fn pivots_are_those_of_the_scalar_ldlt(m in prop::array::uniform32(-1.0..1.0f64),
                                               scale in prop::sample::select(vec![1.0, 10.0, 1e-3])) {
            let a = spd(&m, scale);
            let (_, d) = scalar_ldlt(&a, &Vector6::zeros());
            let (dmin, dmax) = d.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
            let ratio = dmin / dmax;
            let index = d.iter().position(|&v| v <= dmin).expect("a minimum");
            let refused = ldlt_solve6(&a, &Vector6::zeros(), ratio * 1.01).expect_err("above the ratio");
            prop_assert_eq!(refused.index, index);
            prop_assert!((refused.pivot_ratio - ratio).abs() <= 1e-9 * ratio);
            prop_assert!(ldlt_solve6(&a, &Vector6::zeros(), ratio * 0.99).is_ok());
        }
    }

    /// A singular, an indefinite and a non-finite matrix are refused, naming
    /// the first pivot that is not positive.
    #[test]
    fn refuses_singular_indefinite_and_nan() {
        let mut a = Matrix6::<f64>::identity();
        a[(5, 5)] = 0.0;
        let e = ldlt_solve6(&a, &Vector6::zeros(), 1e-8).expect_err("singular");
        assert_eq!(e.index, 5);
        assert!(e.pivot_ratio.abs() < 1e-300);
        let mut a = Matrix6::<f64>::identity();
        a[(1, 1)] = -2.0;
        assert_eq!(
            ldlt_solve6(&a, &Vector6::zeros(), 1e-8).map_err(|e| e.index),
            Err(1)
        );
        let mut a = Matrix6::<f64>::identity();
        a[(4, 3)] = 1.0;
        a[(3, 4)] = 1.0;
        // [1 1; 1 1] in the rotation block: singular Schur complement
        assert_eq!(
            ldlt_solve6(&a, &Vector6::zeros(), 1e-8).map_err(|e| e.index),
            Err(4)
        );
        let mut b = Matrix6::<f64>::identity();
        b[(2, 2)] = f64::NAN;
        let e = ldlt_solve6(&b, &Vector6::zeros(), 1e-8).expect_err("NaN");
        assert_eq!(e.index, 2);
        assert!(!e.pivot_ratio.is_nan());
    }
}
