//! Normal equations of stacked interaction matrices, and their fast solve.
//!
//! For a `2N x 6` matrix `L` and residual `e`, the least-squares solution
//! `x = L^+ e` of a full-rank, well-conditioned `L` is also the solution of the
//! 6 x 6 normal equations `(L^T L) x = L^T e`. [`NormalEquations`] accumulates
//! `L^T L` and `L^T e` point by point without ever storing `L` (cost linear in N,
//! no `2N x 2N` work), and solves them by a square-root-free `L D L^T`
//! factorisation in 3 x 3 blocks ([`crate::ldlt_solve6`]). The vectorised
//! sums over points are [`crate::kernels::normal_equations`].
//!
//! # When the fast path is refused
//!
//! The factorisation reports its pivots `D_i`. The fast path is taken only when
//! `min D_i > min_pivot_ratio * max D_i` (default [`FAST_PATH_MIN_PIVOT_RATIO`] =
//! 1e-8). Since `min D_i >= lambda_min(L^T L)` and `max D_i <= lambda_max`, a small
//! ratio always flags a badly conditioned `L`; a ratio of 1e-8 corresponds to
//! `cond(L)` around 1e4, where the normal equations still give about 8 correct
//! digits (their error grows as `cond(L)^2 eps`). Otherwise the caller falls
//! back to the SVD ([`crate::pinv`], [`crate::PinvWorkspace`]).

use crate::camera::ImagePoint;
use crate::error::Result;
use crate::kernels::normal_equations::{N_SUMS, NormalSums, PointTermSums};
use crate::kernels::{Xy, Xyz};
use crate::ldlt6::{IllConditioned, PACKED, packed_index, solve_packed};
use nalgebra::{Matrix6, RowVector6, Vector6};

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
    /// arrays, vectorised ([`NormalSums::residuals`]). No allocation.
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
        let points = Xyz::truncated([x, y, z]);
        let sums = NormalSums::residuals(points, Xy::truncated([ex, ey]))?.run();
        self.add_point_sums(&sums);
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
        let (points, meas) = check_measured(x, y, ("depths", z), sx, sy)?;
        let sums = NormalSums::measured(points, meas)?.run();
        self.add_point_sums(&sums);
        Ok(sums.sum_sq)
    }

    /// Adds the sums of the kernel [`NormalSums`] (the rows of eq (3) of
    /// `sums.points` points).
    #[inline]
    pub fn add_point_sums(&mut self, sums: &PointTermSums) {
        let (upd, g) = sums_update(&sums.terms);
        for (m, u) in self.jtj.iter_mut().zip(upd) {
            *m += u;
        }
        for (m, u) in self.jte.iter_mut().zip(g) {
            *m += u;
        }
        self.rows += 2 * sums.points;
    }

    /// The system of the points whose sums the kernel [`NormalSums`]
    /// returned (an empty system plus those points).
    #[inline(always)]
    pub fn from_point_sums(sums: &PointTermSums) -> Self {
        let (jtj, jte) = sums_update(&sums.terms);
        Self {
            jtj,
            jte,
            rows: 2 * sums.points,
        }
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

/// The views of the measured forms of [`NormalEquations`], after the check
/// that the slices have one length (`z` named `what`).
#[inline(always)]
fn check_measured<'a>(
    x: &'a [f64],
    y: &'a [f64],
    (what, z): (&'static str, &'a [f64]),
    sx: &'a [f64],
    sy: &'a [f64],
) -> Result<(Xyz<'a>, Xy<'a>)> {
    check_lengths!(
        x.len(),
        [
            ("points y", y.len()),
            (what, z.len()),
            ("measurements x", sx.len()),
            ("measurements y", sy.len()),
        ],
    )?;
    Ok((Xyz::truncated([x, y, z]), Xy::truncated([sx, sy])))
}

/// The update of the packed upper triangle of `L^T L` (entry `(r, c)` at
/// `packed_index(c, r)`) and of `L^T e` from the sums of
/// [`crate::kernels::normal_equations::point_terms`].
#[inline(always)]
fn sums_update(k: &[f64; N_SUMS]) -> ([f64; PACKED], [f64; 6]) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GeomError;
    use crate::interaction::{point_interaction, stack_point_interaction};
    use crate::pinv::{DEFAULT_RCOND, pinv};
    use nalgebra::{DMatrix, DVector};
    use proptest::prelude::*;

    /// The normal equations of the rows of `l` with residual `e`.
    fn by_rows(l: &DMatrix<f64>, e: &[f64]) -> NormalEquations {
        let mut ne = NormalEquations::new();
        for i in 0..l.nrows() {
            ne.add_row(&l.fixed_view::<1, 6>(i, 0).into_owned(), e[i]);
        }
        ne
    }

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
            let jte = l.transpose() * DVector::from_vec(e.clone());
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
            let x_svd = lp * DVector::from_vec(e.clone());
            let x = by_rows(&l, &e).solve(FAST_PATH_MIN_PIVOT_RATIO);
            prop_assert!(x.is_some());
            let x = x.unwrap_or_else(Vector6::zeros);
            prop_assert!((x - Vector6::from_column_slice(x_svd.as_slice())).norm() <= 1e-9 * x_svd.norm().max(1e-12));
        }

        /// The measured form equals `add_points` with the residuals formed
        /// beforehand, and returns their squared norm (1e-12 relative, as
        /// `batch_equals_point_by_point`).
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
            prop_assert_eq!(a.rows(), b.rows());
            let scale = b.jtj().norm().max(1e-300);
            prop_assert!((a.jtj() - b.jtj()).norm() <= 1e-12 * scale);
            prop_assert!((a.jte() - b.jte()).norm() <= 1e-12 * (b.jte().norm() + 1e-300));
        }
    }

    /// Two points (4 rows) and a nearly degenerate set (rank < 6) are refused
    /// by the fast path; the SVD reports their rank.
    #[test]
    fn ill_conditioned_is_refused() {
        let z = 0.5;
        let s2 = [ImagePoint::new(0.1, 0.1), ImagePoint::new(-0.1, 0.1)];
        let mut l = DMatrix::zeros(4, 6);
        stack_point_interaction(&s2, &[z, z], &mut l).expect("sizes");
        assert!(
            by_rows(&l, &[0.01, 0.0, 0.0, 0.01])
                .solve(FAST_PATH_MIN_PIVOT_RATIO)
                .is_none()
        );
        assert_eq!(pinv(&l, DEFAULT_RCOND).expect("finite").1, 4);
        // 4 points, two of them almost coincident, all on a line: rank 5 at best
        let s4 = [
            ImagePoint::new(0.0, 0.0),
            ImagePoint::new(0.1, 0.0),
            ImagePoint::new(0.2, 0.0),
            ImagePoint::new(0.2 + 1e-12, 0.0),
        ];
        let mut l = DMatrix::zeros(8, 6);
        stack_point_interaction(&s4, &[z; 4], &mut l).expect("sizes");
        let e = [0.01, 0.0, 0.0, 0.01, 0.0, 0.0, 0.01, 0.0];
        let refused = by_rows(&l, &e).try_solve(FAST_PATH_MIN_PIVOT_RATIO);
        assert!(
            matches!(refused, Err(IllConditioned { pivot_ratio, .. }) if pivot_ratio < 1e-8),
            "{refused:?}"
        );
        assert!(pinv(&l, DEFAULT_RCOND).expect("finite").1 < 6);
    }

    #[test]
    fn batch_sizes_checked() {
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

    /// Fewer than 6 rows cannot determine 6 unknowns.
    #[test]
    fn too_few_rows_are_refused() {
        let l = point_interaction(&ImagePoint::new(0.0, 0.0), 1.0);
        let mut ne = NormalEquations::new();
        ne.add_row(&l.row(0).into_owned(), 1.0);
        assert!(ne.solve(1e-8).is_none());
    }
}
