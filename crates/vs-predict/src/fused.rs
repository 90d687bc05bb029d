//! The estimator's fused passes over the features, built on vs-geom's public
//! kernels ([`vs_geom::kernels`]): the Euler step (4)(5) of every feature with
//! its depth check, and the normal equations of the Gauss-Newton step (10)
//! with their 6 x 6 solve under one instruction set.

use vs_geom::kernels::interaction::euler_terms;
use vs_geom::kernels::normal_equations::NormalSums;
use vs_geom::kernels::pulp::{Scalar, Simd, WithSimd};
use vs_geom::kernels::{Xy, Xyz, XyzMut, dispatch};
use vs_geom::{GeomError, IllConditioned, NormalEquations};

/// Eqs (4)(5) over x / y / Z arrays: one Euler step
/// `s += L_s(s, Z) (tau v)`, `Z += L_Z(s, Z) (tau v)` (the twist `tv` already
/// scaled by `tau`) from [`euler_terms`], with the depth and finiteness check
/// of the projection.
struct EulerStep<'a> {
    tv: [f64; 6],
    features: Xyz<'a>,
    out: XyzMut<'a>,
    min_depth: f64,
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

/// Eqs (4)(5) of the paper over the features `(x_i, y_i, Z_i)`: one Euler
/// step of length `tau` under the camera twist `c_v = (v, w)` (camera frame,
/// target static),
///
/// `s_i <- s_i + tau L_s(s_i, Z_i) c_v`, `Z_i <- Z_i + tau L_Z(s_i, Z_i) c_v`
///
/// (eqs (3), (7)), written into `out`, vectorised. Returns `Ok(true)` when
/// every new depth is above `min_depth` and every output finite; `Ok(false)`
/// otherwise (the outputs are written and the caller locates the feature).
///
/// # Errors
///
/// Views of different lengths (`DimensionMismatch`, "outputs").
#[inline]
pub(crate) fn euler_step(
    features: Xyz<'_>,
    c_v: &[f64; 6],
    tau: f64,
    out: XyzMut<'_>,
    min_depth: f64,
) -> Result<bool, GeomError> {
    if out.len() != features.len() {
        return Err(GeomError::DimensionMismatch {
            what: "outputs",
            expected: features.len(),
            got: out.len(),
        });
    }
    let op = EulerStep {
        tv: c_v.map(|c| c * tau),
        features,
        out,
        min_depth,
    };
    Ok(dispatch(features.len(), op))
}

/// What [`solve_measured`] returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MeasuredSolve {
    /// The normal equations of the points.
    #[cfg_attr(not(test), allow(dead_code))]
    pub normal_equations: NormalEquations,
    /// `sum_i |s_i - (x_i, y_i)|^2`, the squared norm of the residual.
    pub sum_sq: f64,
    /// Their solution, or why [`NormalEquations::try_solve`] refused it.
    pub solution: Result<nalgebra::Vector6<f64>, IllConditioned>,
}

/// The kernel of [`solve_measured`]: the sums, then the system and its
/// solve, under one instruction set.
struct SolveMeasured<'a> {
    sums: NormalSums<'a, true, true>,
    min_pivot_ratio: f64,
}

impl WithSimd for SolveMeasured<'_> {
    type Output = MeasuredSolve;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> MeasuredSolve {
        let sums = self.sums.with_simd(simd);
        let normal_equations = NormalEquations::from_point_sums(&sums);
        MeasuredSolve {
            normal_equations,
            sum_sq: sums.sum_sq,
            solution: normal_equations.try_solve(self.min_pivot_ratio),
        }
    }
}

/// The normal equations of eq (10) for measured points: the model's features
/// `(x_i, y_i)` at inverse depths `1/Z_i` (the `points` view, its `z` holding
/// `1/Z_i`), where eq (3) is evaluated, and the measurements `(sx_i, sy_i)`
/// (residual `e_i = s_i - (x_i, y_i)`), and their solution by
/// [`NormalEquations::try_solve`], in one vectorised call. The sums go from
/// the vector kernel to the 6 x 6 solve without a round trip through memory,
/// and the solve is compiled for the same instruction set as the kernel.
///
/// # Errors
///
/// Views of different lengths (`DimensionMismatch`). A refused solve is not
/// an error: it is in [`MeasuredSolve::solution`].
#[inline]
pub(crate) fn solve_measured(
    points: Xyz<'_>,
    measurements: Xy<'_>,
    min_pivot_ratio: f64,
) -> Result<MeasuredSolve, GeomError> {
    let sums = NormalSums::measured_inv_depth(points, measurements)?;
    Ok(dispatch(
        points.len(),
        SolveMeasured {
            sums,
            min_pivot_ratio,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use vs_geom::kernels::reduce::residual_sum_sq;
    use vs_geom::{ImagePoint, depth_interaction, point_interaction};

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
            let (mut ox, mut oy, mut oz) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let out = XyzMut::new([&mut ox, &mut oy, &mut oz]).expect("n");
            let ok = euler_step(Xyz::new([&x, &y, &z]).expect("n"), &v, tau, out, 1e-6).expect("n");
            let tv = nalgebra::Vector6::from(v) * tau;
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

        /// The fused solve equals the separate accumulation
        /// (`add_measured_points`) and its solve, with the residual's squared
        /// norm (1e-15 relative for the sums: `1/Z` given instead of divided,
        /// the same sums otherwise; 1e-12 relative for `residual_sum_sq`, the
        /// same squares summed in another order).
        #[test]
        fn fused_solve_equals_the_separate_one(pts in prop::collection::vec((-0.5..0.5f64, -0.5..0.5f64, 0.2..3.0f64, -0.1..0.1f64, -0.1..0.1f64), 0..23)) {
            let col = |k: usize| -> Vec<f64> {
                pts.iter().map(|p| [p.0, p.1, p.2, p.3, p.4][k]).collect()
            };
            let (x, y, z) = (col(0), col(1), col(2));
            let sx: Vec<f64> = x.iter().zip(col(3)).map(|(a, e)| a + e).collect();
            let sy: Vec<f64> = y.iter().zip(col(4)).map(|(a, e)| a + e).collect();
            let mut a = NormalEquations::new();
            let sq = a.add_measured_points(&x, &y, &z, &sx, &sy).expect("sizes");
            let iz: Vec<f64> = z.iter().map(|z| 1.0 / z).collect();
            let meas = Xy::new([&sx, &sy]).expect("n");
            let step = solve_measured(Xyz::new([&x, &y, &iz]).expect("n"), meas, 1e-8).expect("sizes");
            let scale = a.jtj().norm().max(1e-300);
            prop_assert!((step.sum_sq - sq).abs() <= 1e-15 * sq.max(1e-300));
            prop_assert!((step.normal_equations.jtj() - a.jtj()).norm() <= 1e-15 * scale);
            prop_assert!((step.normal_equations.jte() - a.jte()).norm() <= 1e-15 * (a.jte().norm() + 1e-300));
            prop_assert_eq!(step.solution.is_ok(), a.try_solve(1e-8).is_ok());
            if let (Ok(p), Ok(q)) = (step.solution, a.try_solve(1e-8)) {
                prop_assert!((p - q).norm() <= 1e-9 * (q.norm() + 1e-12));
            }
            let sq2 = residual_sum_sq(Xy::new([&x, &y]).expect("n"), meas).expect("n");
            prop_assert!((sq2 - sq).abs() <= 1e-12 * sq.max(1e-300));
        }
    }

    /// A depth that crosses `min_depth`, or a NaN, in a lane group or in the
    /// tail, is reported (`Ok(false)`); views of different lengths are errors.
    #[test]
    fn euler_step_reports_invalid_outputs() {
        for n in [3, 4, 9, 17] {
            for bad in [0, n - 1] {
                let (x, y) = (vec![0.0; n], vec![0.0; n]);
                let mut z = vec![1.0; n];
                z[bad] = 1e-7;
                let (mut ox, mut oy, mut oz) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                let features = Xyz::new([&x, &y, &z]).expect("n");
                let out = XyzMut::new([&mut ox, &mut oy, &mut oz]).expect("n");
                assert_eq!(euler_step(features, &[0.0; 6], 0.01, out, 1e-6), Ok(false));
                z[bad] = f64::NAN;
                let features = Xyz::new([&x, &y, &z]).expect("n");
                let out = XyzMut::new([&mut ox, &mut oy, &mut oz]).expect("n");
                assert_eq!(euler_step(features, &[0.0; 6], 0.01, out, 1e-6), Ok(false));
            }
        }
        let (a, mut b) = ([1.0; 3], [[0.0; 2]; 3]);
        let [b0, b1, b2] = &mut b;
        let out = XyzMut::new([b0, b1, b2]).expect("n");
        let three = Xyz::new([&a, &a, &a]).expect("n");
        assert!(euler_step(three, &[0.0; 6], 0.01, out, 1e-6).is_err());
        let e = solve_measured(three, Xy::new([&a[..2], &a[..2]]).expect("n"), 1e-8).unwrap_err();
        assert!(matches!(e, GeomError::DimensionMismatch { .. }), "{e}");
    }
}
