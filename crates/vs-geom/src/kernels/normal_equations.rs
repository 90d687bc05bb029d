//! The sums of the normal equations `L^T L`, `L^T e` of eq (3) over points,
//! from the structure of its two rows (no `2N x 6` matrix is formed).

use super::dispatch;
use super::pulp::{Simd, WithSimd};
use super::reduce::{PointSums, SumPoints};
use super::views::{Columns, Xy, Xyz};
use crate::error::Result;

/// Number of sums accumulated per point by [`point_terms`].
pub const N_SUMS: usize = 23;

/// The distinct per-point terms of `L_i^T L_i` and `L_i^T e_i` for the two
/// rows of eq (3), `[a, 0, b, xy, d, y]` and `[0, a, c, f, -xy, -x]` with
/// `a = -1/Z`, `b = x/Z`, `c = y/Z`, `d = -(1 + x^2)`, `f = 1 + y^2`, added to
/// `acc` (`iz = 1/Z`, residual `(ex, ey)`). Entries that are copies of others,
/// or zero, by the structure of (3) are not computed: `(1,1) = (0,0)`,
/// `(1,4) = -(0,3)`, `(2,5) = b y - c x = 0`, `(3,5) = xy y - f x = -x`,
/// `(4,5) = d y + xy x = -y`, `(5,5) = x^2 + y^2`,
/// `(2,2) = b^2 + c^2 = a^2 (x^2 + y^2)`.
///
/// Order: `[aa, ab, a xy, a d, a y, a c, a f, a x, a^2 r2, b xy + c f,
/// b d - c xy, xy^2 + f^2, xy (d - f), x, d^2 + xy^2, y, r2,
/// a ex, a ey, b ex + c ey, xy ex + f ey, d ex - xy ey, y ex - x ey]`
/// (`r2 = x^2 + y^2`); [`crate::NormalEquations::from_point_sums`] reads them.
#[inline(always)]
pub fn point_terms<S: Simd>(
    simd: S,
    acc: &mut [S::f64s; N_SUMS],
    [x, y, iz]: [S::f64s; 3],
    [ex, ey]: [S::f64s; 2],
) {
    let one = simd.splat_f64s(1.0);
    let a = simd.neg_f64s(iz);
    let b = simd.mul_f64s(x, iz);
    let c = simd.mul_f64s(y, iz);
    let xy = simd.mul_f64s(x, y);
    let xx = simd.mul_f64s(x, x);
    let r2 = simd.mul_add_e_f64s(y, y, xx);
    let d = simd.neg_f64s(simd.add_f64s(one, xx));
    let f = simd.mul_add_e_f64s(y, y, one);
    let aa = simd.mul_f64s(a, a);
    let fma = |p: S::f64s, q: S::f64s, r: S::f64s| simd.mul_add_e_f64s(p, q, r);
    acc[0] = simd.add_f64s(acc[0], aa);
    acc[1] = fma(a, b, acc[1]);
    acc[2] = fma(a, xy, acc[2]);
    acc[3] = fma(a, d, acc[3]);
    acc[4] = fma(a, y, acc[4]);
    acc[5] = fma(a, c, acc[5]);
    acc[6] = fma(a, f, acc[6]);
    acc[7] = fma(a, x, acc[7]);
    acc[8] = fma(aa, r2, acc[8]);
    acc[9] = fma(b, xy, fma(c, f, acc[9]));
    // b d - c xy
    acc[10] = fma(b, d, simd.neg_f64s(fma(c, xy, simd.neg_f64s(acc[10]))));
    acc[11] = fma(xy, xy, fma(f, f, acc[11]));
    acc[12] = fma(xy, simd.sub_f64s(d, f), acc[12]);
    acc[13] = simd.add_f64s(acc[13], x);
    acc[14] = fma(d, d, fma(xy, xy, acc[14]));
    acc[15] = simd.add_f64s(acc[15], y);
    acc[16] = simd.add_f64s(acc[16], r2);
    acc[17] = fma(a, ex, acc[17]);
    acc[18] = fma(a, ey, acc[18]);
    acc[19] = fma(b, ex, fma(c, ey, acc[19]));
    acc[20] = fma(xy, ex, fma(f, ey, acc[20]));
    // d ex - xy ey
    acc[21] = fma(d, ex, simd.neg_f64s(fma(xy, ey, simd.neg_f64s(acc[21]))));
    // y ex - x ey
    acc[22] = fma(y, ex, simd.neg_f64s(fma(x, ey, simd.neg_f64s(acc[22]))));
}

/// The sums of [`point_terms`] over N points, and the number of points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointTermSums {
    /// The [`N_SUMS`] sums, in the order of [`point_terms`].
    pub terms: [f64; N_SUMS],
    /// `sum_i |e_i|^2` for the measured forms (0 otherwise).
    pub sum_sq: f64,
    /// N.
    pub points: usize,
}

/// Sums per point of [`NormalSums`]: those of [`point_terms`], then `|e|^2`.
const LANES: usize = N_SUMS + 1;

/// The terms of [`NormalSums`] for the lane walk: with `MEASURED` the last
/// two arrays are measurements `s` and the residuals `s - (x, y)` are formed
/// on the fly (their squared sum is the last accumulator); with `INV` the
/// third array holds `1/Z` (no division).
#[derive(Clone, Copy, Debug)]
struct Terms<const MEASURED: bool, const INV: bool>;

impl<const MEASURED: bool, const INV: bool> PointSums<5, LANES> for Terms<MEASURED, INV> {
    #[inline(always)]
    fn add<S: Simd>(&self, simd: S, acc: &mut [S::f64s; LANES], [x, y, z, e1, e2]: [S::f64s; 5]) {
        let (ex, ey) = if MEASURED {
            let (ex, ey) = (simd.sub_f64s(e1, x), simd.sub_f64s(e2, y));
            acc[N_SUMS] = simd.mul_add_e_f64s(ex, ex, simd.mul_add_e_f64s(ey, ey, acc[N_SUMS]));
            (ex, ey)
        } else {
            (e1, e2)
        };
        let iz = if INV {
            z
        } else {
            simd.div_f64s(simd.splat_f64s(1.0), z)
        };
        if let Some(sums) = acc.first_chunk_mut::<N_SUMS>() {
            point_terms(simd, sums, [x, y, iz], [ex, ey]);
        }
    }
}

/// The sums of the normal equations of eq (3) over N points, ready to run
/// ([`Self::run`]) or to be run inside a larger kernel ([`WithSimd`]):
///
/// - [`Self::residuals`]: points `(x_i, y_i)` at depths `Z_i`, residuals
///   `e_i` given;
/// - [`Self::measured`]: residuals formed from measurements `s_i`,
///   `e_i = s_i - (x_i, y_i)` (and `sum_i |e_i|^2` returned);
/// - [`Self::measured_inv_depth`]: as `measured` with `1/Z_i` given (no
///   division per point).
///
/// The depths are not checked (a zero or non-finite depth makes the solve
/// refuse the system: its pivots are then not positive and finite).
///
/// ```
/// use vs_geom::kernels::{Xy, Xyz, normal_equations::NormalSums};
/// use vs_geom::{ImagePoint, NormalEquations};
/// let (x, y, z) = ([-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1], [0.5; 4]);
/// let (ex, ey) = ([0.01; 4], [-0.02; 4]);
/// let sums = NormalSums::residuals(Xyz::new([&x, &y, &z])?, Xy::new([&ex, &ey])?)?.run();
/// let batch = NormalEquations::from_point_sums(&sums);
/// let mut one_by_one = NormalEquations::new();
/// for i in 0..4 {
///     one_by_one.add_point(&ImagePoint::new(x[i], y[i]), z[i], [ex[i], ey[i]]);
/// }
/// assert!((batch.jtj() - one_by_one.jtj()).norm() < 1e-12 && batch.rows() == 8);
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct NormalSums<'a, const MEASURED: bool, const INV: bool> {
    points: Columns<'a, 5>,
}

/// One length for the points and the second view.
#[inline(always)]
fn joined<'a>(points: Xyz<'a>, second: Xy<'a>, what: &'static str) -> Result<Columns<'a, 5>> {
    check_lengths!(points.len(), [(what, second.len())])?;
    let [x, y, z] = points.arrays();
    let [a, b] = second.arrays();
    Ok(Columns::truncated([x, y, z, a, b]))
}

impl<'a> NormalSums<'a, false, false> {
    /// Points `(x, y, Z)` with residuals `(ex, ey)`.
    ///
    /// # Errors
    ///
    /// Views of different lengths (`DimensionMismatch`, "residuals").
    #[inline]
    pub fn residuals(points: Xyz<'a>, residuals: Xy<'a>) -> Result<Self> {
        Ok(Self {
            points: joined(points, residuals, "residuals")?,
        })
    }
}

impl<'a> NormalSums<'a, true, false> {
    /// Points `(x, y, Z)` with measurements `(sx, sy)`.
    ///
    /// # Errors
    ///
    /// Views of different lengths (`DimensionMismatch`, "measurements").
    #[inline]
    pub fn measured(points: Xyz<'a>, measurements: Xy<'a>) -> Result<Self> {
        Ok(Self {
            points: joined(points, measurements, "measurements")?,
        })
    }
}

impl<'a> NormalSums<'a, true, true> {
    /// Points `(x, y, 1/Z)` with measurements `(sx, sy)`.
    ///
    /// # Errors
    ///
    /// Views of different lengths (`DimensionMismatch`, "measurements").
    #[inline]
    pub fn measured_inv_depth(points: Xyz<'a>, measurements: Xy<'a>) -> Result<Self> {
        Ok(Self {
            points: joined(points, measurements, "measurements")?,
        })
    }
}

impl<const MEASURED: bool, const INV: bool> NormalSums<'_, MEASURED, INV> {
    /// The sums, on the vector unit chosen by [`dispatch`].
    #[inline]
    pub fn run(self) -> PointTermSums {
        dispatch(self.points.len(), self)
    }
}

impl<const MEASURED: bool, const INV: bool> WithSimd for NormalSums<'_, MEASURED, INV> {
    type Output = PointTermSums;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> PointTermSums {
        let k: [f64; LANES] = SumPoints::new(&Terms::<MEASURED, INV>, self.points).run(simd);
        let mut terms = [0.0; N_SUMS];
        terms.copy_from_slice(&k[..N_SUMS]);
        PointTermSums {
            terms,
            sum_sq: if MEASURED { k[N_SUMS] } else { 0.0 },
            points: self.points.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::ImagePoint;
    use crate::interaction::stack_point_interaction;
    use nalgebra::{DMatrix, DVector};
    use proptest::prelude::*;

    /// `L^T L` and `L^T e` of the stacked (3), the scalar reference.
    fn stacked(x: &[f64], y: &[f64], z: &[f64], e: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
        let n = x.len();
        let s: Vec<ImagePoint> = (0..n).map(|i| ImagePoint::new(x[i], y[i])).collect();
        let mut l = DMatrix::zeros(2 * n, 6);
        stack_point_interaction(&s, z, &mut l).expect("sizes");
        (
            l.transpose() * &l,
            l.transpose() * DVector::from_column_slice(e),
        )
    }

    proptest! {
        /// The three forms equal `L^T L` and `L^T e` of the stacked matrix,
        /// for every count from 1 to 40 (lane groups of 4 and 8, tails);
        /// 1e-12 relative to the norm of `L^T L` (sums of up to 2N products of
        /// size ~1/Z^2 in another order, some fused). The inverse-depth form
        /// equals the depth form to 1e-15 (1/Z formed by the same IEEE
        /// division), and the measured forms return `|e|^2` (1e-12
        /// relative).
        #[test]
        fn forms_equal_the_stacked_products(pts in prop::collection::vec((-0.5..0.5f64, -0.5..0.5f64, 0.2..3.0f64, -0.1..0.1f64, -0.1..0.1f64), 1..41)) {
            let col = |k: usize| -> Vec<f64> { pts.iter().map(|p| [p.0, p.1, p.2, p.3, p.4][k]).collect() };
            let (x, y, z, ex, ey) = (col(0), col(1), col(2), col(3), col(4));
            let sx: Vec<f64> = x.iter().zip(&ex).map(|(a, e)| a + e).collect();
            let sy: Vec<f64> = y.iter().zip(&ey).map(|(a, e)| a + e).collect();
            // the residuals as the measured forms form them
            let rx: Vec<f64> = sx.iter().zip(&x).map(|(s, a)| s - a).collect();
            let ry: Vec<f64> = sy.iter().zip(&y).map(|(s, a)| s - a).collect();
            let e: Vec<f64> = rx.iter().zip(&ry).flat_map(|(a, b)| [*a, *b]).collect();
            let (jtj, jte) = stacked(&x, &y, &z, &e);
            let iz: Vec<f64> = z.iter().map(|z| 1.0 / z).collect();
            let points = Xyz::new([&x, &y, &z]).expect("n");
            let meas = Xy::new([&sx, &sy]).expect("n");
            let given = NormalSums::residuals(points, Xy::new([&rx, &ry]).expect("n")).expect("n").run();
            let measured = NormalSums::measured(points, meas).expect("n").run();
            let inv = NormalSums::measured_inv_depth(Xyz::new([&x, &y, &iz]).expect("n"), meas).expect("n").run();
            let scale = jtj.norm();
            for sums in [given, measured, inv] {
                let ne = crate::NormalEquations::from_point_sums(&sums);
                prop_assert_eq!(ne.rows(), 2 * pts.len());
                prop_assert!((ne.jtj() - &jtj).norm() <= 1e-12 * scale);
                let g = ne.jte();
                for k in 0..6 {
                    prop_assert!((g[k] - jte[k]).abs() <= 1e-12 * (jte.norm() + 1e-300));
                }
            }
            for k in 0..N_SUMS {
                prop_assert!((inv.terms[k] - measured.terms[k]).abs() <= 1e-15 * measured.terms[k].abs().max(1.0));
            }
            let sq: f64 = e.iter().map(|v| v * v).sum();
            prop_assert!((measured.sum_sq - sq).abs() <= 1e-12 * sq.max(1e-300));
            prop_assert!((inv.sum_sq - measured.sum_sq).abs() <= 1e-15 * sq.max(1e-300));
            prop_assert!(given.sum_sq.abs() <= 0.0);
        }
    }

    #[test]
    fn lengths_are_checked() {
        let (a, b) = ([1.0; 3], [0.0; 2]);
        let points = Xyz::new([&a, &a, &a]).expect("n");
        assert!(NormalSums::measured(points, Xy::new([&b, &b]).expect("n")).is_err());
        let empty = NormalSums::residuals(
            Xyz::new([&[], &[], &[]]).expect("n"),
            Xy::new([&[], &[]]).expect("n"),
        )
        .expect("n")
        .run();
        assert_eq!(empty.points, 0);
        assert!(empty.terms.iter().all(|v| v.abs() <= 0.0));
    }
}
