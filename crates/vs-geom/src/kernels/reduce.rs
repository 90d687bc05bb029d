//! Sums over points: a generic lane walk ([`PointSums`], [`sum_points`]), the
//! squared norm of a residual, and the product of a `6 x 2N` matrix stored by
//! column pairs with the residual `s - s*`.

use super::views::{Columns, Xy};
use super::{dispatch, pulp};
use crate::error::Result;
use pulp::{Scalar, Simd, WithSimd};

/// The terms of a sum over points, for [`sum_points`]: `M` sums over N points
/// whose coordinates are K arrays.
///
/// [`Self::add`] adds the terms of one lane group of points to the lane
/// accumulators; it is instantiated for the vector unit and for
/// [`pulp::Scalar`] (the tail of `N mod lanes` points is added, point by
/// point, to the folded sums), so it must be written over the generic
/// [`Simd`] operations only.
///
/// ```
/// use vs_geom::kernels::{Xy, pulp::Simd, reduce::{PointSums, sum_points}};
/// /// `sum_i x_i y_i` and `max_i |x_i|`.
/// struct DotMax;
/// impl PointSums<2, 2> for DotMax {
///     #[inline(always)]
///     fn add<S: Simd>(&self, simd: S, acc: &mut [S::f64s; 2], [x, y]: [S::f64s; 2]) {
///         acc[0] = simd.mul_add_e_f64s(x, y, acc[0]);
///         acc[1] = simd.max_f64s(acc[1], simd.abs_f64s(x));
///     }
///     #[inline(always)]
///     fn fold<S: Simd>(&self, simd: S, acc: [S::f64s; 2]) -> [f64; 2] {
///         [simd.reduce_sum_f64s(acc[0]), simd.reduce_max_f64s(acc[1])]
///     }
/// }
/// let (x, y) = ([1.0, -2.0, 3.0, 0.5, -4.0], [2.0; 5]);
/// let [dot, max] = sum_points(&DotMax, Xy::new([&x, &y])?);
/// assert!((dot + 3.0).abs() < 1e-15 && (max - 4.0).abs() < 1e-15);
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
pub trait PointSums<const K: usize, const M: usize> {
    /// Adds the terms of the points of one lane group (`v[k]`: coordinate `k`
    /// of each lane's point) to `acc`. The accumulators start at 0.
    fn add<S: Simd>(&self, simd: S, acc: &mut [S::f64s; M], v: [S::f64s; K]);

    /// The lanes of each accumulator folded into one value: their sum unless
    /// overridden (a maximum folds by `reduce_max_f64s`).
    #[inline(always)]
    fn fold<S: Simd>(&self, simd: S, acc: [S::f64s; M]) -> [f64; M] {
        acc.map(|a| simd.reduce_sum_f64s(a))
    }
}

/// The lane walk of [`sum_points`], as a [`WithSimd`] operation (to be run
/// inside a larger kernel, under its instruction set).
#[derive(Debug)]
pub struct SumPoints<'a, 't, T, const K: usize> {
    terms: &'t T,
    points: Columns<'a, K>,
}

impl<'a, 't, T, const K: usize> SumPoints<'a, 't, T, K> {
    /// The sums of `terms` over `points`.
    #[inline(always)]
    pub fn new(terms: &'t T, points: Columns<'a, K>) -> Self {
        Self { terms, points }
    }
}

impl<T, const K: usize> SumPoints<'_, '_, T, K> {
    /// The walk under `simd`, for `M` sums.
    #[inline(always)]
    pub fn run<S: Simd, const M: usize>(&self, simd: S) -> [f64; M]
    where
        T: PointSums<K, M>,
    {
        let (heads, tails) = self.points.split_lanes::<S>();
        let h = heads.first().map_or(0, |c| c.len());
        // one length for every array: the bounds checks fold into this one
        let heads = heads.map(|c| &c[..h]);
        let mut acc = [simd.splat_f64s(0.0); M];
        for i in 0..h {
            self.terms
                .add(simd, &mut acc, core::array::from_fn(|k| heads[k][i]));
        }
        // the folded lanes, then the tail added to them (nothing to add when
        // the points fill the lanes)
        let mut sums = self.terms.fold(simd, acc);
        let t = tails.first().map_or(0, |c| c.len());
        let tails = tails.map(|c| &c[..t]);
        for i in 0..t {
            self.terms
                .add(Scalar, &mut sums, core::array::from_fn(|k| tails[k][i]));
        }
        sums
    }
}

/// `SumPoints` dispatched for `M` sums.
struct Dispatched<'a, 't, T, const K: usize, const M: usize>(SumPoints<'a, 't, T, K>);

impl<T: PointSums<K, M>, const K: usize, const M: usize> WithSimd for Dispatched<'_, '_, T, K, M> {
    type Output = [f64; M];

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> [f64; M] {
        self.0.run(simd)
    }
}

/// The `M` sums of `terms` over `points`, on the vector unit chosen by
/// [`dispatch`] (see [`PointSums`]).
#[inline]
pub fn sum_points<T: PointSums<K, M>, const K: usize, const M: usize>(
    terms: &T,
    points: Columns<'_, K>,
) -> [f64; M] {
    dispatch(points.len(), Dispatched(SumPoints::new(terms, points)))
}

/// The terms of [`residual_sum_sq`]: `(ex, ey) = (sx - x, sy - y)`,
/// `ex^2 + ey^2`.
struct SumSq;

impl PointSums<4, 1> for SumSq {
    #[inline(always)]
    fn add<S: Simd>(&self, simd: S, acc: &mut [S::f64s; 1], [x, y, sx, sy]: [S::f64s; 4]) {
        let (ex, ey) = (simd.sub_f64s(sx, x), simd.sub_f64s(sy, y));
        acc[0] = simd.mul_add_e_f64s(ex, ex, simd.mul_add_e_f64s(ey, ey, acc[0]));
    }
}

/// From this many points [`residual_sum_sq`] runs the vectorised walk; below,
/// the scalar form is inlined in the caller (the call and the lane reductions
/// would cost more than the few points).
const SUM_SQ_VECTOR_FROM: usize = 8;

/// `sum_i (sx_i - x_i)^2 + (sy_i - y_i)^2`: the squared norm of the residual
/// between measured features `s` and model features `(x, y)`.
///
/// ```
/// use vs_geom::kernels::{Xy, reduce::residual_sum_sq};
/// let (x, y, sx, sy) = ([0.0, 1.0], [0.0, 0.0], [0.1, 1.0], [0.0, -0.2]);
/// let sq = residual_sum_sq(Xy::new([&x, &y])?, Xy::new([&sx, &sy])?)?;
/// assert!((sq - 0.05).abs() < 1e-15);
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
///
/// # Errors
///
/// Views of different lengths (`DimensionMismatch`, "measurements").
#[inline]
pub fn residual_sum_sq(features: Xy<'_>, measurements: Xy<'_>) -> Result<f64> {
    check_lengths!(features.len(), [("measurements", measurements.len())])?;
    let [x, y] = features.arrays();
    let [sx, sy] = measurements.arrays();
    let points = Columns::truncated([x, y, sx, sy]);
    let [sq] = if points.len() < SUM_SQ_VECTOR_FROM {
        SumPoints::new(&SumSq, points).run(Scalar)
    } else {
        sum_points(&SumSq, points)
    };
    Ok(sq)
}

/// A `6`-vector computed from the residual `e = s - s*` of N features, with
/// the norms of `e` from the same pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorProduct {
    /// The product (`L*^T e`, `K e`: see the kernel that returns it).
    pub product: [f64; 6],
    /// `sum_i |e_i|^2 = ||s - s*||^2`.
    pub sum_sq: f64,
    /// `max_i max(|e_ix|, |e_iy|) = ||s - s*||_inf`.
    pub max_abs: f64,
}

impl ErrorProduct {
    /// From 8 lanes: the product, `|e|^2`, `|e|_inf`.
    #[inline(always)]
    pub(crate) fn from_lanes(k: &[f64; 8]) -> Self {
        Self {
            product: [k[0], k[1], k[2], k[3], k[4], k[5]],
            sum_sq: k[6],
            max_abs: k[7],
        }
    }
}

/// Entries per feature of the column pairs read by [`column_pairs_product`]:
/// the column of `e_ix` padded from 6 to 8 entries, then that of `e_iy`.
pub const COLUMN_PAIR: usize = 16;

/// `K e` for a `6 x 2N` matrix `K` given by its column pairs (see
/// [`COLUMN_PAIR`]), with `e_i = (x_i - xs_i, y_i - ys_i)`, then `|e|^2` and
/// `|e|_inf`: per feature, the 8-entry columns times the splatted `e_ix`,
/// `e_iy`, added in vector registers (two lane groups of 4, one of 8).
struct ColumnProduct<'a> {
    columns: &'a [[f64; COLUMN_PAIR]],
    desired: Xy<'a>,
    features: Xy<'a>,
}

impl WithSimd for ColumnProduct<'_> {
    type Output = [f64; 8];

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> [f64; 8] {
        let mut q = [0.0; 8];
        let (mut sum_sq, mut max_abs) = (0.0_f64, 0.0_f64);
        {
            let (qh, qt) = S::as_mut_simd_f64s(&mut q);
            let [xs, ys] = self.desired.arrays();
            let [x, y] = self.features.arrays();
            let features = x.iter().zip(y).zip(xs).zip(ys);
            for ((((&x, &y), &xs), &ys), k) in features.zip(self.columns) {
                let (ex, ey) = (x - xs, y - ys);
                let (kx, ky) = k.split_at(COLUMN_PAIR / 2);
                let ((kxh, kxt), (kyh, kyt)) = (S::as_simd_f64s(kx), S::as_simd_f64s(ky));
                let (exs, eys) = (simd.splat_f64s(ex), simd.splat_f64s(ey));
                for ((q, &a), &b) in qh.iter_mut().zip(kxh).zip(kyh) {
                    *q = simd.mul_add_e_f64s(exs, a, simd.mul_add_e_f64s(eys, b, *q));
                }
                for ((q, &a), &b) in qt.iter_mut().zip(kxt).zip(kyt) {
                    *q += ex * a + ey * b;
                }
                sum_sq += ex * ex + ey * ey;
                max_abs = max_abs.max(ex.abs().max(ey.abs()));
            }
        }
        q[6] = sum_sq;
        q[7] = max_abs;
        q
    }
}

/// `K (s - s*)` for a `6 x 2N` matrix `K` (for a control law: the
/// pseudo-inverse `L*^+` of the interaction matrix at the desired features,
/// computed once), with `|s - s*|^2` and `|s - s*|_inf`, in one vectorised
/// pass over the features. `K` is given by its column pairs: for feature `i`,
/// `columns[i]` holds column `2i` (the one that multiplies `e_ix`) in its
/// entries 0..6 and column `2i + 1` in its entries 8..14 (entries 6, 7, 14,
/// 15 are padding, read as 0 in the lanes that are summed and then dropped).
///
/// ```
/// use vs_geom::kernels::{Xy, reduce::column_pairs_product};
/// // K = [I_2 0; 0 0] for one feature: K e = (e_x, e_y, 0, 0, 0, 0)
/// let mut k = [0.0; 16];
/// k[0] = 1.0;
/// k[9] = 1.0;
/// let p = column_pairs_product(&[k], Xy::new([&[0.1], &[0.2]])?, Xy::new([&[0.4], &[-0.2]])?)?;
/// assert!((p.product[0] - 0.3).abs() < 1e-15 && (p.product[1] + 0.4).abs() < 1e-15);
/// assert!((p.sum_sq - 0.25).abs() < 1e-15 && (p.max_abs - 0.4).abs() < 1e-15);
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
///
/// # Errors
///
/// Inputs of different lengths (`DimensionMismatch`, naming the first).
#[inline]
pub fn column_pairs_product(
    columns: &[[f64; COLUMN_PAIR]],
    desired: Xy<'_>,
    features: Xy<'_>,
) -> Result<ErrorProduct> {
    check_lengths!(
        desired.len(),
        [
            ("column pairs", columns.len()),
            ("features", features.len())
        ],
    )?;
    let op = ColumnProduct {
        columns,
        desired,
        features,
    };
    Ok(ErrorProduct::from_lanes(&dispatch(desired.len(), op)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Lengths 0 to 40: the scalar form below 8, the 4- and 8-lane walks with
    /// and without a tail above.
    fn points() -> impl Strategy<Value = Vec<[f64; 4]>> {
        prop::collection::vec(prop::array::uniform4(-1.0..1.0f64), 0..41)
    }

    proptest! {
        /// The residual norm equals the plain sum (1e-14 relative: at most
        /// 80 non-negative terms summed in another order).
        #[test]
        fn residual_sum_sq_equals_the_scalar_sum(p in points()) {
            let col = |k: usize| -> Vec<f64> { p.iter().map(|q| q[k]).collect() };
            let (x, y, sx, sy) = (col(0), col(1), col(2), col(3));
            let sq = residual_sum_sq(Xy::new([&x, &y]).expect("n"), Xy::new([&sx, &sy]).expect("n")).expect("n");
            let reference: f64 = p.iter().map(|q| (q[2] - q[0]).powi(2) + (q[3] - q[1]).powi(2)).sum();
            prop_assert!((sq - reference).abs() <= 1e-14 * reference.max(1e-300));
        }

        /// A generic walk with a sum and a maximum equals its scalar
        /// reference for every length (the sum 1e-14 relative to the sum of
        /// magnitudes; the maximum exactly, up to 1 ulp of nothing: it is
        /// one of the inputs).
        #[test]
        fn generic_walk_equals_scalar_reference(p in points()) {
            struct Terms;
            impl PointSums<4, 2> for Terms {
                #[inline(always)]
                fn add<S: Simd>(&self, simd: S, acc: &mut [S::f64s; 2], [a, b, c, d]: [S::f64s; 4]) {
                    acc[0] = simd.mul_add_e_f64s(a, b, simd.add_f64s(acc[0], simd.mul_f64s(c, d)));
                    acc[1] = simd.max_f64s(acc[1], simd.abs_f64s(c));
                }
                #[inline(always)]
                fn fold<S: Simd>(&self, simd: S, acc: [S::f64s; 2]) -> [f64; 2] {
                    [simd.reduce_sum_f64s(acc[0]), simd.reduce_max_f64s(acc[1])]
                }
            }
            let col = |k: usize| -> Vec<f64> { p.iter().map(|q| q[k]).collect() };
            let cols = [col(0), col(1), col(2), col(3)];
            let v = Columns::new([&cols[0][..], &cols[1], &cols[2], &cols[3]]).expect("n");
            let [sum, max] = sum_points(&Terms, v);
            let reference: f64 = p.iter().map(|q| q[0] * q[1] + q[2] * q[3]).sum();
            let magnitude: f64 = p.iter().map(|q| (q[0] * q[1]).abs() + (q[2] * q[3]).abs()).sum();
            let max_ref = p.iter().fold(0.0_f64, |m, q| m.max(q[2].abs()));
            prop_assert!((sum - reference).abs() <= 1e-14 * magnitude.max(1e-300));
            prop_assert!((max - max_ref).abs() <= 0.0);
        }

        /// The column-pair product equals the dense `K e` (1e-14 absolute:
        /// sums of up to 40 products of entries below 1), and the norms of
        /// `e` equal theirs, for counts on both sides of the 8-lane switch.
        #[test]
        fn column_pairs_product_equals_dense(k in prop::collection::vec(prop::array::uniform12(-1.0..1.0f64), 0..21),
                                             e in prop::collection::vec((-0.5..0.5f64, -0.5..0.5f64, -0.5..0.5f64, -0.5..0.5f64), 21)) {
            let n = k.len();
            let (xs, ys): (Vec<f64>, Vec<f64>) = e[..n].iter().map(|p| (p.0, p.1)).unzip();
            let (x, y): (Vec<f64>, Vec<f64>) = e[..n].iter().map(|p| (p.2, p.3)).unzip();
            let pairs: Vec<[f64; 16]> = k
                .iter()
                .map(|c| core::array::from_fn(|j| if j % 8 < 6 { c[6 * (j / 8) + j % 8] } else { 0.0 }))
                .collect();
            let p = column_pairs_product(&pairs, Xy::new([&xs, &ys]).expect("n"), Xy::new([&x, &y]).expect("n")).expect("sizes");
            let mut dense = [0.0; 6];
            let (mut sq, mut inf) = (0.0_f64, 0.0_f64);
            for i in 0..n {
                let (ex, ey) = (x[i] - xs[i], y[i] - ys[i]);
                for r in 0..6 {
                    dense[r] += k[i][r] * ex + k[i][6 + r] * ey;
                }
                sq += ex * ex + ey * ey;
                inf = inf.max(ex.abs()).max(ey.abs());
            }
            for r in 0..6 {
                prop_assert!((p.product[r] - dense[r]).abs() <= 1e-14);
            }
            prop_assert!((p.sum_sq - sq).abs() <= 1e-14 && (p.max_abs - inf).abs() <= 1e-16);
        }
    }

    #[test]
    fn lengths_are_checked() {
        let (a, b) = ([0.0; 3], [0.0; 2]);
        let three = Xy::new([&a, &a]).expect("n");
        let two = Xy::new([&b, &b]).expect("n");
        assert!(residual_sum_sq(three, two).is_err());
        assert!(column_pairs_product(&[[0.0; 16]; 2], three, three).is_err());
        assert!(column_pairs_product(&[[0.0; 16]; 3], three, two).is_err());
        // three unit residuals: exact in floating point
        let ones = [1.0; 3];
        let sq = residual_sum_sq(three, Xy::new([&ones, &a]).expect("n")).expect("n");
        assert!((sq - 3.0).abs() < 1e-15);
    }
}
