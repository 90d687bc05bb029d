//! Eq (3) over points: the Euler step (4)(5) of features and depths under a
//! camera twist, and its per-point terms for consumers' own loops.

use super::dispatch;
use super::pulp::{Scalar, Simd, WithSimd};
use super::views::{Xyz, XyzMut};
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::ImagePoint;
    use crate::interaction::{depth_interaction, point_interaction};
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
    }
}
