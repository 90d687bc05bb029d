//! The law's fused passes over the features (the constant-`L*` law (14)),
//! built on vs-geom's public kernels: `L*^T (s - s*)` summed by
//! [`vs_geom::kernels::reduce::sum_points`] from the per-point terms below,
//! and `K (s - s*)` over the stored column pairs of `K = L*^+` by
//! [`vs_geom::kernels::reduce::column_pairs_product`]; both give `|e|^2` and
//! `|e|_inf` in the same pass.

use vs_geom::GeomError;
use vs_geom::kernels::pulp::Simd;
use vs_geom::kernels::reduce::{
    COLUMN_PAIR, ErrorProduct, PointSums, column_pairs_product, sum_points,
};
use vs_geom::kernels::{Columns, Xy, Xyz};

/// What the control law with a constant interaction matrix needs from a
/// frame's features: see [`interaction_error_sums`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct InteractionErrorSums {
    /// `L*^T e` (or `K e` for [`column_pairs_error_product`]), with `L*` eq
    /// (3) stacked at the desired features and depths.
    pub l_t_e: nalgebra::Vector6<f64>,
    /// `sum_i |e_i|^2 = ||s - s*||^2`.
    pub sum_sq: f64,
    /// `max_i max(|e_ix|, |e_iy|) = ||s - s*||_inf`.
    pub max_abs: f64,
}

impl From<ErrorProduct> for InteractionErrorSums {
    fn from(p: ErrorProduct) -> Self {
        Self {
            l_t_e: nalgebra::Vector6::from(p.product),
            sum_sq: p.sum_sq,
            max_abs: p.max_abs,
        }
    }
}

/// The per-point terms of [`interaction_error_sums`] over the arrays
/// `(x*, y*, 1/Z*, x, y)`: `acc[0..6]` the six sums of `L*_i^T e_i` (entries
/// 0, 1 and 4 accumulated negated), `acc[6]` the squared norm, `acc[7]` the
/// running maximum of `|e|`.
struct ErrorTerms;

impl PointSums<5, 8> for ErrorTerms {
    #[inline(always)]
    fn add<S: Simd>(&self, simd: S, acc: &mut [S::f64s; 8], [xs, ys, iz, x, y]: [S::f64s; 5]) {
        let fma = |p: S::f64s, q: S::f64s, r: S::f64s| simd.mul_add_e_f64s(p, q, r);
        let one = simd.splat_f64s(1.0);
        let (ex, ey) = (simd.sub_f64s(x, xs), simd.sub_f64s(y, ys));
        let xy = simd.mul_f64s(xs, ys);
        // a = -1/Z: accumulate +iz and negate at the end
        acc[0] = fma(iz, ex, acc[0]);
        acc[1] = fma(iz, ey, acc[1]);
        // b ex + c ey = iz (xs ex + ys ey)
        acc[2] = fma(iz, fma(xs, ex, simd.mul_f64s(ys, ey)), acc[2]);
        // xy ex + (1 + ys^2) ey
        acc[3] = fma(xy, ex, fma(fma(ys, ys, one), ey, acc[3]));
        // -(1 + xs^2) ex - xy ey: accumulate the negation
        acc[4] = fma(fma(xs, xs, one), ex, fma(xy, ey, acc[4]));
        // ys ex - xs ey
        acc[5] = fma(ys, ex, simd.neg_f64s(fma(xs, ey, simd.neg_f64s(acc[5]))));
        acc[6] = fma(ex, ex, fma(ey, ey, acc[6]));
        acc[7] = simd.max_f64s(acc[7], simd.max_f64s(simd.abs_f64s(ex), simd.abs_f64s(ey)));
    }

    #[inline(always)]
    fn fold<S: Simd>(&self, simd: S, acc: [S::f64s; 8]) -> [f64; 8] {
        let mut out = acc.map(|a| simd.reduce_sum_f64s(a));
        out[7] = simd.reduce_max_f64s(acc[7]);
        out
    }
}

/// `L*^T (s - s*)` without forming `L*`: eq (3) evaluated at the desired
/// features `(x*_i, y*_i)` and inverse depths `1/Z*_i` (the `desired` view,
/// its `z` holding `1/Z*`), transposed and applied to
/// `e_i = (x_i - x*_i, y_i - y*_i)`, summed over the features, with the
/// squared and the infinity norms of `e` in the same pass, vectorised.
///
/// With `P = (L*^T L*)^+` computed once, `P L*^T e = L*^+ e` is the law (14)
/// with `Lhat = L*` in `O(N)` per frame. Non-finite inputs give a non-finite
/// `sum_sq` (the caller's check).
///
/// # Errors
///
/// Views of different lengths (`DimensionMismatch`, "features").
#[inline]
pub(crate) fn interaction_error_sums(
    desired: Xyz<'_>,
    features: Xy<'_>,
) -> Result<InteractionErrorSums, GeomError> {
    if features.len() != desired.len() {
        return Err(GeomError::DimensionMismatch {
            what: "features",
            expected: desired.len(),
            got: features.len(),
        });
    }
    let [xs, ys, izs] = desired.arrays();
    let [x, y] = features.arrays();
    let mut k = sum_points(&ErrorTerms, Columns::truncated([xs, ys, izs, x, y]));
    k[0] = -k[0];
    k[1] = -k[1];
    k[4] = -k[4];
    Ok(InteractionErrorSums {
        l_t_e: nalgebra::Vector6::new(k[0], k[1], k[2], k[3], k[4], k[5]),
        sum_sq: k[6],
        max_abs: k[7],
    })
}

/// `K (s - s*)` for a `6 x 2N` matrix `K` given by its column pairs (the
/// layout of [`column_pairs_product`]; for the law, the pseudo-inverse
/// `L*^+` computed once), with `|s - s*|^2` and `|s - s*|_inf`. The result's
/// `l_t_e` is `K e`.
///
/// # Errors
///
/// Views or columns of different lengths (`DimensionMismatch`).
#[inline]
pub(crate) fn column_pairs_error_product(
    columns: &[[f64; COLUMN_PAIR]],
    desired: Xy<'_>,
    features: Xy<'_>,
) -> Result<InteractionErrorSums, GeomError> {
    column_pairs_product(columns, desired, features).map(Into::into)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};
    use proptest::prelude::*;
    use vs_geom::{ImagePoint, stack_point_interaction};

    proptest! {
        /// `L*^T e` equals the stacked (3) transposed times `e`, with the
        /// squared and infinity norms of `e`, for every length from 0 to 40;
        /// 1e-13 relative to `|L*| |e|` (sums of at most 40 products of terms
        /// of order 10, reordered by the lanes).
        #[test]
        fn sums_equal_the_stacked_product(pts in prop::collection::vec((-0.5..0.5f64, -0.5..0.5f64, 0.2..3.0f64, -0.1..0.1f64, -0.1..0.1f64), 0..41)) {
            let col = |k: usize| -> Vec<f64> { pts.iter().map(|p| [p.0, p.1, p.2, p.3, p.4][k]).collect() };
            let (xs, ys, zs) = (col(0), col(1), col(2));
            let izs: Vec<f64> = zs.iter().map(|z| 1.0 / z).collect();
            let x: Vec<f64> = xs.iter().zip(col(3)).map(|(a, e)| a + e).collect();
            let y: Vec<f64> = ys.iter().zip(col(4)).map(|(a, e)| a + e).collect();
            let p = interaction_error_sums(Xyz::new([&xs, &ys, &izs]).expect("n"), Xy::new([&x, &y]).expect("n")).expect("n");
            let n = pts.len();
            if n == 0 {
                prop_assert!(p.l_t_e.iter().all(|v| v.abs() <= 0.0) && p.sum_sq <= 0.0 && p.max_abs <= 0.0);
                return Ok(());
            }
            let s: Vec<ImagePoint> = (0..n).map(|i| ImagePoint::new(xs[i], ys[i])).collect();
            let mut l = DMatrix::zeros(2 * n, 6);
            stack_point_interaction(&s, &zs, &mut l).expect("sizes");
            let e = DVector::from_fn(2 * n, |r, _| {
                if r % 2 == 0 { x[r / 2] - xs[r / 2] } else { y[r / 2] - ys[r / 2] }
            });
            let l_t_e = l.transpose() * &e;
            let scale = (l.norm() * e.norm()).max(1e-300);
            for k in 0..6 {
                prop_assert!((p.l_t_e[k] - l_t_e[k]).abs() <= 1e-13 * scale);
            }
            prop_assert!((p.sum_sq - e.norm_squared()).abs() <= 1e-13 * e.norm_squared().max(1e-300));
            let amax = e.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            prop_assert!((p.max_abs - amax).abs() <= 1e-16);
        }
    }

    /// One residual `e_0 = (0.01, 0)`: `L*^T e` is 0.01 times the first row
    /// of (3) (exact to rounding, 1e-15 on values of order 1e-2); lengths are
    /// checked and named.
    #[test]
    fn one_residual_and_sizes() {
        let (xs, ys, izs) = ([-0.1, 0.1, 0.1], [-0.1, -0.1, 0.1], [2.0, 1.5, 1.25]);
        let x = [-0.09, 0.1, 0.1];
        let desired = Xyz::new([&xs, &ys, &izs]).expect("n");
        let sums = interaction_error_sums(desired, Xy::new([&x, &ys]).expect("n")).expect("n");
        assert!(
            (sums.l_t_e[0] + 0.02).abs() < 1e-15 && (sums.l_t_e[3] - 0.01 * 0.01).abs() < 1e-15
        );
        assert!((sums.max_abs - 0.01).abs() < 1e-15);
        let short = Xy::new([&x[..2], &ys[..2]]).expect("n");
        assert!(matches!(
            interaction_error_sums(desired, short),
            Err(GeomError::DimensionMismatch {
                what: "features",
                expected: 3,
                got: 2
            })
        ));
        // K = [I_2 0; 0 0] for one feature: K e = (e_x, e_y, 0, 0, 0, 0)
        let mut k = [0.0; 16];
        k[0] = 1.0;
        k[9] = 1.0;
        let (a, b, c, d) = ([0.1], [0.2], [0.4], [-0.2]);
        let p = column_pairs_error_product(
            &[k],
            Xy::new([&a, &b]).expect("n"),
            Xy::new([&c, &d]).expect("n"),
        )
        .expect("n");
        assert!((p.l_t_e[0] - 0.3).abs() < 1e-15 && (p.l_t_e[1] + 0.4).abs() < 1e-15);
        assert!((p.sum_sq - 0.25).abs() < 1e-15 && (p.max_abs - 0.4).abs() < 1e-15);
        assert!(
            column_pairs_error_product(
                &[k, k],
                Xy::new([&a, &b]).expect("n"),
                Xy::new([&c, &d]).expect("n")
            )
            .is_err()
        );
    }
}
