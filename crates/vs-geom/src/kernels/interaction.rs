//! Eq (3) over points: its forward form, the Euler step (4)(5) of features
//! and depths under a camera twist, and its transposed form,
//! `L*^T (s - s*)` at the desired features.

use super::dispatch;
use super::pulp::{Scalar, Simd, WithSimd};
use super::reduce::{ErrorProduct, PointSums, sum_points};
use super::views::{Columns, Xy, Xyz, XyzMut};
use crate::error::Result;
use crate::twist::Twist;

/// Eqs (4)(5) over x / y / Z arrays: one Euler step
/// `s += L_s(s, Z) (tau v)`, `Z += L_Z(s, Z) (tau v)` (the twist `tv` already
/// scaled by `tau`), with the depth and finiteness check of the projection.
struct EulerStep<'a> {
    tv: [f64; 6],
    features: Xyz<'a>,
    out: XyzMut<'a>,
    min_depth: f64,
}

/// One lane group of [`EulerStep`]: the step (4)(5) written out,
///
/// `dx = (x vz - vx) / Z + xy wx - (1 + x^2) wy + y wz`,
/// `dy = (y vz - vy) / Z + (1 + y^2) wx - xy wy - x wz`,
/// `dZ = -vz + Z (x wy - y wx)`
///
/// (rows of eqs (3) and (7) times `tau v`); returns `(x + dx, y + dy, Z + dZ)`.
#[inline(always)]
pub fn euler_terms<S: Simd>(simd: S, tv: &[S::f64s; 6], [x, y, z]: [S::f64s; 3]) -> [S::f64s; 3] {
    let fma = |p: S::f64s, q: S::f64s, r: S::f64s| simd.mul_add_e_f64s(p, q, r);
    let one = simd.splat_f64s(1.0);
    let [vx, vy, vz, wx, wy, wz] = *tv;
    let iz = simd.div_f64s(one, z);
    let xy = simd.mul_f64s(x, y);
    let dx = fma(
        simd.sub_f64s(simd.mul_f64s(x, vz), vx),
        iz,
        fma(
            xy,
            wx,
            fma(y, wz, simd.neg_f64s(simd.mul_f64s(fma(x, x, one), wy))),
        ),
    );
    let dy = fma(
        simd.sub_f64s(simd.mul_f64s(y, vz), vy),
        iz,
        fma(
            fma(y, y, one),
            wx,
            simd.neg_f64s(fma(xy, wy, simd.mul_f64s(x, wz))),
        ),
    );
    let dz = fma(
        z,
        simd.sub_f64s(simd.mul_f64s(x, wy), simd.mul_f64s(y, wx)),
        simd.neg_f64s(vz),
    );
    [
        simd.add_f64s(x, dx),
        simd.add_f64s(y, dy),
        simd.add_f64s(z, dz),
    ]
}

impl WithSimd for EulerStep<'_> {
    type Output = bool;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> bool {
        let tv = self.tv.map(|v| simd.splat_f64s(v));
        let ([xh, yh, zh], [xt, yt, zt]) = self.features.split_lanes::<S>();
        let [ox, oy, oz] = self.out.into_arrays();
        let (oxh, oxt) = S::as_mut_simd_f64s(ox);
        let (oyh, oyt) = S::as_mut_simd_f64s(oy);
        let (ozh, ozt) = S::as_mut_simd_f64s(oz);
        let zero = simd.splat_f64s(0.0);
        // min of the depths, and 0 * (x + y + Z) summed: NaN as soon as one
        // value is non-finite (inf * 0 = NaN)
        let mut min_z = simd.splat_f64s(f64::INFINITY);
        let mut check = zero;
        let h = xh.len();
        // one length for every array (the views): the bounds checks below
        // fold into these
        let (yh, zh, oxh, oyh, ozh) = (
            &yh[..h],
            &zh[..h],
            &mut oxh[..h],
            &mut oyh[..h],
            &mut ozh[..h],
        );
        for i in 0..h {
            let [x, y, z] = euler_terms(simd, &tv, [xh[i], yh[i], zh[i]]);
            (oxh[i], oyh[i], ozh[i]) = (x, y, z);
            min_z = simd.min_f64s(min_z, z);
            check = simd.mul_add_e_f64s(simd.add_f64s(simd.add_f64s(x, y), z), zero, check);
        }
        let mut ok =
            simd.reduce_min_f64s(min_z) > self.min_depth && !simd.reduce_sum_f64s(check).is_nan();
        let t = xt.len();
        let (yt, zt, oxt, oyt, ozt) = (
            &yt[..t],
            &zt[..t],
            &mut oxt[..t],
            &mut oyt[..t],
            &mut ozt[..t],
        );
        for i in 0..t {
            let [x, y, z] = euler_terms(Scalar, &self.tv, [xt[i], yt[i], zt[i]]);
            (oxt[i], oyt[i], ozt[i]) = (x, y, z);
            ok &= z > self.min_depth && x.is_finite() && y.is_finite() && z.is_finite();
        }
        ok
    }
}

/// Eqs (4)(5) of the paper over features stored as x / y / Z arrays: one
/// Euler step of length `tau` under the camera twist `c_v` (camera frame,
/// target static),
///
/// `s_i <- s_i + tau L_s(s_i, Z_i) c_v`, `Z_i <- Z_i + tau L_Z(s_i, Z_i) c_v`
///
/// (eqs (3), (7)), written into `out`. Returns `Ok(true)` when every new depth
/// is above `min_depth` and every output finite; `Ok(false)` otherwise (the
/// outputs are written and the caller locates the feature).
///
/// ```
/// use vs_geom::kernels::{Xyz, XyzMut, interaction::euler_step};
/// use vs_geom::{ImagePoint, Twist, point_interaction, depth_interaction};
/// let (x, y, z) = ([0.1, -0.2], [0.0, 0.05], [1.0, 1.5]);
/// let c_v = Twist::new([0.0, 0.01, 0.1], [0.02, 0.0, -0.1]);
/// let (mut ox, mut oy, mut oz) = ([0.0; 2], [0.0; 2], [0.0; 2]);
/// let out = XyzMut::new([&mut ox, &mut oy, &mut oz])?;
/// assert!(euler_step(Xyz::new([&x, &y, &z])?, &c_v, 0.01, out, 1e-6)?);
/// // the same as the interaction matrices of feature 1
/// let s = ImagePoint::new(x[1], y[1]);
/// let ds = point_interaction(&s, z[1]) * c_v.to_vector6() * 0.01;
/// let dz = depth_interaction(&s, z[1]) * c_v.to_vector6() * 0.01;
/// assert!((ox[1] - (x[1] + ds[0])).abs() < 1e-15 && (oz[1] - (z[1] + dz[0])).abs() < 1e-15);
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
///
/// # Errors
///
/// Views of different lengths (`DimensionMismatch`, "outputs").
#[inline]
pub fn euler_step(
    features: Xyz<'_>,
    c_v: &Twist,
    tau: f64,
    out: XyzMut<'_>,
    min_depth: f64,
) -> Result<bool> {
    check_lengths!(features.len(), [("outputs", out.len())])?;
    let v = c_v.to_vector6();
    let tv = [v[0], v[1], v[2], v[3], v[4], v[5]].map(|c| c * tau);
    let op = EulerStep {
        tv,
        features,
        out,
        min_depth,
    };
    Ok(dispatch(features.len(), op))
}

/// The terms of [`transpose_error_product`]: `acc[0..6]` the six sums,
/// `acc[6]` the squared norm, `acc[7]` the running maximum of `|e|`.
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
/// `z` holding `1/Z*`), transposed and applied to
/// `e_i = (x_i - x*_i, y_i - y*_i)`, summed over the features, with the
/// squared and the infinity norms of `e` in the same pass. Non-finite inputs
/// give a non-finite `sum_sq` (the caller's check).
///
/// ```
/// use nalgebra::DMatrix;
/// use vs_geom::kernels::{Xy, Xyz, interaction::transpose_error_product};
/// use vs_geom::{ImagePoint, stack_point_interaction};
/// let (xs, ys, zs) = ([-0.1, 0.1, 0.1], [-0.1, -0.1, 0.1], [0.5, 0.6, 0.7]);
/// let (x, y) = ([-0.09, 0.1, 0.12], [-0.1, -0.08, 0.1]);
/// let izs = zs.map(|z| 1.0 / z);
/// let p = transpose_error_product(Xyz::new([&xs, &ys, &izs])?, Xy::new([&x, &y])?)?;
/// // the same as stacking L* and multiplying
/// let s: Vec<ImagePoint> = (0..3).map(|i| ImagePoint::new(xs[i], ys[i])).collect();
/// let mut l = DMatrix::zeros(6, 6);
/// stack_point_interaction(&s, &zs, &mut l)?;
/// let e = nalgebra::DVector::from_fn(6, |r, _| if r % 2 == 0 { x[r / 2] - xs[r / 2] } else { y[r / 2] - ys[r / 2] });
/// let l_t_e = l.transpose() * &e;
/// assert!((0..6).all(|k| (p.product[k] - l_t_e[k]).abs() < 1e-15));
/// assert!((p.sum_sq - e.norm_squared()).abs() < 1e-18 && (p.max_abs - 0.02).abs() < 1e-15);
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
///
/// # Errors
///
/// Views of different lengths (`DimensionMismatch`, "features").
#[inline]
pub fn transpose_error_product(desired: Xyz<'_>, features: Xy<'_>) -> Result<ErrorProduct> {
    check_lengths!(desired.len(), [("features", features.len())])?;
    let [xs, ys, izs] = desired.arrays();
    let [x, y] = features.arrays();
    let mut k = sum_points(&ErrorTerms, Columns::truncated([xs, ys, izs, x, y]));
    k[0] = -k[0];
    k[1] = -k[1];
    k[4] = -k[4];
    Ok(ErrorProduct::from_lanes(&k))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::ImagePoint;
    use crate::interaction::{depth_interaction, point_interaction, stack_point_interaction};
    use nalgebra::{DMatrix, DVector};
    use proptest::prelude::*;

    proptest! {
        /// The vectorised step equals `s + tau L_s v`, `Z + tau L_Z v` of the
        /// matrices (3)(7) point by point, for counts 0 to 40 (lane groups and
        /// tails): 1e-14 relative (a few roundings, some fused, on values of
        /// order 1).
        #[test]
        fn euler_step_equals_the_interaction_matrices(
            pts in prop::collection::vec((-0.5..0.5f64, -0.5..0.5f64, 0.3..3.0f64), 0..41),
            v in prop::array::uniform6(-1.0..1.0f64), tau in 1e-4..0.1f64) {
            let (x, y, z): (Vec<f64>, Vec<f64>, Vec<f64>) = (
                pts.iter().map(|p| p.0).collect(), pts.iter().map(|p| p.1).collect(), pts.iter().map(|p| p.2).collect());
            let n = pts.len();
            let c_v = Twist::new([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
            let (mut ox, mut oy, mut oz) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let out = XyzMut::new([&mut ox, &mut oy, &mut oz]).expect("n");
            let ok = euler_step(Xyz::new([&x, &y, &z]).expect("n"), &c_v, tau, out, 1e-6).expect("n");
            let tv = c_v.to_vector6() * tau;
            let mut all_valid = true;
            for i in 0..n {
                let s = ImagePoint::new(x[i], y[i]);
                let ds = point_interaction(&s, z[i]) * tv;
                let dz = (depth_interaction(&s, z[i]) * tv)[0];
                let (ex, ey, ez) = (x[i] + ds[0], y[i] + ds[1], z[i] + dz);
                prop_assert!((ox[i] - ex).abs() <= 1e-14 * (1.0 + ex.abs()));
                prop_assert!((oy[i] - ey).abs() <= 1e-14 * (1.0 + ey.abs()));
                prop_assert!((oz[i] - ez).abs() <= 1e-14 * (1.0 + ez.abs()));
                all_valid &= ez > 1e-6;
            }
            prop_assert_eq!(ok, all_valid);
        }

        /// `L*^T e` equals the stacked (3) transposed times `e`, with the
        /// squared and infinity norms of `e`, for every length from 0 to 40;
        /// 1e-13 relative to `|L*| |e|` (sums of at most 40 products of terms
        /// of order 10, reordered by the lanes).
        #[test]
        fn transpose_product_equals_the_stacked_product(pts in prop::collection::vec((-0.5..0.5f64, -0.5..0.5f64, 0.2..3.0f64, -0.1..0.1f64, -0.1..0.1f64), 0..41)) {
            let col = |k: usize| -> Vec<f64> { pts.iter().map(|p| [p.0, p.1, p.2, p.3, p.4][k]).collect() };
            let (xs, ys, zs) = (col(0), col(1), col(2));
            let izs: Vec<f64> = zs.iter().map(|z| 1.0 / z).collect();
            let x: Vec<f64> = xs.iter().zip(col(3)).map(|(a, e)| a + e).collect();
            let y: Vec<f64> = ys.iter().zip(col(4)).map(|(a, e)| a + e).collect();
            let p = transpose_error_product(Xyz::new([&xs, &ys, &izs]).expect("n"), Xy::new([&x, &y]).expect("n")).expect("n");
            let n = pts.len();
            if n == 0 {
                prop_assert!(p.product.iter().all(|v| v.abs() <= 0.0) && p.sum_sq <= 0.0 && p.max_abs <= 0.0);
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
                prop_assert!((p.product[k] - l_t_e[k]).abs() <= 1e-13 * scale);
            }
            prop_assert!((p.sum_sq - e.norm_squared()).abs() <= 1e-13 * e.norm_squared().max(1e-300));
            let amax = e.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            prop_assert!((p.max_abs - amax).abs() <= 1e-16);
        }
    }

    /// A depth that crosses `min_depth`, or a NaN, in a lane group or in the
    /// tail, is reported (`Ok(false)`).
    #[test]
    fn euler_step_reports_invalid_outputs() {
        for n in [3, 4, 9, 17] {
            for bad in [0, n - 1] {
                let (x, y) = (vec![0.0; n], vec![0.0; n]);
                let mut z = vec![1.0; n];
                z[bad] = 1e-7;
                let (mut ox, mut oy, mut oz) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                let c_v = Twist::new([0.0; 3], [0.0; 3]);
                let features = Xyz::new([&x, &y, &z]).expect("n");
                let out = XyzMut::new([&mut ox, &mut oy, &mut oz]).expect("n");
                assert_eq!(euler_step(features, &c_v, 0.01, out, 1e-6), Ok(false));
                z[bad] = f64::NAN;
                let features = Xyz::new([&x, &y, &z]).expect("n");
                let out = XyzMut::new([&mut ox, &mut oy, &mut oz]).expect("n");
                assert_eq!(euler_step(features, &c_v, 0.01, out, 1e-6), Ok(false));
            }
        }
        let (a, mut b) = ([1.0; 3], [[0.0; 2]; 3]);
        let [b0, b1, b2] = &mut b;
        let out = XyzMut::new([b0, b1, b2]).expect("n");
        let c_v = Twist::new([0.0; 3], [0.0; 3]);
        assert!(euler_step(Xyz::new([&a, &a, &a]).expect("n"), &c_v, 0.01, out, 1e-6).is_err());
        assert!(
            transpose_error_product(
                Xyz::new([&a, &a, &a]).expect("n"),
                Xy::new([&a[..2], &a[..2]]).expect("n")
            )
            .is_err()
        );
    }
}
