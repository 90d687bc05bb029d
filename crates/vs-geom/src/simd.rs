//! The vectorised kernels of the per-frame path, over points stored as separate
//! x / y / z arrays: the projection (1)(2) through one rotation matrix, and the
//! accumulation of the normal equations of eq (3).
//!
//! Written once over [`pulp::Simd`] and dispatched at run time by
//! [`dispatch`]: AVX-512 (8 lanes of f64) from [`WIDE_FROM`] points on x86-64
//! machines that have it, AVX2 + FMA (4 lanes) below that or on machines
//! without AVX-512, plain scalar code otherwise. The last `N mod lanes` points
//! go through the same generic code instantiated for [`pulp::Scalar`], so the
//! formulas are written once.

use pulp::{Arch, Scalar, Simd, WithSimd};

/// From this many points the 8-lane kernels are used (below, a kernel of 8
/// lanes would send every point of a small target through the scalar tail).
pub(crate) const WIDE_FROM: usize = 16;

/// Runs `op` with the widest vector unit worth using for `n` points.
#[inline]
pub(crate) fn dispatch<Op: WithSimd>(n: usize, op: Op) -> Op::Output {
    #[cfg(target_arch = "x86_64")]
    if n < WIDE_FROM {
        if let Some(v3) = pulp::x86::V3::try_new() {
            return Simd::vectorize(v3, op);
        }
    }
    let _ = n;
    Arch::new().dispatch(op)
}

/// Number of sums accumulated per point by [`normal_sums`] (see
/// [`point_terms`] for their meaning).
pub(crate) const N_SUMS: usize = 23;

/// The distinct per-point terms of `L_i^T L_i` and `L_i^T e_i` for the two rows
/// of eq (3), `[a, 0, b, xy, d, y]` and `[0, a, c, f, -xy, -x]` with
/// `a = -1/Z`, `b = x/Z`, `c = y/Z`, `d = -(1 + x^2)`, `f = 1 + y^2`, added to
/// `acc`. Entries that are copies of others, or zero, by the structure of (3)
/// are not computed: `(1,1) = (0,0)`, `(1,4) = -(0,3)`, `(2,5) = b y - c x = 0`,
/// `(3,5) = xy y - f x = -x`, `(4,5) = d y + xy x = -y`,
/// `(5,5) = x^2 + y^2`, `(2,2) = b^2 + c^2 = a^2 (x^2 + y^2)`.
///
/// Order: `[aa, ab, a xy, a d, a y, a c, a f, a x, a^2 r2, b xy + c f,
/// b d - c xy, xy^2 + f^2, xy (d - f), x, d^2 + xy^2, y, r2,
/// a ex, a ey, b ex + c ey, xy ex + f ey, d ex - xy ey, y ex - x ey]`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn point_terms<S: Simd>(
    simd: S,
    acc: &mut [S::f64s; N_SUMS],
    x: S::f64s,
    y: S::f64s,
    iz: S::f64s,
    ex: S::f64s,
    ey: S::f64s,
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

/// The normal-equation sums over points; with `MEASURED` the last two arrays
/// are measurements `s` and the residuals `s - (x, y)` are formed on the fly
/// (and their squared sum returned as sum number [`N_SUMS`]).
pub(crate) struct NormalSums<'a, const MEASURED: bool, const INV: bool> {
    pub(crate) x: &'a [f64],
    pub(crate) y: &'a [f64],
    pub(crate) z: &'a [f64],
    pub(crate) ex: &'a [f64],
    pub(crate) ey: &'a [f64],
}

impl<const MEASURED: bool, const INV: bool> WithSimd for NormalSums<'_, MEASURED, INV> {
    type Output = [f64; N_SUMS + 1];

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> Self::Output {
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        fn step<S: Simd, const MEASURED: bool, const INV: bool>(
            simd: S,
            acc: &mut [S::f64s; N_SUMS],
            sq: &mut S::f64s,
            x: S::f64s,
            y: S::f64s,
            z: S::f64s,
            e1: S::f64s,
            e2: S::f64s,
        ) {
            let (ex, ey) = if MEASURED {
                let (ex, ey) = (simd.sub_f64s(e1, x), simd.sub_f64s(e2, y));
                *sq = simd.mul_add_e_f64s(ex, ex, simd.mul_add_e_f64s(ey, ey, *sq));
                (ex, ey)
            } else {
                (e1, e2)
            };
            let iz = if INV {
                z
            } else {
                simd.div_f64s(simd.splat_f64s(1.0), z)
            };
            point_terms(simd, acc, x, y, iz, ex, ey);
        }
        let (xh, xt) = S::as_simd_f64s(self.x);
        let (yh, yt) = S::as_simd_f64s(self.y);
        let (zh, zt) = S::as_simd_f64s(self.z);
        let (exh, ext) = S::as_simd_f64s(self.ex);
        let (eyh, eyt) = S::as_simd_f64s(self.ey);
        let mut acc = [simd.splat_f64s(0.0); N_SUMS];
        let mut sq = simd.splat_f64s(0.0);
        for ((((&x, &y), &z), &ex), &ey) in xh.iter().zip(yh).zip(zh).zip(exh).zip(eyh) {
            step::<S, MEASURED, INV>(simd, &mut acc, &mut sq, x, y, z, ex, ey);
        }
        // the lane sums, then the scalar tail added to them (nothing to add
        // when the points fill the lanes)
        let mut sums = acc.map(|v| simd.reduce_sum_f64s(v));
        let mut sum_sq = simd.reduce_sum_f64s(sq);
        for ((((&x, &y), &z), &ex), &ey) in xt.iter().zip(yt).zip(zt).zip(ext).zip(eyt) {
            step::<Scalar, MEASURED, INV>(Scalar, &mut sums, &mut sum_sq, x, y, z, ex, ey);
        }
        let mut out = [0.0; N_SUMS + 1];
        out[..N_SUMS].copy_from_slice(&sums);
        out[N_SUMS] = sum_sq;
        out
    }
}

/// The sums of [`point_terms`] over the points `(x_i, y_i)` at depths `z_i`
/// (or, with `inverse_depth`, at inverse depths `z_i = 1/Z_i`: no division)
/// with residuals `(ex_i, ey_i)`, or, with `measured`, with residuals
/// `(ex_i - x_i, ey_i - y_i)` (then the last entry is the sum of their squares;
/// 0 otherwise). The slices must have one length (checked by the caller;
/// extra entries of longer slices are ignored).
pub(crate) fn normal_sums(
    x: &[f64],
    y: &[f64],
    z: &[f64],
    ex: &[f64],
    ey: &[f64],
    measured: bool,
    inverse_depth: bool,
) -> [f64; N_SUMS + 1] {
    let n = x.len();
    match (measured, inverse_depth) {
        (true, false) => dispatch(n, NormalSums::<true, false> { x, y, z, ex, ey }),
        (false, false) => dispatch(n, NormalSums::<false, false> { x, y, z, ex, ey }),
        (true, true) => dispatch(n, NormalSums::<true, true> { x, y, z, ex, ey }),
        (false, true) => dispatch(n, NormalSums::<false, true> { x, y, z, ex, ey }),
    }
}

struct SumSq<'a> {
    x: &'a [f64],
    y: &'a [f64],
    sx: &'a [f64],
    sy: &'a [f64],
}

impl WithSimd for SumSq<'_> {
    type Output = f64;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> f64 {
        let (xh, xt) = S::as_simd_f64s(self.x);
        let (yh, yt) = S::as_simd_f64s(self.y);
        let (sxh, sxt) = S::as_simd_f64s(self.sx);
        let (syh, syt) = S::as_simd_f64s(self.sy);
        let mut acc = simd.splat_f64s(0.0);
        for (((&x, &y), &sx), &sy) in xh.iter().zip(yh).zip(sxh).zip(syh) {
            let (ex, ey) = (simd.sub_f64s(sx, x), simd.sub_f64s(sy, y));
            acc = simd.mul_add_e_f64s(ex, ex, simd.mul_add_e_f64s(ey, ey, acc));
        }
        let mut tail = 0.0;
        for (((&x, &y), &sx), &sy) in xt.iter().zip(yt).zip(sxt).zip(syt) {
            let (ex, ey) = (sx - x, sy - y);
            tail += ex * ex + ey * ey;
        }
        simd.reduce_sum_f64s(acc) + tail
    }
}

/// `sum_i (sx_i - x_i)^2 + (sy_i - y_i)^2` (one length, checked by the caller).
pub(crate) fn sum_sq(x: &[f64], y: &[f64], sx: &[f64], sy: &[f64]) -> f64 {
    let op = SumSq { x, y, sx, sy };
    if x.len() < SUM_SQ_KERNEL_FROM {
        // a few points: the scalar form inlined in the caller costs less than
        // the vectorised kernel's call and reduction
        return op.with_simd(Scalar);
    }
    dispatch(x.len(), op)
}

/// From this many points [`sum_sq`] runs the vectorised kernel.
const SUM_SQ_KERNEL_FROM: usize = 8;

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
/// the rounding of the last step: within 2 ulp of `1/Z`). The divider of this
/// machine class takes 16 cycles per 8 lanes; this takes 5 instructions
/// that pipeline.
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

/// `cP = R oP + t` and `s = (X/Z, Y/Z)` for one lane group, with `Z` and
/// `1/Z`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn project_terms<S: Simd, R: Reciprocal<S>>(
    simd: S,
    recip: R,
    r: &[S::f64s; 9],
    t: &[S::f64s; 3],
    ox: S::f64s,
    oy: S::f64s,
    oz: S::f64s,
) -> (S::f64s, S::f64s, S::f64s, S::f64s) {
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
    (simd.mul_f64s(cx, iz), simd.mul_f64s(cy, iz), cz, iz)
}

struct Project<'a, const INV: bool, const RES: bool, const XY: bool> {
    r: [f64; 9],
    t: [f64; 3],
    ox: &'a [f64],
    oy: &'a [f64],
    oz: &'a [f64],
    /// The features (written with `XY`; same length as `sz`).
    sx: &'a mut [f64],
    sy: &'a mut [f64],
    sz: &'a mut [f64],
    /// `1/Z` of every point (written with `INV`; same length as `sz`).
    siz: &'a mut [f64],
    /// Measurements `(mx_i, my_i)` (read with `RES`): the sum of
    /// `|m_i - s_i|^2` is returned.
    mx: &'a [f64],
    my: &'a [f64],
    min_depth: f64,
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
    /// divides).
    #[inline(always)]
    fn run<S: Simd, R: Reciprocal<S>>(self, simd: S, recip: R) -> (bool, f64) {
        let r = self.r.map(|v| simd.splat_f64s(v));
        let t = self.t.map(|v| simd.splat_f64s(v));
        let (oxh, oxt) = S::as_simd_f64s(self.ox);
        let (oyh, oyt) = S::as_simd_f64s(self.oy);
        let (ozh, ozt) = S::as_simd_f64s(self.oz);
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
            let (x, y, z, iz) = project_terms(simd, recip, &r, &t, oxh[i], oyh[i], ozh[i]);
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
            simd.reduce_min_f64s(min_z) > self.min_depth && !simd.reduce_sum_f64s(check).is_nan();
        let mut sq = if RES { simd.reduce_sum_f64s(sq) } else { 0.0 };
        let (rs, ts) = (self.r, self.t);
        for i in 0..oxt.len() {
            let (x, y, z, iz) = project_terms(Scalar, Divide, &rs, &ts, oxt[i], oyt[i], ozt[i]);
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
            ok &= z > self.min_depth && x.is_finite() && y.is_finite() && z.is_finite();
        }
        (ok, sq)
    }
}

/// Projects the points `(ox_i, oy_i, oz_i)` through `cP = R oP + t` (`r` row
/// major) into `(sx_i, sy_i) = (X/Z, Y/Z)` (unless `store_xy` is false, with
/// `meas` given and no `siz`: then `sx`, `sy` may be empty) and `sz_i = Z`,
/// and, when given,
/// `siz_i = 1/Z` (the reciprocal the projection computes anyway) and the sum
/// of `|m_i - s_i|^2` over measurements `m = (mx, my)` (0 without). Returns
/// whether every depth is above `min_depth` and every output finite (if not,
/// the outputs are written but the caller must locate the offending point),
/// and the sum. The slices must have one length (checked by the caller).
#[allow(clippy::too_many_arguments)]
pub(crate) fn project(
    r: [f64; 9],
    t: [f64; 3],
    ox: &[f64],
    oy: &[f64],
    oz: &[f64],
    sx: &mut [f64],
    sy: &mut [f64],
    sz: &mut [f64],
    siz: Option<&mut [f64]>,
    meas: Option<(&[f64], &[f64])>,
    store_xy: bool,
    min_depth: f64,
) -> (bool, f64) {
    let n = ox.len();
    #[cfg(target_arch = "x86_64")]
    let v4 = if n >= WIDE_FROM {
        pulp::x86::V4::try_new()
    } else {
        None
    };
    macro_rules! run {
        ($inv:literal, $res:literal, $xy:literal, $siz:expr, $mx:expr, $my:expr) => {{
            let op = Project::<$inv, $res, $xy> {
                r,
                t,
                ox,
                oy,
                oz,
                sx,
                sy,
                sz,
                siz: $siz,
                mx: $mx,
                my: $my,
                min_depth,
            };
            #[cfg(target_arch = "x86_64")]
            if let Some(v4) = v4 {
                return Simd::vectorize(v4, ProjectV4 { v4, op });
            }
            dispatch(n, op)
        }};
    }
    match (siz, meas, store_xy) {
        (None, Some((mx, my)), false) => run!(false, true, false, &mut [], mx, my),
        (None, None, _) => run!(false, false, true, &mut [], &[], &[]),
        (Some(siz), None, _) => run!(true, false, true, siz, &[], &[]),
        (None, Some((mx, my)), true) => run!(false, true, true, &mut [], mx, my),
        (Some(siz), Some((mx, my)), _) => run!(true, true, true, siz, mx, my),
    }
}

/// The sums of the control law with a constant interaction matrix: over the
/// features `(x_i, y_i)` and the desired ones `(xs_i, ys_i)` at inverse depths
/// `izs_i`, with `e_i = (x_i - xs_i, y_i - ys_i)`, the six entries of
/// `L*^T e = sum_i L*_i^T e_i` (eq (3) at `s*`, rows `[a, 0, b, xy, d, y]` and
/// `[0, a, c, f, -xy, -x]` of [`point_terms`]), then `sum_i |e_i|^2` and
/// `max_i |e_i|_inf`.
struct ErrorSums<'a> {
    xs: &'a [f64],
    ys: &'a [f64],
    izs: &'a [f64],
    x: &'a [f64],
    y: &'a [f64],
}

/// One lane group of [`ErrorSums`]: `acc[0..6]` the six sums, `acc[6]` the
/// squared norm, `acc[7]` the running maximum of `|e|`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn error_terms<S: Simd>(
    simd: S,
    acc: &mut [S::f64s; 8],
    xs: S::f64s,
    ys: S::f64s,
    iz: S::f64s,
    x: S::f64s,
    y: S::f64s,
) {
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

impl WithSimd for ErrorSums<'_> {
    type Output = [f64; 8];

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> [f64; 8] {
        let (xsh, xst) = S::as_simd_f64s(self.xs);
        let (ysh, yst) = S::as_simd_f64s(self.ys);
        let (izh, izt) = S::as_simd_f64s(self.izs);
        let (xh, xt) = S::as_simd_f64s(self.x);
        let (yh, yt) = S::as_simd_f64s(self.y);
        let mut acc = [simd.splat_f64s(0.0); 8];
        for ((((&xs, &ys), &iz), &x), &y) in xsh.iter().zip(ysh).zip(izh).zip(xh).zip(yh) {
            error_terms(simd, &mut acc, xs, ys, iz, x, y);
        }
        let mut tail = [0.0; 8];
        for ((((&xs, &ys), &iz), &x), &y) in xst.iter().zip(yst).zip(izt).zip(xt).zip(yt) {
            error_terms(Scalar, &mut tail, xs, ys, iz, x, y);
        }
        let mut out = [0.0; 8];
        for k in 0..7 {
            out[k] = simd.reduce_sum_f64s(acc[k]) + tail[k];
        }
        out[0] = -out[0];
        out[1] = -out[1];
        out[4] = -out[4];
        out[7] = simd.reduce_max_f64s(acc[7]).max(tail[7]);
        out
    }
}

/// See [`ErrorSums`]; the five slices must have one length (checked by the
/// caller).
pub(crate) fn error_sums(xs: &[f64], ys: &[f64], izs: &[f64], x: &[f64], y: &[f64]) -> [f64; 8] {
    dispatch(xs.len(), ErrorSums { xs, ys, izs, x, y })
}

/// Entries per feature of the column pairs read by [`ColumnProduct`]: the
/// column of `e_ix` padded from 6 to 8 entries, then that of `e_iy`.
pub(crate) const COLUMN_PAIR: usize = 16;

/// `K e` for a `6 x 2N` matrix `K` given by its column pairs (see
/// [`COLUMN_PAIR`]), with `e_i = (x_i - xs_i, y_i - ys_i)`, then `|e|^2` and
/// `|e|_inf`: per feature, the 8-entry columns times the splatted `e_ix`,
/// `e_iy`, added in vector registers (two lane groups of 4, one of 8).
struct ColumnProduct<'a> {
    columns: &'a [[f64; COLUMN_PAIR]],
    xs: &'a [f64],
    ys: &'a [f64],
    x: &'a [f64],
    y: &'a [f64],
}

impl WithSimd for ColumnProduct<'_> {
    type Output = [f64; 8];

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> [f64; 8] {
        let mut q = [0.0; 8];
        let (mut sum_sq, mut max_abs) = (0.0_f64, 0.0_f64);
        {
            let (qh, qt) = S::as_mut_simd_f64s(&mut q);
            let features = self.x.iter().zip(self.y).zip(self.xs).zip(self.ys);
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

/// See [`ColumnProduct`]; the slices must have one length (checked by the
/// caller).
pub(crate) fn column_product(
    columns: &[[f64; COLUMN_PAIR]],
    xs: &[f64],
    ys: &[f64],
    x: &[f64],
    y: &[f64],
) -> [f64; 8] {
    dispatch(
        xs.len(),
        ColumnProduct {
            columns,
            xs,
            ys,
            x,
            y,
        },
    )
}

/// Eqs (4)(5) of the paper over x / y / Z arrays: one Euler step
/// `s += L_s(s, Z) (tau v)`, `Z += L_Z(s, Z) (tau v)` (the twist `tv` already
/// scaled by `tau`), with the depth and finiteness check of [`Project`].
struct EulerStep<'a> {
    tv: [f64; 6],
    x: &'a [f64],
    y: &'a [f64],
    z: &'a [f64],
    ox: &'a mut [f64],
    oy: &'a mut [f64],
    oz: &'a mut [f64],
    min_depth: f64,
}

/// One lane group of [`EulerStep`]: the step (4)(5) written out.
#[inline(always)]
fn euler_terms<S: Simd>(
    simd: S,
    tv: &[S::f64s; 6],
    x: S::f64s,
    y: S::f64s,
    z: S::f64s,
) -> (S::f64s, S::f64s, S::f64s) {
    let fma = |p: S::f64s, q: S::f64s, r: S::f64s| simd.mul_add_e_f64s(p, q, r);
    let one = simd.splat_f64s(1.0);
    let [vx, vy, vz, wx, wy, wz] = *tv;
    let iz = simd.div_f64s(one, z);
    let xy = simd.mul_f64s(x, y);
    // dx = (x vz - vx) / Z + xy wx - (1 + x^2) wy + y wz
    let dx = fma(
        simd.sub_f64s(simd.mul_f64s(x, vz), vx),
        iz,
        fma(
            xy,
            wx,
            fma(y, wz, simd.neg_f64s(simd.mul_f64s(fma(x, x, one), wy))),
        ),
    );
    // dy = (y vz - vy) / Z + (1 + y^2) wx - xy wy - x wz
    let dy = fma(
        simd.sub_f64s(simd.mul_f64s(y, vz), vy),
        iz,
        fma(
            fma(y, y, one),
            wx,
            simd.neg_f64s(fma(xy, wy, simd.mul_f64s(x, wz))),
        ),
    );
    // dZ = -vz + Z (x wy - y wx)
    let dz = fma(
        z,
        simd.sub_f64s(simd.mul_f64s(x, wy), simd.mul_f64s(y, wx)),
        simd.neg_f64s(vz),
    );
    (
        simd.add_f64s(x, dx),
        simd.add_f64s(y, dy),
        simd.add_f64s(z, dz),
    )
}

impl WithSimd for EulerStep<'_> {
    type Output = bool;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> bool {
        let tv = self.tv.map(|v| simd.splat_f64s(v));
        let (xh, xt) = S::as_simd_f64s(self.x);
        let (yh, yt) = S::as_simd_f64s(self.y);
        let (zh, zt) = S::as_simd_f64s(self.z);
        let (oxh, oxt) = S::as_mut_simd_f64s(self.ox);
        let (oyh, oyt) = S::as_mut_simd_f64s(self.oy);
        let (ozh, ozt) = S::as_mut_simd_f64s(self.oz);
        let zero = simd.splat_f64s(0.0);
        let mut min_z = simd.splat_f64s(f64::INFINITY);
        let mut check = zero;
        let h = xh.len();
        let (yh, zh, oxh, oyh, ozh) = (
            &yh[..h],
            &zh[..h],
            &mut oxh[..h],
            &mut oyh[..h],
            &mut ozh[..h],
        );
        for i in 0..h {
            let (x, y, z) = euler_terms(simd, &tv, xh[i], yh[i], zh[i]);
            (oxh[i], oyh[i], ozh[i]) = (x, y, z);
            min_z = simd.min_f64s(min_z, z);
            check = simd.mul_add_e_f64s(simd.add_f64s(simd.add_f64s(x, y), z), zero, check);
        }
        let mut ok =
            simd.reduce_min_f64s(min_z) > self.min_depth && !simd.reduce_sum_f64s(check).is_nan();
        let tvs = self.tv;
        for i in 0..xt.len() {
            let (x, y, z) = euler_terms(Scalar, &tvs, xt[i], yt[i], zt[i]);
            (oxt[i], oyt[i], ozt[i]) = (x, y, z);
            ok &= z > self.min_depth && x.is_finite() && y.is_finite() && z.is_finite();
        }
        ok
    }
}

/// See [`EulerStep`]; the slices must have one length (checked by the caller).
#[allow(clippy::too_many_arguments)]
pub(crate) fn euler_step(
    tv: [f64; 6],
    x: &[f64],
    y: &[f64],
    z: &[f64],
    ox: &mut [f64],
    oy: &mut [f64],
    oz: &mut [f64],
    min_depth: f64,
) -> bool {
    dispatch(
        x.len(),
        EulerStep {
            tv,
            x,
            y,
            z,
            ox,
            oy,
            oz,
            min_depth,
        },
    )
}
