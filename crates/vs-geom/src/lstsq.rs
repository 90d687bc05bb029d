//! Least squares on stacked interaction matrices: the fast path by normal
//! equations, with a fall-back to the SVD when the conditioning is poor.
//!
//! For a `2N x 6` matrix `L` and residual `e`, the least-squares solution
//! `x = L^+ e` of a full-rank, well-conditioned `L` is also the solution of the
//! 6 x 6 normal equations `(L^T L) x = L^T e`. [`NormalEquations`] accumulates
//! `L^T L` and `L^T e` point by point without ever storing `L` (cost linear in N,
//! no `2N x 2N` work), and solves them by a square-root-free `L D L^T`
//! factorisation in 3 x 3 blocks ([`crate::ldlt_solve6`]).
//!
//! # When the fast path is refused
//!
//! The factorisation reports its pivots `D_i`. The fast path is taken only when
//! `min D_i > min_pivot_ratio * max D_i` (default [`FAST_PATH_MIN_PIVOT_RATIO`] =
//! 1e-8). Since `min D_i >= lambda_min(L^T L)` and `max D_i <= lambda_max`, a small
//! ratio always flags a badly conditioned `L`; a ratio of 1e-8 corresponds to
//! `cond(L)` around 1e4, where the normal equations still give about 8 correct
//! digits (their error grows as `cond(L)^2 eps`). Otherwise the caller falls back
//! to the SVD ([`LeastSquares::solve`] does it for you).

use crate::camera::ImagePoint;
use crate::error::{GeomError, Result};
use crate::ldlt6::{IllConditioned, PACKED, packed_index, solve_packed};
use crate::pinv::{DEFAULT_RCOND, PinvWorkspace};
use nalgebra::{DMatrix, Matrix6, RowVector6, Vector6};

/// Pivot ratio below which the normal-equation path is refused.
pub const FAST_PATH_MIN_PIVOT_RATIO: f64 = 1e-8;

/// Normal equations `L^T L x = L^T e` accumulated row by row (or point by point,
/// using the structure of eq (3)), for 6 unknowns.
///
/// ```
/// use vs_geom::{ImagePoint, NormalEquations, point_interaction};
/// let mut ne = NormalEquations::new();
/// let pts = [(-0.1, -0.1), (0.1, -0.1), (0.1, 0.1), (-0.1, 0.1)];
/// for (x, y) in pts {
///     ne.add_point(&ImagePoint::new(x, y), 0.5, [0.01, -0.02]);
/// }
/// let delta = ne.solve(vs_geom::FAST_PATH_MIN_PIVOT_RATIO).unwrap();
/// assert_eq!(ne.rows(), 8);
/// assert!(delta.iter().all(|v| v.is_finite()));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalEquations {
    /// `L^T L`, symmetric: its upper triangle row after row, `(r, c)`,
    /// `r <= c`, at `packed_index(c, r)` (the layout the factorisation reads).
    jtj: [f64; PACKED],
    /// `L^T e`.
    jte: [f64; 6],
    rows: usize,
}

impl Default for NormalEquations {
    fn default() -> Self {
        Self::new()
    }
}

impl NormalEquations {
    /// Empty system.
    pub fn new() -> Self {
        Self {
            jtj: [0.0; PACKED],
            jte: [0.0; 6],
            rows: 0,
        }
    }

    /// Resets to the empty system.
    pub fn clear(&mut self) {
        *self = Self::new();
    }

    /// `L^T L`, both triangles.
    pub fn jtj(&self) -> Matrix6<f64> {
        Matrix6::from_fn(|r, c| self.jtj[packed_index(r.max(c), r.min(c))])
    }

    /// `L^T e`.
    pub fn jte(&self) -> Vector6<f64> {
        Vector6::from(self.jte)
    }

    /// Entry `(r, c)`, `r <= c`, of the upper triangle of `L^T L`.
    #[inline(always)]
    fn upper(&mut self, r: usize, c: usize) -> &mut f64 {
        &mut self.jtj[packed_index(c, r)]
    }

    /// Number of rows accumulated.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Adds one row `l` with residual `r`.
    pub fn add_row(&mut self, l: &RowVector6<f64>, r: f64) {
        for i in 0..6 {
            for j in i..6 {
                *self.upper(i, j) += l[i] * l[j];
            }
            self.jte[i] += l[i] * r;
        }
        self.rows += 1;
    }

    /// Adds the two rows of eq (3) for the point `s` at depth `z` with residual
    /// `e = (ex, ey)`, without forming them: the 21 distinct entries of the
    /// rank-2 update are written from `x`, `y`, `1/Z` directly.
    #[inline]
    pub fn add_point(&mut self, s: &ImagePoint, z: f64, e: [f64; 2]) {
        let (x, y) = (s.x, s.y);
        let a = -1.0 / z;
        let b = -x * a; // x/Z
        let c = -y * a; // y/Z
        let xy = x * y;
        let d = -(1.0 + x * x);
        let f = 1.0 + y * y;
        // row 1: [a, 0, b, xy, d, y]; row 2: [0, a, c, f, -xy, -x]
        let aa = a * a;
        *self.upper(0, 0) += aa;
        *self.upper(0, 2) += a * b;
        *self.upper(0, 3) += a * xy;
        *self.upper(0, 4) += a * d;
        *self.upper(0, 5) += a * y;
        *self.upper(1, 1) += aa;
        *self.upper(1, 2) += a * c;
        *self.upper(1, 3) += a * f;
        *self.upper(1, 4) -= a * xy;
        *self.upper(1, 5) -= a * x;
        *self.upper(2, 2) += b * b + c * c;
        *self.upper(2, 3) += b * xy + c * f;
        *self.upper(2, 4) += b * d - c * xy;
        *self.upper(2, 5) += b * y - c * x;
        *self.upper(3, 3) += xy * xy + f * f;
        *self.upper(3, 4) += xy * d - f * xy;
        *self.upper(3, 5) += xy * y - f * x;
        *self.upper(4, 4) += d * d + xy * xy;
        *self.upper(4, 5) += d * y + xy * x;
        *self.upper(5, 5) += y * y + x * x;
        let (ex, ey) = (e[0], e[1]);
        let g = &mut self.jte;
        g[0] += a * ex;
        g[1] += a * ey;
        g[2] += b * ex + c * ey;
        g[3] += xy * ex + f * ey;
        g[4] += d * ex - xy * ey;
        g[5] += y * ex - x * ey;
        self.rows += 2;
    }

    /// Adds the two rows of eq (3) for every point `(x[i], y[i])` at depth
    /// `z[i]` with residual `(ex[i], ey[i])`: the same update as
    /// [`Self::add_point`] point after point, for points stored as separate
    /// arrays, vectorised (the sums of 4 points per step with AVX2 + FMA,
    /// chosen at run time; scalar code otherwise). Entries that the structure
    /// of (3) makes copies of others, or zero, are not summed. No allocation.
    ///
    /// The depths are not checked (a zero or non-finite depth makes the solve
    /// refuse the system: its pivots are then not positive and finite).
    ///
    /// ```
    /// use vs_geom::{ImagePoint, NormalEquations};
    /// let (x, y, z) = ([-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1], [0.5; 4]);
    /// let (ex, ey) = ([0.01; 4], [-0.02; 4]);
    /// let mut batch = NormalEquations::new();
    /// batch.add_points(&x, &y, &z, &ex, &ey).unwrap();
    /// let mut one_by_one = NormalEquations::new();
    /// for i in 0..4 {
    ///     one_by_one.add_point(&ImagePoint::new(x[i], y[i]), z[i], [ex[i], ey[i]]);
    /// }
    /// let (a, b) = (batch.solve(1e-8).unwrap(), one_by_one.solve(1e-8).unwrap());
    /// assert!((a - b).norm() < 1e-12 && batch.rows() == 8);
    /// ```
    ///
    /// # Errors
    ///
    /// Slices of different lengths (`DimensionMismatch`, nothing added).
    pub fn add_points(
        &mut self,
        x: &[f64],
        y: &[f64],
        z: &[f64],
        ex: &[f64],
        ey: &[f64],
    ) -> Result<()> {
        let n = x.len();
        check_lengths!(
            n,
            [
                ("points y", y.len()),
                ("depths", z.len()),
                ("residuals x", ex.len()),
                ("residuals y", ey.len()),
            ],
        )?;
        let k = crate::simd::normal_sums(x, y, z, ex, ey, false, false);
        self.add_sums(&k, n);
        Ok(())
    }

    /// As [`Self::add_points`] with the residuals formed from measurements:
    /// `e_i = (sx[i] - x[i], sy[i] - y[i])`, where `(x[i], y[i])` is the model's
    /// feature (at which eq (3) is evaluated) and `(sx[i], sy[i])` the measured
    /// one. Returns `sum_i |e_i|^2`. One pass over the arrays, vectorised.
    ///
    /// ```
    /// use vs_geom::NormalEquations;
    /// let (x, y, z) = ([-0.1, 0.1, 0.1, -0.1, 0.0], [-0.1, -0.1, 0.1, 0.1, 0.05], [0.5; 5]);
    /// let (sx, sy) = ([-0.09, 0.11, 0.11, -0.09, 0.01], [-0.1, -0.1, 0.1, 0.1, 0.05]);
    /// let mut ne = NormalEquations::new();
    /// let sq = ne.add_measured_points(&x, &y, &z, &sx, &sy).unwrap();
    /// assert!((sq - 5.0 * 0.01 * 0.01).abs() < 1e-15);
    /// ```
    ///
    /// # Errors
    ///
    /// Slices of different lengths (`DimensionMismatch`, nothing added).
    pub fn add_measured_points(
        &mut self,
        x: &[f64],
        y: &[f64],
        z: &[f64],
        sx: &[f64],
        sy: &[f64],
    ) -> Result<f64> {
        self.add_measured(x, y, ("depths", z), sx, sy, false)
    }

    /// As [`Self::add_measured_points`], with the inverse depths `1/Z_i`
    /// given instead of the depths (as [`crate::project_points_soa_inv_depth`]
    /// writes them): no division per point.
    ///
    /// ```
    /// use vs_geom::NormalEquations;
    /// let (x, y, z) = ([-0.1, 0.1, 0.1, -0.1, 0.0], [-0.1, -0.1, 0.1, 0.1, 0.05], [0.5; 5]);
    /// let (sx, sy) = ([-0.09, 0.11, 0.11, -0.09, 0.01], [-0.1, -0.1, 0.1, 0.1, 0.05]);
    /// let (mut a, mut b) = (NormalEquations::new(), NormalEquations::new());
    /// a.add_measured_points(&x, &y, &z, &sx, &sy).unwrap();
    /// b.add_measured_points_inv_depth(&x, &y, &z.map(|z| 1.0 / z), &sx, &sy).unwrap();
    /// assert!((a.solve(1e-8).unwrap() - b.solve(1e-8).unwrap()).norm() < 1e-15);
    /// ```
    ///
    /// # Errors
    ///
    /// Slices of different lengths (`DimensionMismatch`, nothing added).
    pub fn add_measured_points_inv_depth(
        &mut self,
        x: &[f64],
        y: &[f64],
        inv_z: &[f64],
        sx: &[f64],
        sy: &[f64],
    ) -> Result<f64> {
        self.add_measured(x, y, ("inverse depths", inv_z), sx, sy, true)
    }

    /// The two measured forms: `z` named for the length check, read as
    /// inverse depths when `inverse_depth`.
    fn add_measured(
        &mut self,
        x: &[f64],
        y: &[f64],
        (what, z): (&'static str, &[f64]),
        sx: &[f64],
        sy: &[f64],
        inverse_depth: bool,
    ) -> Result<f64> {
        let n = check_measured(x, y, (what, z), sx, sy)?;
        let k = crate::simd::normal_sums(x, y, z, sx, sy, true, inverse_depth);
        self.add_sums(&k, n);
        Ok(k[crate::simd::N_SUMS])
    }

    /// Adds the sums of `crate::simd::normal_sums` over `n` points.
    fn add_sums(&mut self, k: &[f64; crate::simd::N_SUMS + 1], n: usize) {
        let (upd, g) = sums_update(k);
        for (m, u) in self.jtj.iter_mut().zip(upd) {
            *m += u;
        }
        for (m, u) in self.jte.iter_mut().zip(g) {
            *m += u;
        }
        self.rows += 2 * n;
    }

    /// The system of `n` points from their sums (`crate::simd::normal_sums`).
    #[inline(always)]
    fn from_sums(k: &[f64; crate::simd::N_SUMS + 1], n: usize) -> Self {
        let (jtj, jte) = sums_update(k);
        Self {
            jtj,
            jte,
            rows: 2 * n,
        }
    }

    /// The normal equations of the measured points of
    /// [`Self::add_measured_points_inv_depth`] (an empty system plus those
    /// points) and their solution by [`Self::try_solve`], in one vectorised
    /// call: what one Gauss-Newton update of a pose from measured points
    /// needs (eq (10)). The sums go from the vector kernel to the 6 x 6 solve
    /// without a round trip through memory, and the solve is compiled for the
    /// same instruction set as the kernel.
    ///
    /// ```
    /// use vs_geom::NormalEquations;
    /// let (x, y) = ([-0.1, 0.1, 0.1, -0.1], [-0.1, -0.1, 0.1, 0.1]);
    /// let (iz, sx, sy) = ([2.0, 2.0, 2.5, 2.5], [-0.09, 0.11, 0.11, -0.09], y);
    /// let step = NormalEquations::solve_measured_points_inv_depth(&x, &y, &iz, &sx, &sy, 1e-8)?;
    /// let mut ne = NormalEquations::new();
    /// let sq = ne.add_measured_points_inv_depth(&x, &y, &iz, &sx, &sy)?;
    /// assert!((step.sum_sq - sq).abs() < 1e-18 && step.normal_equations == ne);
    /// assert!((step.solution.unwrap() - ne.try_solve(1e-8).unwrap()).norm() < 1e-15);
    /// # Ok::<(), vs_geom::GeomError>(())
    /// ```
    ///
    /// # Errors
    ///
    /// Slices of different lengths (`DimensionMismatch`). A refused solve is
    /// not an error: it is in [`MeasuredSolve::solution`].
    pub fn solve_measured_points_inv_depth(
        x: &[f64],
        y: &[f64],
        inv_z: &[f64],
        sx: &[f64],
        sy: &[f64],
        min_pivot_ratio: f64,
    ) -> Result<MeasuredSolve> {
        let n = check_measured(x, y, ("inverse depths", inv_z), sx, sy)?;
        let sums = crate::simd::NormalSums::<true, true> {
            x,
            y,
            z: inv_z,
            ex: sx,
            ey: sy,
        };
        Ok(crate::simd::dispatch(
            n,
            SolveMeasured {
                sums,
                n,
                min_pivot_ratio,
            },
        ))
    }

    /// Solves by `L D L^T` when the pivot ratio exceeds `min_pivot_ratio`;
    /// `None` otherwise (fewer than 6 rows, rank deficiency, poor conditioning).
    pub fn solve(&self, min_pivot_ratio: f64) -> Option<Vector6<f64>> {
        self.try_solve(min_pivot_ratio).ok()
    }

    /// As [`Self::solve`], with the reason for a refusal.
    #[inline(always)]
    pub fn try_solve(
        &self,
        min_pivot_ratio: f64,
    ) -> core::result::Result<Vector6<f64>, IllConditioned> {
        if self.rows < 6 {
            return Err(IllConditioned {
                index: self.rows,
                pivot_ratio: 0.0,
            });
        }
        solve_packed(&self.jtj, &self.jte, min_pivot_ratio)
    }
}

/// The number of points of the measured forms of [`NormalEquations`], after
/// the check that the slices have one length (`z` named `what`).
#[inline(always)]
fn check_measured(
    x: &[f64],
    y: &[f64],
    (what, z): (&'static str, &[f64]),
    sx: &[f64],
    sy: &[f64],
) -> Result<usize> {
    let n = x.len();
    check_lengths!(
        n,
        [
            ("points y", y.len()),
            (what, z.len()),
            ("measurements x", sx.len()),
            ("measurements y", sy.len()),
        ],
    )?;
    Ok(n)
}

/// The update of the packed upper triangle of `L^T L` (entry `(r, c)` at
/// `packed_index(c, r)`) and of `L^T e` from the sums of
/// `crate::simd::normal_sums`.
#[inline(always)]
fn sums_update(k: &[f64; crate::simd::N_SUMS + 1]) -> ([f64; PACKED], [f64; 6]) {
    let mut upd = [0.0; PACKED];
    let mut set = |r: usize, c: usize, v: f64| upd[packed_index(c, r)] = v;
    set(0, 0, k[0]);
    set(0, 2, k[1]);
    set(0, 3, k[2]);
    set(0, 4, k[3]);
    set(0, 5, k[4]);
    set(1, 1, k[0]);
    set(1, 2, k[5]);
    set(1, 3, k[6]);
    set(1, 4, -k[2]);
    set(1, 5, -k[7]);
    set(2, 2, k[8]);
    set(2, 3, k[9]);
    set(2, 4, k[10]);
    // (0, 1) and (2, 5) = b y - c x are 0 for every point
    set(3, 3, k[11]);
    set(3, 4, k[12]);
    set(3, 5, -k[13]);
    set(4, 4, k[14]);
    set(4, 5, -k[15]);
    set(5, 5, k[16]);
    (upd, [k[17], k[18], k[19], k[20], k[21], k[22]])
}

/// What [`NormalEquations::solve_measured_points_inv_depth`] returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuredSolve {
    /// The normal equations of the points.
    pub normal_equations: NormalEquations,
    /// `sum_i |s_i - (x_i, y_i)|^2`, the squared norm of the residual.
    pub sum_sq: f64,
    /// Their solution, or why [`NormalEquations::try_solve`] refused it.
    pub solution: core::result::Result<Vector6<f64>, IllConditioned>,
}

/// The kernel of [`NormalEquations::solve_measured_points_inv_depth`]: the
/// sums, then the system and its solve, under one instruction set.
struct SolveMeasured<'a> {
    sums: crate::simd::NormalSums<'a, true, true>,
    n: usize,
    min_pivot_ratio: f64,
}

impl pulp::WithSimd for SolveMeasured<'_> {
    type Output = MeasuredSolve;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) -> MeasuredSolve {
        let k = self.sums.with_simd(simd);
        let normal_equations = NormalEquations::from_sums(&k, self.n);
        MeasuredSolve {
            normal_equations,
            sum_sq: k[crate::simd::N_SUMS],
            solution: normal_equations.try_solve(self.min_pivot_ratio),
        }
    }
}

/// The error of `check_lengths!` (see `lib.rs`): the first slice whose
/// length is not `n`.
#[cold]
pub(crate) fn length_mismatch(n: usize, lengths: &[(&'static str, usize)]) -> GeomError {
    let (what, got) = lengths
        .iter()
        .copied()
        .find(|&(_, got)| got != n)
        .unwrap_or(("slices", n));
    GeomError::DimensionMismatch {
        what,
        expected: n,
        got,
    }
}

/// `sum_i (sx[i] - x[i])^2 + (sy[i] - y[i])^2`: the squared norm of the
/// residual between measured features `s` and model features `(x, y)`, stored
/// as separate arrays; vectorised as [`NormalEquations::add_points`].
///
/// ```
/// let sq = vs_geom::residual_sum_sq(&[0.0, 1.0], &[0.0, 0.0], &[0.1, 1.0], &[0.0, -0.2]).unwrap();
/// assert!((sq - 0.05).abs() < 1e-15);
/// ```
///
/// # Errors
///
/// Slices of different lengths (`DimensionMismatch`).
pub fn residual_sum_sq(x: &[f64], y: &[f64], sx: &[f64], sy: &[f64]) -> Result<f64> {
    check_lengths!(
        x.len(),
        [
            ("features y", y.len()),
            ("measurements x", sx.len()),
            ("measurements y", sy.len()),
        ],
    )?;
    Ok(crate::simd::sum_sq(x, y, sx, sy))
}

/// What the control law with a constant interaction matrix needs from a
/// frame's features: see [`interaction_error_sums`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InteractionErrorSums {
    /// `L*^T e`, with `L*` eq (3) stacked at the desired features and depths.
    pub l_t_e: Vector6<f64>,
    /// `sum_i |e_i|^2 = ||s - s*||^2`.
    pub sum_sq: f64,
    /// `max_i max(|e_ix|, |e_iy|) = ||s - s*||_inf`.
    pub max_abs: f64,
}

impl InteractionErrorSums {
    /// From a kernel's output: the six sums, `|e|^2`, `|e|_inf`.
    fn from_kernel(k: &[f64; 8]) -> Self {
        Self {
            l_t_e: Vector6::new(k[0], k[1], k[2], k[3], k[4], k[5]),
            sum_sq: k[6],
            max_abs: k[7],
        }
    }
}

/// `L*^T (s - s*)` without forming `L*`: eq (3) evaluated at the desired
/// features `(x_star_i, y_star_i)` and inverse depths `inv_z_star_i = 1/Z*_i`,
/// transposed and applied to `e_i = (x_i - x_star_i, y_i - y_star_i)`, summed
/// over the features, with the squared and the infinity norms of `e` in the
/// same pass (vectorised as [`NormalEquations::add_points`]).
///
/// With `P = (L*^T L*)^+` computed once, `P L*^T e = L*^+ e` is the law (14)
/// with `Lhat = L*` in `O(N)` per frame and a memory traffic of five arrays.
/// Non-finite inputs give a non-finite `sum_sq` (the caller's check).
///
/// ```
/// use nalgebra::DMatrix;
/// use vs_geom::{ImagePoint, interaction_error_sums, stack_point_interaction};
/// let (xs, ys, zs) = ([-0.1, 0.1, 0.1], [-0.1, -0.1, 0.1], [0.5, 0.6, 0.7]);
/// let (x, y) = ([-0.09, 0.1, 0.12], [-0.1, -0.08, 0.1]);
/// let izs = zs.map(|z| 1.0 / z);
/// let sums = interaction_error_sums(&xs, &ys, &izs, &x, &y).unwrap();
/// // the same as stacking L* and multiplying
/// let s: Vec<ImagePoint> = (0..3).map(|i| ImagePoint::new(xs[i], ys[i])).collect();
/// let mut l = DMatrix::zeros(6, 6);
/// stack_point_interaction(&s, &zs, &mut l).unwrap();
/// let e = nalgebra::DVector::from_fn(6, |r, _| if r % 2 == 0 { x[r / 2] - xs[r / 2] } else { y[r / 2] - ys[r / 2] });
/// let l_t_e = l.transpose() * &e;
/// assert!((0..6).all(|k| (sums.l_t_e[k] - l_t_e[k]).abs() < 1e-15));
/// assert!((sums.sum_sq - e.norm_squared()).abs() < 1e-18 && (sums.max_abs - 0.02).abs() < 1e-15);
/// ```
///
/// # Errors
///
/// Slices of different lengths (`DimensionMismatch`).
pub fn interaction_error_sums(
    x_star: &[f64],
    y_star: &[f64],
    inv_z_star: &[f64],
    x: &[f64],
    y: &[f64],
) -> Result<InteractionErrorSums> {
    check_lengths!(
        x_star.len(),
        [
            ("desired features y", y_star.len()),
            ("desired inverse depths", inv_z_star.len()),
            ("features x", x.len()),
            ("features y", y.len()),
        ],
    )?;
    let k = crate::simd::error_sums(x_star, y_star, inv_z_star, x, y);
    Ok(InteractionErrorSums::from_kernel(&k))
}

/// `K (s - s*)` for a `6 x 2N` matrix `K` (for the control law: the
/// pseudo-inverse `L*^+` of the interaction matrix at the desired features,
/// computed once), with `|s - s*|^2` and `|s - s*|_inf`, in one vectorised
/// pass over the features. `K` is given by its column pairs: for feature `i`,
/// `columns[i]` holds column `2i` (the one that multiplies `e_ix`) in its
/// entries 0..6 and column `2i + 1` in its entries 8..14 (entries 6, 7, 14,
/// 15 are padding, read as 0 in the lanes that are summed and then dropped).
/// The result's `l_t_e` is `K e`.
///
/// ```
/// // K = [I_2 0; 0 0] for one feature: K e = (e_x, e_y, 0, 0, 0, 0)
/// let mut k = [0.0; 16];
/// k[0] = 1.0;
/// k[9] = 1.0;
/// let p = vs_geom::column_pairs_error_product(&[k], &[0.1], &[0.2], &[0.4], &[-0.2])?;
/// assert!((p.l_t_e[0] - 0.3).abs() < 1e-15 && (p.l_t_e[1] + 0.4).abs() < 1e-15);
/// assert!((p.sum_sq - 0.25).abs() < 1e-15 && (p.max_abs - 0.4).abs() < 1e-15);
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
///
/// # Errors
///
/// Slices of different lengths (`DimensionMismatch`, naming the first).
pub fn column_pairs_error_product(
    columns: &[[f64; crate::simd::COLUMN_PAIR]],
    x_star: &[f64],
    y_star: &[f64],
    x: &[f64],
    y: &[f64],
) -> Result<InteractionErrorSums> {
    check_lengths!(
        x_star.len(),
        [
            ("column pairs", columns.len()),
            ("desired features y", y_star.len()),
            ("features x", x.len()),
            ("features y", y.len()),
        ],
    )?;
    let k = crate::simd::column_product(columns, x_star, y_star, x, y);
    Ok(InteractionErrorSums::from_kernel(&k))
}

/// Which path [`LeastSquares::solve`] took.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolvePath {
    /// Normal equations and `L D L^T` (well conditioned, full rank).
    NormalEquations,
    /// SVD pseudo-inverse; the numerical rank found.
    Svd {
        /// Singular values kept.
        rank: usize,
    },
}

/// `x = A^+ b` for an `m x 6` matrix: the fast path when the conditioning
/// allows, the SVD otherwise. All memory is sized in [`Self::new`].
///
/// ```
/// use nalgebra::{DMatrix, DVector};
/// let a = DMatrix::from_fn(8, 6, |i, j| if i == j { 1.0 } else { 0.1 * ((i + j) % 3) as f64 });
/// let b = DVector::from_fn(8, |i, _| i as f64);
/// let mut ls = vs_geom::LeastSquares::new(8);
/// let (x, path) = ls.solve(&a, b.as_slice()).unwrap();
/// assert_eq!(path, vs_geom::SolvePath::NormalEquations);
/// // the residual is orthogonal to the columns of A
/// let r = &a * DVector::from_column_slice(x.as_slice()) - &b;
/// assert!((a.transpose() * r).norm() < 1e-12);
/// ```
#[derive(Debug)]
pub struct LeastSquares {
    /// Pivot ratio for the fast path ([`FAST_PATH_MIN_PIVOT_RATIO`] by default).
    pub min_pivot_ratio: f64,
    /// Relative singular value threshold of the SVD path ([`DEFAULT_RCOND`]).
    pub rcond: f64,
    ws: PinvWorkspace,
    a_pinv: DMatrix<f64>,
}

impl LeastSquares {
    /// For `nrows x 6` systems.
    pub fn new(nrows: usize) -> Self {
        Self {
            min_pivot_ratio: FAST_PATH_MIN_PIVOT_RATIO,
            rcond: DEFAULT_RCOND,
            ws: PinvWorkspace::new(nrows, 6),
            a_pinv: DMatrix::zeros(6, nrows),
        }
    }

    /// Solves; returns the solution and the path taken. No allocation.
    pub fn solve(&mut self, a: &DMatrix<f64>, b: &[f64]) -> Result<(Vector6<f64>, SolvePath)> {
        let (m, _) = self.ws.shape();
        if a.nrows() != m || a.ncols() != 6 || b.len() != m {
            return Err(GeomError::DimensionMismatch {
                what: "least-squares system rows",
                expected: m,
                got: if a.nrows() != m { a.nrows() } else { b.len() },
            });
        }
        let mut ne = NormalEquations::new();
        for i in 0..m {
            ne.add_row(&a.fixed_view::<1, 6>(i, 0).into_owned(), b[i]);
        }
        if let Ok(x) = ne.try_solve(self.min_pivot_ratio) {
            return Ok((x, SolvePath::NormalEquations));
        }
        let rank = self.ws.compute(a, self.rcond, &mut self.a_pinv)?;
        let mut x = Vector6::zeros();
        for j in 0..6 {
            let mut acc = 0.0;
            for i in 0..m {
                acc += self.a_pinv[(j, i)] * b[i];
            }
            x[j] = acc;
        }
        Ok((x, SolvePath::Svd { rank }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interaction::{point_interaction, stack_point_interaction};
    use crate::pinv::pinv;
    use proptest::prelude::*;

    proptest! {
        /// The point-structured accumulation equals L^T L and L^T e of the stacked
        /// matrix (1e-10 relative: sums of up to 2N products of size ~1/Z^2).
        #[test]
        fn point_update_equals_stacked(pts in prop::collection::vec((-0.5..0.5f64, -0.5..0.5f64, 0.2..3.0f64, -0.1..0.1f64, -0.1..0.1f64), 1..20)) {
            let s: Vec<ImagePoint> = pts.iter().map(|p| ImagePoint::new(p.0, p.1)).collect();
            let z: Vec<f64> = pts.iter().map(|p| p.2).collect();
            let e: Vec<f64> = pts.iter().flat_map(|p| [p.3, p.4]).collect();
            let mut l = DMatrix::zeros(2 * s.len(), 6);
            stack_point_interaction(&s, &z, &mut l).expect("sizes");
            let mut ne = NormalEquations::new();
            for i in 0..s.len() {
                ne.add_point(&s[i], z[i], [e[2 * i], e[2 * i + 1]]);
            }
            let jtj = l.transpose() * &l;
            let jte = l.transpose() * nalgebra::DVector::from_vec(e.clone());
            let full = ne.jtj();
            for i in 0..6 { for j in 0..6 {
                prop_assert!((full[(i, j)] - jtj[(i, j)]).abs() <= 1e-10 * jtj.norm());
            }}
            for i in 0..6 {
                prop_assert!((ne.jte()[i] - jte[i]).abs() <= 1e-10 * (jte.norm() + 1e-300));
            }
        }

        /// The batch accumulation equals the point-by-point one (1e-12
        /// relative to the norm of L^T L: the same sums of up to 2N products of
        /// size ~1/Z^2 in another order, some fused), for counts that exercise
        /// the lane groups and the scalar tail; starting from a non-empty
        /// system, so that the batch adds to what is there.
        #[test]
        fn batch_equals_point_by_point(pts in prop::collection::vec((-0.5..0.5f64, -0.5..0.5f64, 0.2..3.0f64, -0.1..0.1f64, -0.1..0.1f64), 0..23)) {
            let mut one = NormalEquations::new();
            one.add_point(&ImagePoint::new(0.2, -0.1), 0.7, [0.01, 0.02]);
            let mut batch = one;
            for p in &pts {
                one.add_point(&ImagePoint::new(p.0, p.1), p.2, [p.3, p.4]);
            }
            let col = |k: usize| -> Vec<f64> {
                pts.iter().map(|p| [p.0, p.1, p.2, p.3, p.4][k]).collect()
            };
            batch.add_points(&col(0), &col(1), &col(2), &col(3), &col(4)).expect("sizes");
            prop_assert_eq!(batch.rows(), one.rows());
            let (a, b) = (batch.jtj(), one.jtj());
            let scale = b.norm();
            for i in 0..6 { for j in 0..6 {
                prop_assert!((a[(i, j)] - b[(i, j)]).abs() <= 1e-12 * scale, "({}, {})", i, j);
            }}
            for i in 0..6 {
                prop_assert!((batch.jte()[i] - one.jte()[i]).abs() <= 1e-12 * (one.jte().norm() + 1e-300));
            }
        }

        /// On well-conditioned point sets the fast path is taken and equals the
        /// SVD solution (1e-9 relative: cond(L)^2 eps with cond(L) < 1e3).
        #[test]
        fn fast_path_equals_svd(pts in prop::collection::vec((-0.3..0.3f64, -0.3..0.3f64, 0.3..2.0f64, -0.1..0.1f64, -0.1..0.1f64), 4..40)) {
            let s: Vec<ImagePoint> = pts.iter().map(|p| ImagePoint::new(p.0, p.1)).collect();
            let z: Vec<f64> = pts.iter().map(|p| p.2).collect();
            let e: Vec<f64> = pts.iter().flat_map(|p| [p.3, p.4]).collect();
            let mut l = DMatrix::zeros(2 * s.len(), 6);
            stack_point_interaction(&s, &z, &mut l).expect("sizes");
            let (lp, rank) = pinv(&l, DEFAULT_RCOND).expect("finite");
            let sv = l.singular_values();
            let cond = sv.max() / sv.min();
            prop_assume!(rank == 6 && cond < 1e3);
            let x_svd = lp * nalgebra::DVector::from_vec(e.clone());
            let mut ls = LeastSquares::new(2 * s.len());
            let (x, path) = ls.solve(&l, &e).expect("sizes");
            prop_assert_eq!(path, SolvePath::NormalEquations);
            prop_assert!((x - Vector6::from_column_slice(x_svd.as_slice())).norm() <= 1e-9 * x_svd.norm().max(1e-12));
        }
    }

    /// Three collinear points (rank < 6), two points (4 rows), and a nearly
    /// degenerate set fall back to the SVD and report the rank.
    #[test]
    fn ill_conditioned_falls_back() {
        let z = 0.5;
        // 2 points: 4 rows
        let s2 = [ImagePoint::new(0.1, 0.1), ImagePoint::new(-0.1, 0.1)];
        let mut l = DMatrix::zeros(4, 6);
        stack_point_interaction(&s2, &[z, z], &mut l).expect("sizes");
        let mut ls = LeastSquares::new(4);
        let (_, path) = ls.solve(&l, &[0.01, 0.0, 0.0, 0.01]).expect("sizes");
        assert_eq!(path, SolvePath::Svd { rank: 4 });
        // 4 points, two of them almost coincident, all on a line: rank 5 at best
        let s4 = [
            ImagePoint::new(0.0, 0.0),
            ImagePoint::new(0.1, 0.0),
            ImagePoint::new(0.2, 0.0),
            ImagePoint::new(0.2 + 1e-12, 0.0),
        ];
        let mut l = DMatrix::zeros(8, 6);
        stack_point_interaction(&s4, &[z; 4], &mut l).expect("sizes");
        let mut ls = LeastSquares::new(8);
        let (x, path) = ls
            .solve(&l, &[0.01, 0.0, 0.0, 0.01, 0.0, 0.0, 0.01, 0.0])
            .expect("sizes");
        assert!(
            matches!(path, SolvePath::Svd { rank } if rank < 6),
            "{path:?}"
        );
        assert!(x.iter().all(|v| v.is_finite()));
    }

    proptest! {
        /// The measured form equals `add_points` with the residuals formed
        /// beforehand, and returns their squared norm (1e-12 relative, as
        /// `batch_equals_point_by_point`); `residual_sum_sq` gives the same norm.
        #[test]
        fn measured_equals_residual_form(pts in prop::collection::vec((-0.5..0.5f64, -0.5..0.5f64, 0.2..3.0f64, -0.1..0.1f64, -0.1..0.1f64), 0..23)) {
            let col = |k: usize| -> Vec<f64> {
                pts.iter().map(|p| [p.0, p.1, p.2, p.3, p.4][k]).collect()
            };
            let (x, y, z) = (col(0), col(1), col(2));
            let sx: Vec<f64> = x.iter().zip(col(3)).map(|(a, e)| a + e).collect();
            let sy: Vec<f64> = y.iter().zip(col(4)).map(|(a, e)| a + e).collect();
            let ex: Vec<f64> = sx.iter().zip(&x).map(|(s, a)| s - a).collect();
            let ey: Vec<f64> = sy.iter().zip(&y).map(|(s, a)| s - a).collect();
            let mut a = NormalEquations::new();
            let sq = a.add_measured_points(&x, &y, &z, &sx, &sy).expect("sizes");
            let mut b = NormalEquations::new();
            b.add_points(&x, &y, &z, &ex, &ey).expect("sizes");
            let expected: f64 = ex.iter().chain(&ey).map(|e| e * e).sum();
            prop_assert!((sq - expected).abs() <= 1e-12 * expected.max(1e-300));
            // with the inverse depths given: the same sums (1/Z formed by the
            // same IEEE division in both)
            let iz: Vec<f64> = z.iter().map(|z| 1.0 / z).collect();
            let mut c = NormalEquations::new();
            let sq3 = c.add_measured_points_inv_depth(&x, &y, &iz, &sx, &sy).expect("sizes");
            prop_assert!((sq3 - sq).abs() <= 1e-15 * sq.max(1e-300));
            prop_assert!((a.jtj() - c.jtj()).norm() <= 1e-15 * a.jtj().norm().max(1e-300));
            prop_assert!((a.jte() - c.jte()).norm() <= 1e-15 * a.jte().norm().max(1e-300));
            let sq2 = residual_sum_sq(&x, &y, &sx, &sy).expect("sizes");
            prop_assert!((sq2 - expected).abs() <= 1e-12 * expected.max(1e-300));
            prop_assert_eq!(a.rows(), b.rows());
            let scale = b.jtj().norm().max(1e-300);
            prop_assert!((a.jtj() - b.jtj()).norm() <= 1e-12 * scale);
            prop_assert!((a.jte() - b.jte()).norm() <= 1e-12 * (b.jte().norm() + 1e-300));
        }

        /// `interaction_error_sums` equals `L*^T e` of the stacked (3), the
        /// squared norm and the infinity norm of `e`, for every length from 0
        /// to 40 (so the 4- and 8-lane bodies and the scalar tails all run).
        /// 1e-13 relative to `|L*| |e|`: sums of at most 40 products of terms of
        /// order 10, reordered by the lanes.
        #[test]
        fn error_sums_equal_the_stacked_product(pts in prop::collection::vec((-0.5..0.5f64, -0.5..0.5f64, 0.2..3.0f64, -0.1..0.1f64, -0.1..0.1f64), 0..41)) {
            let col = |k: usize| -> Vec<f64> {
                pts.iter().map(|p| [p.0, p.1, p.2, p.3, p.4][k]).collect()
            };
            let (xs, ys, zs) = (col(0), col(1), col(2));
            let izs: Vec<f64> = zs.iter().map(|z| 1.0 / z).collect();
            let x: Vec<f64> = xs.iter().zip(col(3)).map(|(a, e)| a + e).collect();
            let y: Vec<f64> = ys.iter().zip(col(4)).map(|(a, e)| a + e).collect();
            let sums = interaction_error_sums(&xs, &ys, &izs, &x, &y).expect("sizes");
            let n = pts.len();
            if n == 0 {
                prop_assert!(sums.l_t_e.norm() <= 0.0 && sums.sum_sq <= 0.0 && sums.max_abs <= 0.0);
                return Ok(());
            }
            let s: Vec<ImagePoint> = (0..n).map(|i| ImagePoint::new(xs[i], ys[i])).collect();
            let mut l = DMatrix::zeros(2 * n, 6);
            stack_point_interaction(&s, &zs, &mut l).expect("sizes");
            let e = nalgebra::DVector::from_fn(2 * n, |r, _| {
                if r % 2 == 0 { x[r / 2] - xs[r / 2] } else { y[r / 2] - ys[r / 2] }
            });
            let l_t_e = l.transpose() * &e;
            let scale = (l.norm() * e.norm()).max(1e-300);
            for k in 0..6 {
                prop_assert!((sums.l_t_e[k] - l_t_e[k]).abs() <= 1e-13 * scale);
            }
            prop_assert!((sums.sum_sq - e.norm_squared()).abs() <= 1e-13 * e.norm_squared().max(1e-300));
            let amax = e.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            prop_assert!((sums.max_abs - amax).abs() <= 1e-16);
        }

    }

    #[test]
    fn batch_sizes_checked() {
        assert!(matches!(
            interaction_error_sums(&[0.0; 3], &[0.0; 3], &[1.0; 2], &[0.0; 3], &[0.0; 3]),
            Err(GeomError::DimensionMismatch {
                what: "desired inverse depths",
                expected: 3,
                got: 2
            })
        ));
        // the first slice of the wrong length is named, whichever follow
        assert!(matches!(
            residual_sum_sq(&[0.0; 3], &[0.0; 3], &[0.0; 2], &[0.0; 4]),
            Err(GeomError::DimensionMismatch {
                what: "measurements x",
                expected: 3,
                got: 2
            })
        ));
        let sq = residual_sum_sq(&[0.0; 3], &[0.0; 3], &[1.0; 3], &[0.0; 3]).expect("sizes");
        // three unit residuals: exact in floating point
        assert!((sq - 3.0).abs() < 1e-15);
        let mut ne = NormalEquations::new();
        let e = ne
            .add_points(&[0.0; 4], &[0.0; 4], &[1.0; 3], &[0.0; 4], &[0.0; 4])
            .unwrap_err();
        assert!(
            matches!(
                e,
                GeomError::DimensionMismatch {
                    what: "depths",
                    expected: 4,
                    got: 3
                }
            ),
            "{e}"
        );
        assert_eq!(ne.rows(), 0);
    }

    proptest! {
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
            let p = column_pairs_error_product(&pairs, &xs, &ys, &x, &y).expect("sizes");
            let mut dense = Vector6::zeros();
            let (mut sq, mut inf) = (0.0_f64, 0.0_f64);
            for i in 0..n {
                let (ex, ey) = (x[i] - xs[i], y[i] - ys[i]);
                for r in 0..6 {
                    dense[r] += k[i][r] * ex + k[i][6 + r] * ey;
                }
                sq += ex * ex + ey * ey;
                inf = inf.max(ex.abs()).max(ey.abs());
            }
            prop_assert!((p.l_t_e - dense).amax() <= 1e-14);
            prop_assert!((p.sum_sq - sq).abs() <= 1e-14 && (p.max_abs - inf).abs() <= 1e-16);
        }
    }

    /// Fewer than 6 rows cannot determine 6 unknowns.
    #[test]
    fn too_few_rows_are_refused() {
        let l = point_interaction(&ImagePoint::new(0.0, 0.0), 1.0);
        let mut ne = NormalEquations::new();
        ne.add_row(&l.row(0).into_owned(), 1.0);
        assert!(ne.solve(1e-8).is_none());
    }
}
