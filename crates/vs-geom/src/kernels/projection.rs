//! Eqs (1)(2) over points: `cP = cRo oP + c t_o`, `s = (X/Z, Y/Z)`, through
//! one rotation matrix, with the depth and finiteness check of every point
//! and, optionally, the residual to measurements in the same pass.

use super::pulp::{Scalar, Simd, WithSimd};
use super::views::{Xy, Xyz, XyzMut};
use super::{WIDE_FROM, dispatch};
use crate::error::{GeomError, Result};
use crate::pose::Pose;

/// A point is "at or behind the camera plane" when its depth is at most this
/// (metres). 1 micrometre: far below any real working distance, far above the
/// depths at which `1/Z` in the interaction matrix overflows the error budget.
pub const MIN_DEPTH: f64 = 1e-6;

/// How a projection kernel forms `1/Z`.
trait Reciprocal<S: Simd>: Copy {
    fn recip(self, simd: S, z: S::f64s) -> S::f64s;
}

/// `1/Z` by division (correctly rounded; any instruction set).
#[derive(Clone, Copy)]
struct Divide;

impl<S: Simd> Reciprocal<S> for Divide {
    #[inline(always)]
    fn recip(self, simd: S, z: S::f64s) -> S::f64s {
        simd.div_f64s(simd.splat_f64s(1.0), z)
    }
}

/// `1/Z` on AVX-512 by the 14-bit reciprocal estimate and two Newton steps
/// `r <- r + r (1 - z r)` (relative error about `2^-14`, then `2^-28`, then
/// the rounding of the last step: within 2 ulp of `1/Z`): fused
/// multiply-adds that pipeline, where the divider does not.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Rcp14Newton;

#[cfg(target_arch = "x86_64")]
impl Reciprocal<pulp::x86::V4> for Rcp14Newton {
    #[inline(always)]
    fn recip(self, simd: pulp::x86::V4, z: pulp::f64x8) -> pulp::f64x8 {
        let one = simd.splat_f64s(1.0);
        let r: pulp::f64x8 = pulp::cast(simd.avx512f._mm512_rcp14_pd(pulp::cast(z)));
        let r = simd.mul_add_e_f64s(r, simd.mul_add_e_f64s(simd.neg_f64s(z), r, one), r);
        simd.mul_add_e_f64s(r, simd.mul_add_e_f64s(simd.neg_f64s(z), r, one), r)
    }
}

/// `cP = R oP + t` and `s = (X/Z, Y/Z)` for one lane group: `[x, y, Z, 1/Z]`.
#[inline(always)]
fn project_terms<S: Simd, R: Reciprocal<S>>(
    simd: S,
    recip: R,
    r: &[S::f64s; 9],
    t: &[S::f64s; 3],
    [ox, oy, oz]: [S::f64s; 3],
) -> [S::f64s; 4] {
    let row = |k: usize| {
        simd.mul_add_e_f64s(
            r[3 * k],
            ox,
            simd.mul_add_e_f64s(
                r[3 * k + 1],
                oy,
                simd.mul_add_e_f64s(r[3 * k + 2], oz, t[k]),
            ),
        )
    };
    let (cx, cy, cz) = (row(0), row(1), row(2));
    let iz = recip.recip(simd, cz);
    [simd.mul_f64s(cx, iz), simd.mul_f64s(cy, iz), cz, iz]
}

/// What [`project`] writes.
#[derive(Debug)]
pub enum ProjectionOut<'a> {
    /// The features `(x_i, y_i) = (X_i/Z_i, Y_i/Z_i)` and the depths `Z_i`.
    Features(XyzMut<'a>),
    /// The features and depths, and the inverse depths `1/Z_i` (the
    /// reciprocal the projection computes anyway).
    FeaturesInvDepth(XyzMut<'a>, &'a mut [f64]),
    /// The depths `Z_i` only.
    Depths(&'a mut [f64]),
}

impl ProjectionOut<'_> {
    fn len(&self) -> usize {
        match self {
            Self::Features(f) => f.len(),
            Self::FeaturesInvDepth(f, iz) => f.len().min(iz.len()),
            Self::Depths(z) => z.len(),
        }
    }
}

/// The kernel: with `XY` the features are stored, with `INV` the inverse
/// depths, with `RES` the residual to `(mx, my)` is summed.
struct Project<'a, const INV: bool, const RES: bool, const XY: bool> {
    r: [f64; 9],
    t: [f64; 3],
    points: Xyz<'a>,
    sx: &'a mut [f64],
    sy: &'a mut [f64],
    sz: &'a mut [f64],
    siz: &'a mut [f64],
    mx: &'a [f64],
    my: &'a [f64],
}

impl<const INV: bool, const RES: bool, const XY: bool> WithSimd for Project<'_, INV, RES, XY> {
    type Output = (bool, f64);

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> (bool, f64) {
        self.run(simd, Divide)
    }
}

/// [`Project`] on AVX-512 with [`Rcp14Newton`] for the lane groups.
#[cfg(target_arch = "x86_64")]
struct ProjectV4<'a, const INV: bool, const RES: bool, const XY: bool> {
    v4: pulp::x86::V4,
    op: Project<'a, INV, RES, XY>,
}

#[cfg(target_arch = "x86_64")]
impl<const INV: bool, const RES: bool, const XY: bool> WithSimd for ProjectV4<'_, INV, RES, XY> {
    type Output = (bool, f64);

    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) -> (bool, f64) {
        // run under the target features of `V4::vectorize`
        self.op.run(self.v4, Rcp14Newton)
    }
}

impl<const INV: bool, const RES: bool, const XY: bool> Project<'_, INV, RES, XY> {
    /// The kernel, with `recip` for the lane groups (the scalar tail
    /// divides). Returns whether every depth is above [`MIN_DEPTH`] and every
    /// output finite, and the residual sum.
    #[inline(always)]
    fn run<S: Simd, R: Reciprocal<S>>(self, simd: S, recip: R) -> (bool, f64) {
        let r = self.r.map(|v| simd.splat_f64s(v));
        let t = self.t.map(|v| simd.splat_f64s(v));
        let ([oxh, oyh, ozh], [oxt, oyt, ozt]) = self.points.split_lanes::<S>();
        let (sxh, sxt) = S::as_mut_simd_f64s(self.sx);
        let (syh, syt) = S::as_mut_simd_f64s(self.sy);
        let (szh, szt) = S::as_mut_simd_f64s(self.sz);
        let (sizh, sizt) = S::as_mut_simd_f64s(self.siz);
        let (mxh, mxt) = S::as_simd_f64s(self.mx);
        let (myh, myt) = S::as_simd_f64s(self.my);
        let zero = simd.splat_f64s(0.0);
        // min of the depths, and 0 * (s_x + s_y + Z) summed: NaN as soon as one
        // value is non-finite (inf * 0 = NaN)
        let mut min_z = simd.splat_f64s(f64::INFINITY);
        let mut check = zero;
        let mut sq = zero;
        let h = oxh.len();
        // one length for every array (checked by the caller): the bounds
        // checks below fold into these
        let (oyh, ozh, szh) = (&oyh[..h], &ozh[..h], &mut szh[..h]);
        // (a closure would not inherit the target features of the dispatch:
        // the loop body is written out, its optional parts decided at compile
        // time)
        for i in 0..h {
            let [x, y, z, iz] = project_terms(simd, recip, &r, &t, [oxh[i], oyh[i], ozh[i]]);
            szh[i] = z;
            if XY {
                (sxh[i], syh[i]) = (x, y);
            }
            if INV {
                sizh[i] = iz;
            }
            if RES {
                let (ex, ey) = (simd.sub_f64s(mxh[i], x), simd.sub_f64s(myh[i], y));
                sq = simd.mul_add_e_f64s(ex, ex, simd.mul_add_e_f64s(ey, ey, sq));
            }
            min_z = simd.min_f64s(min_z, z);
            check = simd.mul_add_e_f64s(simd.add_f64s(simd.add_f64s(x, y), z), zero, check);
        }
        let mut ok =
            simd.reduce_min_f64s(min_z) > MIN_DEPTH && !simd.reduce_sum_f64s(check).is_nan();
        let mut sq = if RES { simd.reduce_sum_f64s(sq) } else { 0.0 };
        let (rs, ts) = (self.r, self.t);
        for i in 0..oxt.len() {
            let [x, y, z, iz] = project_terms(Scalar, Divide, &rs, &ts, [oxt[i], oyt[i], ozt[i]]);
            szt[i] = z;
            if XY {
                (sxt[i], syt[i]) = (x, y);
            }
            if INV {
                sizt[i] = iz;
            }
            if RES {
                let (ex, ey) = (mxt[i] - x, myt[i] - y);
                sq += ex * ex + ey * ey;
            }
            ok &= z > MIN_DEPTH && x.is_finite() && y.is_finite() && z.is_finite();
        }
        (ok, sq)
    }
}

/// Eqs (1)(2) for the object points `o_points` (object frame) seen through
/// `c_m_o`: writes what `out` asks for (features, depths, inverse depths)
/// and returns, with `measurements` given, the squared norm of the residual
/// `sum_i (m_x[i] - x_i)^2 + (m_y[i] - y_i)^2` from the same pass (what a
/// Gauss-Newton step needs after its update), 0 without. Vectorised: 4
/// points per step with AVX2 + FMA, 8 with AVX-512 from [`WIDE_FROM`] points
/// (`1/Z` then by a reciprocal estimate refined to 2 ulp); no allocation.
///
/// ```
/// use vs_geom::kernels::{Xy, Xyz, XyzMut, projection::{ProjectionOut, project}};
/// use vs_geom::Pose;
/// # fn main() -> Result<(), vs_geom::GeomError> {
/// let c_m_o = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0])?;
/// let (ox, oy, oz) = ([0.05, -0.05], [-0.05, 0.05], [0.0, 0.1]);
/// let (mut sx, mut sy, mut z, mut iz) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
/// let (mx, my) = ([0.11, -0.05 / 0.6], [-0.1, 0.05 / 0.6]);
/// let out = ProjectionOut::FeaturesInvDepth(XyzMut::new([&mut sx, &mut sy, &mut z])?, &mut iz);
/// let sq = project(&c_m_o, Xyz::new([&ox, &oy, &oz])?, out, Some(Xy::new([&mx, &my])?))?;
/// assert!((sx[0] - 0.1).abs() < 1e-15 && (z[1] - 0.6).abs() < 1e-15);
/// assert!((iz[1] - 1.0 / 0.6).abs() < 1e-15 && (sq - 1e-4).abs() < 1e-15);
/// # Ok(()) }
/// ```
///
/// # Errors
///
/// Inputs of different lengths (`DimensionMismatch`); the first point (lowest
/// index) at or behind the camera plane (`PointBehindCamera`, depth at most
/// [`MIN_DEPTH`]) or with a non-finite projection (`NonFinite`). On error the
/// outputs are written (entirely) but meaningless.
pub fn project(
    c_m_o: &Pose,
    o_points: Xyz<'_>,
    out: ProjectionOut<'_>,
    measurements: Option<Xy<'_>>,
) -> Result<f64> {
    let n = o_points.len();
    check_lengths!(
        n,
        [
            ("projection outputs", out.len()),
            ("measurements", measurements.map_or(n, |m| m.len())),
        ],
    )?;
    let m = c_m_o.rotation_matrix();
    let t = c_m_o.translation();
    let r = [
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 0)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 0)],
        m[(2, 1)],
        m[(2, 2)],
    ];
    let t = [t.x, t.y, t.z];
    #[cfg(target_arch = "x86_64")]
    let v4 = if n >= WIDE_FROM {
        pulp::x86::V4::try_new()
    } else {
        None
    };
    macro_rules! run {
        ($inv:literal, $res:literal, $xy:literal, $sx:expr, $sy:expr, $sz:expr, $siz:expr, $m:expr) => {{
            let [mx, my] = $m;
            let op = Project::<$inv, $res, $xy> {
                r,
                t,
                points: o_points,
                sx: $sx,
                sy: $sy,
                sz: $sz,
                siz: $siz,
                mx,
                my,
            };
            'run: {
                #[cfg(target_arch = "x86_64")]
                if let Some(v4) = v4 {
                    break 'run Simd::vectorize(v4, ProjectV4 { v4, op });
                }
                dispatch(n, op)
            }
        }};
    }
    let none: [&[f64]; 2] = [&[], &[]];
    let (ok, sq) = match (out, measurements) {
        (ProjectionOut::Depths(z), Some(m)) => {
            run!(false, true, false, &mut [], &mut [], z, &mut [], m.arrays())
        }
        (ProjectionOut::Depths(z), None) => {
            run!(false, false, false, &mut [], &mut [], z, &mut [], none)
        }
        (ProjectionOut::Features(f), None) => {
            let [sx, sy, sz] = f.into_arrays();
            run!(false, false, true, sx, sy, sz, &mut [], none)
        }
        (ProjectionOut::Features(f), Some(m)) => {
            let [sx, sy, sz] = f.into_arrays();
            run!(false, true, true, sx, sy, sz, &mut [], m.arrays())
        }
        (ProjectionOut::FeaturesInvDepth(f, siz), None) => {
            let [sx, sy, sz] = f.into_arrays();
            run!(true, false, true, sx, sy, sz, siz, none)
        }
        (ProjectionOut::FeaturesInvDepth(f, siz), Some(m)) => {
            let [sx, sy, sz] = f.into_arrays();
            run!(true, true, true, sx, sy, sz, siz, m.arrays())
        }
    };
    if ok {
        return Ok(sq);
    }
    Err(first_invalid(&r, &t, o_points))
}

/// The error for the first point at or behind the camera plane or with a
/// non-finite projection (called when the kernel's check failed).
#[cold]
fn first_invalid(r: &[f64; 9], t: &[f64; 3], o: Xyz<'_>) -> GeomError {
    let [ox, oy, oz] = o.arrays();
    for i in 0..o.len() {
        let c_p = [0, 1, 2]
            .map(|k| r[3 * k] * ox[i] + r[3 * k + 1] * oy[i] + r[3 * k + 2] * oz[i] + t[k]);
        if let Some(&value) = c_p.iter().find(|v| !v.is_finite()) {
            return GeomError::NonFinite {
                what: "projected point",
                index: i,
                value,
            };
        }
        if c_p[2] <= MIN_DEPTH {
            return GeomError::PointBehindCamera {
                index: i,
                z: c_p[2],
                min: MIN_DEPTH,
            };
        }
        let (x, y) = (c_p[0] / c_p[2], c_p[1] / c_p[2]);
        if !(x.is_finite() && y.is_finite()) {
            return GeomError::NonFinite {
                what: "projected point",
                index: i,
                value: if x.is_finite() { y } else { x },
            };
        }
    }
    // the kernel's check and this search test the same conditions; a
    // mismatch is reported as the first point rather than as success
    GeomError::NonFinite {
        what: "projected point",
        index: 0,
        value: f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::projection::project_point;
    use nalgebra::Point3;
    use proptest::prelude::*;

    /// The kernel into every output form; returns (features, depths,
    /// inverse depths, residual sums) of the forms that write them.
    #[allow(clippy::type_complexity)]
    fn all_forms(c_m_o: &Pose, o: Xyz<'_>, m: Xy<'_>) -> (Vec<[f64; 3]>, Vec<f64>, [f64; 3]) {
        let n = o.len();
        let (mut sx, mut sy, mut z, mut iz) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let out = ProjectionOut::FeaturesInvDepth(
            XyzMut::new([&mut sx, &mut sy, &mut z]).expect("n"),
            &mut iz,
        );
        let sq_inv = project(c_m_o, o, out, Some(m)).expect("in front");
        let features: Vec<[f64; 3]> = (0..n).map(|i| [sx[i], sy[i], z[i]]).collect();
        let (mut sx2, mut sy2, mut z2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let out = ProjectionOut::Features(XyzMut::new([&mut sx2, &mut sy2, &mut z2]).expect("n"));
        let sq_features = project(c_m_o, o, out, Some(m)).expect("in front");
        let out = ProjectionOut::Features(XyzMut::new([&mut sx2, &mut sy2, &mut z2]).expect("n"));
        let zero = project(c_m_o, o, out, None).expect("in front");
        assert!(zero.abs() <= 0.0);
        let mut z3 = vec![0.0; n];
        let sq_depths =
            project(c_m_o, o, ProjectionOut::Depths(&mut z3), Some(m)).expect("in front");
        for i in 0..n {
            // every form computes the same values
            assert!((sx2[i] - sx[i]).abs() <= 0.0 && (sy2[i] - sy[i]).abs() <= 0.0);
            assert!((z2[i] - z[i]).abs() <= 0.0 && (z3[i] - z[i]).abs() <= 0.0);
        }
        (features, iz, [sq_inv, sq_features, sq_depths])
    }

    proptest! {
        /// Every form equals `project_point` for every point, for counts that
        /// exercise the lane groups and the scalar tail (1e-15 relative: the
        /// same products, fused or not, on values of order 1); `1/Z` within
        /// 2 ulp (the reciprocal estimate of the 8-lane form); the residual
        /// sums within 1e-14 relative of the plain sum.
        #[test]
        fn forms_equal_project_point(x in prop::array::uniform6(-0.5..0.5f64),
                                     pts in prop::collection::vec(prop::array::uniform3(-0.3..0.3f64), 0..41)) {
            let c_m_o = Pose::from_vector6(&[x[0], x[1], 1.5, x[3], x[4], x[5]]).expect("finite");
            let col = |k: usize| -> Vec<f64> { pts.iter().map(|p| p[k]).collect() };
            let (ox, oy, oz) = (col(0), col(1), col(2));
            let n = pts.len();
            let (mx, my): (Vec<f64>, Vec<f64>) = (0..n).map(|i| (0.01 * (i as f64).sin(), -0.02)).unzip();
            let o = Xyz::new([&ox, &oy, &oz]).expect("n");
            let (f, iz, sums) = all_forms(&c_m_o, o, Xy::new([&mx, &my]).expect("n"));
            let mut reference = 0.0;
            for i in 0..n {
                let (s, zi) = project_point(&c_m_o, &Point3::new(ox[i], oy[i], oz[i]), i).expect("in front");
                prop_assert!((f[i][0] - s.x).abs() <= 1e-15 * (1.0 + s.x.abs()));
                prop_assert!((f[i][1] - s.y).abs() <= 1e-15 * (1.0 + s.y.abs()));
                prop_assert!((f[i][2] - zi).abs() <= 1e-15 * zi);
                prop_assert!((iz[i] * zi - 1.0).abs() <= 2.0 * f64::EPSILON);
                reference += (mx[i] - s.x).powi(2) + (my[i] - s.y).powi(2);
            }
            for sq in sums {
                prop_assert!((sq - reference).abs() <= 1e-14 * reference.max(1e-300));
            }
        }

        /// A point behind the camera anywhere (in a lane group or in the tail)
        /// is reported with its index, the first one when there are two.
        #[test]
        fn reports_the_first_point_behind(n in 1usize..35, k in 0usize..35, two in any::<bool>()) {
            let k = k % n;
            let c_m_o = Pose::from_vector6(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]).expect("finite");
            let ox = vec![0.01; n];
            let oy = vec![-0.02; n];
            let mut oz = vec![0.0; n];
            oz[k] = -1.0;
            if two && k + 1 < n {
                oz[k + 1] = -3.0;
            }
            let mut z = vec![0.0; n];
            let e = project(&c_m_o, Xyz::new([&ox, &oy, &oz]).expect("n"), ProjectionOut::Depths(&mut z), None).unwrap_err();
            prop_assert!(matches!(e, GeomError::PointBehindCamera { index, .. } if index == k), "{}", e);
        }
    }

    /// The 8-lane form computes `1/Z` from the 14-bit estimate and two
    /// Newton steps: over 4096 points at depths from 0.05 m to 20 m, `1/Z`
    /// stays within 2 ulp of the division (the bound of the method) and the
    /// features within 1e-15 relative of `project_point` (a few roundings on
    /// values of order 1).
    #[test]
    fn wide_form_matches_the_division() {
        let n = 4096;
        let c_m_o = Pose::from_vector6(&[0.01, -0.02, 0.0, 0.1, -0.2, 0.3]).expect("finite");
        let (mut ox, mut oy, mut oz) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            let u = i as f64 / n as f64;
            // depths spread over 2.6 decades, points spread over the image
            let depth = 0.05 * (400.0_f64).powf(u);
            let c_p = Point3::new(
                0.3 * depth * (7.0 * u).sin(),
                0.2 * depth * (11.0 * u).cos(),
                depth,
            );
            let o_p = c_m_o.inverse_transform_point(&c_p);
            (ox[i], oy[i], oz[i]) = (o_p.x, o_p.y, o_p.z);
        }
        let (mut sx, mut sy, mut z, mut iz) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let out = ProjectionOut::FeaturesInvDepth(
            XyzMut::new([&mut sx, &mut sy, &mut z]).expect("n"),
            &mut iz,
        );
        project(&c_m_o, Xyz::new([&ox, &oy, &oz]).expect("n"), out, None).expect("in front");
        for i in 0..n {
            let exact = 1.0 / z[i];
            assert!(
                (iz[i] - exact).abs() <= 2.0 * f64::EPSILON * exact,
                "{i}: {} vs {exact}",
                iz[i]
            );
            let (s, zi) =
                project_point(&c_m_o, &Point3::new(ox[i], oy[i], oz[i]), i).expect("in front");
            assert!((sx[i] - s.x).abs() <= 1e-15 * (1.0 + s.x.abs()));
            assert!((sy[i] - s.y).abs() <= 1e-15 * (1.0 + s.y.abs()));
            assert!((z[i] - zi).abs() <= 1e-15 * zi);
        }
    }

    #[test]
    fn nan_and_sizes() {
        let c_m_o = Pose::from_vector6(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]).expect("finite");
        let ox = [0.0; 5];
        let mut oy = [0.0; 5];
        let mut z = [0.0; 5];
        for (k, bad) in [(4, f64::NAN), (1, f64::INFINITY)] {
            oy = [0.0; 5];
            oy[k] = bad;
            let o = Xyz::new([&ox, &oy, &ox]).expect("n");
            let e = project(&c_m_o, o, ProjectionOut::Depths(&mut z), None).unwrap_err();
            assert!(
                matches!(e, GeomError::NonFinite { index, .. } if index == k),
                "{e}"
            );
        }
        let o = Xyz::new([&ox, &oy, &ox]).expect("n");
        let e = project(&c_m_o, o, ProjectionOut::Depths(&mut z[..4]), None).unwrap_err();
        assert!(
            matches!(e, GeomError::DimensionMismatch { got: 4, .. }),
            "{e}"
        );
        let m = [0.0; 3];
        let e = project(
            &c_m_o,
            o,
            ProjectionOut::Depths(&mut z),
            Some(Xy::new([&m, &m]).expect("n")),
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                GeomError::DimensionMismatch {
                    what: "measurements",
                    ..
                }
            ),
            "{e}"
        );
    }
}
