//! A dual active-set solver for small dense strictly convex QPs,
//!
//! `min 1/2 x^T H x + f^T x  subject to  A x <= b`,  `H` symmetric positive
//! definite,
//!
//! after Goldfarb and Idnani, "A numerically stable dual method for solving
//! strictly convex quadratic programs", Math. Programming 27 (1983) 1-33
//! (with Powell's notes on its implementation, "On the quadratic programming
//! algorithm of Goldfarb and Idnani", Math. Programming Study 25, 1985).
//!
//! **The method.** It starts from the unconstrained minimiser
//! `x = -H^{-1} f` and keeps a dual-feasible pair: `x` minimises the cost on
//! the active rows held as equalities, with multipliers `u >= 0`. Each
//! iteration picks a violated row `p` (the largest violation over the row's
//! norm) and moves along the primal direction `z = J_2 J_2^T n_p` and the
//! dual direction `r = R^{-1} J_1^T n_p` (`n_p = -a_p`, the GI normal of
//! `a_p x <= b_p`): the full step makes `p` active; a partial step stops
//! where an active multiplier reaches zero and drops that row; a step that
//! is neither (`z = 0`, no `r_j > 0`) proves the QP infeasible, with the dual
//! ray `y` (`y_p = 1`, `y_j = -r_j` on the active rows): `y >= 0`,
//! `A^T y = 0` and `b^T y = -s_p < 0` (Farkas). The factors are
//! `H = L L^T`, `J = L^{-T}` and the QR factorisation `J^T N = [R; 0]` of the
//! active normals `N` in the metric of `H^{-1}`, updated by Givens rotations
//! on each add and drop (the module `factor`); nothing is refactorised in the loop.
//! The dual objective increases strictly with each full step, a row is
//! dropped at most once per partial step, so the method terminates in exact
//! arithmetic; the iterations are capped all the same
//! ([`DualSettings::max_iterations`], the verdict
//! [`DualVerdict::IterationLimit`]).
//!
//! **Warm start.** The rows active at the previous solve (the previous
//! frame's, or the previous SQP iteration's) are re-added first, each
//! through the same factor update (a row whose normal depends on those
//! already held is skipped), and `x`, `u` are then those of the QP with
//! these rows as equalities: `x = x_0 + J_1 R^{-T} (A_W x_0 - b_W)`,
//! `u = R^{-1} R^{-T} (A_W x_0 - b_W)` (`x_0 = -H^{-1} f`). Rows with a
//! negative multiplier are dropped, the most negative first, until `u >= 0`:
//! a dual-feasible start, from which the loop above proceeds unchanged. On
//! the MPC's QPs, which change little from one frame to the next, the
//! previous active set is usually the new one or close to it.
//!
//! **Why Goldfarb-Idnani rather than DAQP's recursive LDL** (Arnstrom,
//! Bemporad and Axehill, IEEE TAC 2022). Both are dual active-set methods on
//! the same dual; they differ in the factorisation they update. The MPC's
//! QPs are dense and small in variables (`6 Nc` twist components plus `Np`
//! slacks: 22 at the defaults, at most 38 at `Np = 20`, `Nc = 3`) and long
//! in rows (194 at the defaults, hundreds more with joints), of which at
//! most `n` are active: GI's factors are `n x n` (`J`, `R`), an add or a
//! drop costs `O(n^2)` whatever the number of rows, the Cholesky of `H` is
//! made once per QP (`n^3 / 3` flops, 3.5 k at `n = 22`) and the warm start
//! is nothing more than re-adding rows. GI's orthogonal updates are
//! backward stable (the paper's title); DAQP's LDL of `A_W H^{-1} A_W^T` is
//! cheaper when few rows are active but needs its own safeguards for
//! near-dependent rows, which the MPC has (the rows of one feature at
//! successive steps under a held twist are nearly parallel). `quadprog`, an
//! implementation of GI, ranks first on the dense-MPC problems of the
//! qpsolvers benchmark that issue 29 of this project cites. (`H` changes at
//! every SQP iteration and every frame, being the Gauss-Newton Hessian at
//! the new iterate, so its Cholesky is not reused across QPs; the active set
//! is. Within a QP the factorisation is made once, and only on `H`'s dense
//! leading block: past it `H` is diagonal, the soft QP's slacks, and `L`,
//! `J` are too.)
//!
//! **Bounds.** A row with a single non-zero `a_ik` (a bound on `x_k`: the
//! velocity rows, the slacks' `sigma >= 0`) is found at each solve and
//! handled as a bound: `J^T n_p` is row `k` of `J` scaled (`O(n)`, not
//! `O(n^2)`), its slack `b_i - a_ik x_k`; the scans for the most violated row
//! go over each column's span of the other rows only. These are the values
//! of the dense computation (the terms left out are exact zeros), so a
//! solve's result does not depend on it.
//!
//! **Allocations.** [`DualActiveSet::new`] sizes every buffer for `n`
//! variables and `m` rows; [`DualActiveSet::solve`] allocates nothing.

mod factor;
#[cfg(test)]
mod tests;

use crate::error::{MpcError, Result};
use nalgebra::DMatrix;

/// The tolerances and the iteration cap of [`DualActiveSet`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualSettings {
    /// At most this many active-set changes (adds and drops, the warm
    /// start's included) per solve. Default 1000: a solve from the
    /// unconstrained minimiser adds each row of the final active set (at
    /// most `n`) once and drops rows at most as often as it adds them, far
    /// below this at the MPC's sizes.
    pub max_iterations: u32,
    /// A row is violated when `a_i x - b_i` exceeds this times
    /// `1 + |b_i| + |a_i|_1 |x|_inf`: relative to the scale of the terms of
    /// the row, about 250 times the rounding bound of the dot product at 38
    /// variables (`38 eps = 8.4e-15`). Default 1e-12.
    pub feasibility_tolerance: f64,
    /// A row's normal `n_p` is taken as dependent on the active ones when
    /// the part of `J^T n_p` outside the active columns has a norm below this
    /// times that of `J^T n_p` (`J^T n_p` carries a relative rounding error
    /// of about `eps` times the condition number of `J`, `sqrt(cond(H))`:
    /// 1e-10 at `cond(H) = 1e12`). Default 1e-9.
    pub dependence_tolerance: f64,
}

impl Default for DualSettings {
    fn default() -> Self {
        Self {
            max_iterations: 1000,
            feasibility_tolerance: 1e-12,
            dependence_tolerance: 1e-9,
        }
    }
}

/// The verdict of [`DualActiveSet::solve`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DualVerdict {
    /// The optimum: [`DualActiveSet::x`], [`DualActiveSet::multipliers`].
    Optimal,
    /// No `x` meets every row: [`DualActiveSet::certificate`] holds the dual
    /// ray.
    Infeasible,
    /// [`DualSettings::max_iterations`] reached without a verdict.
    IterationLimit,
}

/// The workspace of the dual active-set method (module docs) for `n`
/// variables and `m` rows, allocated once.
#[derive(Clone, Debug)]
pub struct DualActiveSet {
    n: usize,
    m: usize,
    settings: DualSettings,
    /// `L` of `H = L L^T`, then reused as scratch.
    l: Vec<f64>,
    /// `J` (`n x n`), `J^T N = [R; 0]`.
    j: Vec<f64>,
    /// `R` (`n x n`, upper triangular in its first `q` columns).
    r: Vec<f64>,
    /// The unconstrained minimiser `-H^{-1} f`.
    x0: Vec<f64>,
    x: Vec<f64>,
    /// `J^T n_p`.
    d: Vec<f64>,
    /// The primal direction `J_2 J_2^T n_p`.
    z: Vec<f64>,
    /// The dual direction `R^{-1} J_1^T n_p` (also scratch of the warm start).
    rv: Vec<f64>,
    /// `n_p = -a_p`, contiguous.
    normal: Vec<f64>,
    /// The multipliers of the active rows, in `active`'s order.
    u: Vec<f64>,
    /// The active rows, `q` of them.
    active: Vec<usize>,
    q: usize,
    is_active: Vec<bool>,
    /// `b - A x`.
    slack: Vec<f64>,
    /// `|a_i|_1` and `|a_i|_2` of each row.
    norm1: Vec<f64>,
    norm2: Vec<f64>,
    /// The column of a row's single non-zero entry (a bound on one
    /// variable, whose normal is `-a_ic e_c`), [`NOT_A_BOUND`] otherwise.
    bound: Vec<usize>,
    /// The non-zeros of each row and the sum of their columns (scratch of
    /// `row_norms`).
    count: Vec<u64>,
    column_sum: Vec<u64>,
    /// The bounds' rows, `n_bounds` of them.
    bound_rows: Vec<usize>,
    n_bounds: usize,
    /// For each column, the rows `lo..hi` outside of which every general
    /// (not bound) row has a zero entry.
    span: Vec<(usize, usize)>,
    /// The active set of the last optimal solve, the next warm start.
    warm: Vec<usize>,
    n_warm: usize,
    /// The multipliers on every row (zero off the active set).
    multipliers: Vec<f64>,
    /// The dual ray of the last infeasible solve.
    certificate: Vec<f64>,
    iterations: u32,
}

impl DualActiveSet {
    /// A workspace for `n` variables (at least one) and `m` rows.
    pub fn new(n: usize, m: usize, settings: DualSettings) -> Result<Self> {
        if n == 0 {
            return Err(MpcError::DimensionMismatch {
                what: "QP variables (at least one)",
                expected: 1,
                got: 0,
            });
        }
        Ok(Self {
            n,
            m,
            settings,
            l: vec![0.0; n * n],
            j: vec![0.0; n * n],
            r: vec![0.0; n * n],
            x0: vec![0.0; n],
            x: vec![0.0; n],
            d: vec![0.0; n],
            z: vec![0.0; n],
            rv: vec![0.0; n],
            normal: vec![0.0; n],
            u: vec![0.0; n],
            active: vec![0; n],
            q: 0,
            is_active: vec![false; m],
            slack: vec![0.0; m],
            norm1: vec![0.0; m],
            norm2: vec![0.0; m],
            bound: vec![NOT_A_BOUND; m],
            count: vec![0; m],
            column_sum: vec![0; m],
            bound_rows: vec![0; m],
            n_bounds: 0,
            span: vec![(0, 0); n],
            warm: vec![0; n],
            n_warm: 0,
            multipliers: vec![0.0; m],
            certificate: vec![0.0; m],
            iterations: 0,
        })
    }

    /// The solution of the last optimal solve (the last iterate otherwise).
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The multipliers `z >= 0` of the last optimal solve, one per row
    /// (`H x + f + A^T z = 0`, zero off the active set).
    pub fn multipliers(&self) -> &[f64] {
        &self.multipliers
    }

    /// The dual ray of the last infeasible solve: `y >= 0`, `A^T y = 0`,
    /// `b^T y < 0`, one entry per row (largest entry 1); zero otherwise.
    pub fn certificate(&self) -> &[f64] {
        &self.certificate
    }

    /// The rows active at the last solve's end.
    pub fn active_set(&self) -> &[usize] {
        &self.active[..self.q]
    }

    /// The active-set changes (adds and drops) of the last solve.
    pub fn iterations(&self) -> u32 {
        self.iterations
    }

    /// Forgets the warm start: the next solve starts from the unconstrained
    /// minimiser.
    pub fn reset(&mut self) {
        self.n_warm = 0;
    }

    /// Solves `min 1/2 x^T H x + f^T x` s.t. `A x <= b` (module docs),
    /// warm-started from the last optimal solve's active set when `warm`.
    ///
    /// Errors: sizes other than `n x n`, `n`, `m x n`, `m`; a non-finite
    /// entry; `H` not positive definite to working precision
    /// ([`MpcError::NotPositiveDefinite`]).
    pub fn solve(
        &mut self,
        h: &DMatrix<f64>,
        f: &[f64],
        a: &DMatrix<f64>,
        b: &[f64],
        warm: bool,
    ) -> Result<DualVerdict> {
        self.check(h, f, a, b)?;
        self.scan_rows(a)?;
        let n = self.n;
        let nd = factor::cholesky(h.as_slice(), n, &mut self.l)
            .map_err(|(index, value)| MpcError::NotPositiveDefinite { index, value })?;
        factor::inverse_transpose(&self.l, n, nd, &mut self.j, &mut self.z);
        // x0 = -J J^T f
        for c in 0..n {
            self.d[c] = dot(&self.j[c * n..(c + 1) * n], f);
        }
        self.x0.fill(0.0);
        for c in 0..n {
            axpy(-self.d[c], &self.j[c * n..(c + 1) * n], &mut self.x0);
        }
        self.x.copy_from_slice(&self.x0);
        self.q = 0;
        self.is_active.fill(false);
        self.iterations = 0;
        self.certificate.fill(0.0);
        if warm && self.n_warm > 0 {
            self.warm_start(a, b);
        }
        let verdict = self.iterate(a, b);
        if verdict == DualVerdict::Optimal {
            self.multipliers.fill(0.0);
            for (&row, &u) in self.active[..self.q].iter().zip(&self.u) {
                self.multipliers[row] = u;
            }
            self.warm[..self.q].copy_from_slice(&self.active[..self.q]);
            self.n_warm = self.q;
        }
        Ok(verdict)
    }

    #[inline(never)]
    /// `|a_i|_1` and `|a_i|_2`, computed at the first need in a solve (only
    /// rows with a negative slack need them).
    fn row_norm(&mut self, a: &DMatrix<f64>, i: usize) -> (f64, f64) {
        if self.norm1[i].is_nan() {
            let (mut s1, mut s2) = (0.0, 0.0);
            for c in 0..self.n {
                let v = a[(i, c)];
                s1 += v.abs();
                s2 += v * v;
            }
            self.norm1[i] = s1;
            self.norm2[i] = s2.sqrt();
        }
        (self.norm1[i], self.norm2[i])
    }

    /// One pass over `A` by columns (it is column-major): its entries
    /// checked finite (`v * 0` is NaN exactly for a non-finite `v`, summed
    /// per row), which rows are bounds (a count of non-zeros and the sum of
    /// their columns per row), each column's span of general rows; the row
    /// norms are marked unknown (`row_norm`).
    fn scan_rows(&mut self, a: &DMatrix<f64>) -> Result<()> {
        // NaN: not computed yet in this solve (`row_norm`)
        self.norm1.fill(f64::NAN);
        self.count.fill(0);
        self.column_sum.fill(0);
        // the scratch of the finiteness test: norm2, written by row_norm
        // only after this pass
        self.norm2.fill(0.0);
        for (c, col) in a.as_slice().chunks_exact(self.m.max(1)).enumerate() {
            let c = c as u64;
            let marks = self.count.iter_mut().zip(self.column_sum.iter_mut());
            for (((count, sum), fin), &v) in marks.zip(self.norm2.iter_mut()).zip(col) {
                let nz = u64::from(v != 0.0);
                *count += nz;
                *sum = sum.wrapping_add(nz * c);
                *fin += v * 0.0;
            }
        }
        if self.norm2.iter().any(|v| v.is_nan()) {
            crate::error::check_finite("QP rows A", a.as_slice())?;
        }
        // a row with one non-zero: the sum of its non-zeros' columns is that
        // column; a zero row is no bound (it stays a general row)
        self.n_bounds = 0;
        for (i, (b, (&count, &sum))) in self
            .bound
            .iter_mut()
            .zip(self.count.iter().zip(&self.column_sum))
            .enumerate()
        {
            *b = if count == 1 {
                sum as usize
            } else {
                NOT_A_BOUND
            };
            if count == 1 {
                self.bound_rows[self.n_bounds] = i;
                self.n_bounds += 1;
            }
        }
        // each column's span of general rows with a non-zero entry
        let bound = &self.bound;
        for (c, col) in a.as_slice().chunks_exact(self.m.max(1)).enumerate() {
            // the first general row with a non-zero, if any
            let mut from = 0;
            let mut first = None;
            while let Some(k) = col[from..].iter().position(|&v| v != 0.0) {
                if bound[from + k] == NOT_A_BOUND {
                    first = Some(from + k);
                    break;
                }
                from += k + 1;
            }
            let Some(lo) = first else {
                self.span[c] = (0, 0);
                continue;
            };
            // the last one (at least `lo`)
            let mut to = self.m;
            let mut hi = lo + 1;
            while let Some(k) = col[lo..to].iter().rposition(|&v| v != 0.0) {
                if bound[lo + k] == NOT_A_BOUND {
                    hi = lo + k + 1;
                    break;
                }
                to = lo + k;
            }
            self.span[c] = (lo, hi);
        }
        Ok(())
    }

    fn check(&self, h: &DMatrix<f64>, f: &[f64], a: &DMatrix<f64>, b: &[f64]) -> Result<()> {
        let (n, m) = (self.n, self.m);
        for (what, expected, got) in [
            (
                "QP matrix H (n x n, as rows * n + cols)",
                n * n + n,
                h.nrows() * n + h.ncols(),
            ),
            ("QP vector f", n, f.len()),
            (
                "QP rows A (m x n, as rows * n + cols)",
                m * n + n,
                a.nrows() * n + a.ncols(),
            ),
            ("QP bounds b", m, b.len()),
        ] {
            if expected != got {
                return Err(MpcError::DimensionMismatch {
                    what,
                    expected,
                    got,
                });
            }
        }
        for (what, values) in [
            ("QP matrix H", h.as_slice()),
            ("QP vector f", f),
            ("QP bounds b", b),
        ] {
            // v * 0 is NaN exactly for a non-finite v: one pass without
            // branches, the position looked up only on failure
            if values.iter().fold(0.0, |acc, &v| acc + v * 0.0) != 0.0 {
                crate::error::check_finite(what, values)?;
            }
        }
        Ok(())
    }

    /// `n_p = -a_p` into `normal`, `d = J^T n_p`; returns `|d_2|^2` and
    /// whether `n_p` depends on the active normals.
    ///
    /// For a bound (one non-zero `a_pk`), `d_c = -a_pk J[k, c]`: the dot
    /// product's other terms are exact zeros, so this is the same value at
    /// `O(n)` instead of `O(n^2)`.
    fn direction_data(&mut self, a: &DMatrix<f64>, p: usize) -> (f64, bool) {
        let n = self.n;
        let k = self.bound[p];
        if k == NOT_A_BOUND {
            for c in 0..n {
                self.normal[c] = -a[(p, c)];
            }
            for c in 0..n {
                self.d[c] = dot(&self.j[c * n..(c + 1) * n], &self.normal);
            }
        } else {
            let v = -a[(p, k)];
            for c in 0..n {
                self.d[c] = self.j[c * n + k] * v;
            }
        }
        let all: f64 = self.d.iter().map(|v| v * v).sum();
        let d2: f64 = self.d[self.q..].iter().map(|v| v * v).sum();
        let tol = self.settings.dependence_tolerance;
        (d2, d2 <= tol * tol * all)
    }

    /// Adds row `p` (its `d` in `self.d`) with multiplier `u`.
    fn add(&mut self, p: usize, u: f64) {
        factor::add_column(&mut self.j, &mut self.r, &mut self.d, self.n, self.q);
        self.active[self.q] = p;
        self.u[self.q] = u;
        self.is_active[p] = true;
        self.q += 1;
        self.iterations += 1;
    }

    /// Drops the active row at position `k`.
    fn drop_at(&mut self, k: usize) {
        factor::drop_column(&mut self.j, &mut self.r, self.n, self.q, k);
        self.is_active[self.active[k]] = false;
        self.active.copy_within(k + 1..self.q, k);
        self.u.copy_within(k + 1..self.q, k);
        self.q -= 1;
        self.iterations += 1;
    }

    /// The warm start (module docs): the previous active rows re-added, the
    /// equality-constrained QP's `x` and `u`, negative multipliers dropped.
    #[inline(never)]
    fn warm_start(&mut self, a: &DMatrix<f64>, b: &[f64]) {
        for w in 0..self.n_warm {
            let p = self.warm[w];
            if p >= self.m || self.is_active[p] || self.q == self.n {
                continue;
            }
            let (_, dependent) = self.direction_data(a, p);
            if !dependent {
                self.add(p, 0.0);
            }
        }
        while self.q > 0 {
            self.equality_solution(a, b);
            let (k, umin) = (0..self.q).fold((0, 0.0), |(k, m), i| {
                if self.u[i] < m {
                    (i, self.u[i])
                } else {
                    (k, m)
                }
            });
            if umin >= 0.0 {
                break;
            }
            self.drop_at(k);
        }
        if self.q == 0 {
            self.x.copy_from_slice(&self.x0);
        }
    }

    /// `x` and `u` of the QP with the active rows as equalities:
    /// `w = R^{-T} (A_W x_0 - b_W)`, `x = x_0 + J_1 w`, `u = R^{-1} w`.
    #[inline(never)]
    fn equality_solution(&mut self, a: &DMatrix<f64>, b: &[f64]) {
        let (n, q) = (self.n, self.q);
        for (i, &row) in self.active[..q].iter().enumerate() {
            let mut v = -b[row];
            for c in 0..n {
                v += a[(row, c)] * self.x0[c];
            }
            self.d[i] = v;
        }
        factor::solve_upper_transpose(&self.r, n, q, &self.d, &mut self.rv);
        self.x.copy_from_slice(&self.x0);
        for c in 0..q {
            axpy(self.rv[c], &self.j[c * n..(c + 1) * n], &mut self.x);
        }
        factor::solve_upper(&self.r, n, q, &self.rv, &mut self.u);
    }

    /// The most violated row (violation over its norm), if any.
    ///
    /// `b - A x` by columns of `A`, each over its span of general rows
    /// (outside it the general rows' terms are exact zeros), then each
    /// bound's row set to `b_i - a_ik x_k` (its other terms are exact zeros):
    /// the values of the dense product, in fewer operations (the soft QP's
    /// slack columns have a non-zero in one step's rows only).
    #[inline(never)]
    fn most_violated(&mut self, a: &DMatrix<f64>, b: &[f64]) -> Option<usize> {
        let n = self.n;
        self.slack.copy_from_slice(b);
        let cols = a.as_slice().chunks_exact(self.m.max(1));
        for ((col, &xc), &(lo, hi)) in cols.zip(&self.x[..n]).zip(&self.span) {
            for (s, &v) in self.slack[lo..hi].iter_mut().zip(&col[lo..hi]) {
                *s -= v * xc;
            }
        }
        for &i in &self.bound_rows[..self.n_bounds] {
            let k = self.bound[i];
            self.slack[i] = b[i] - a[(i, k)] * self.x[k];
        }
        let x_inf = self.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tol = self.settings.feasibility_tolerance;
        let mut best = None;
        let mut worst = 0.0;
        for i in 0..self.m {
            let s = self.slack[i];
            // -s <= 0 passes the test whatever the norm
            if self.is_active[i] || s >= 0.0 {
                continue;
            }
            let (norm1, norm2) = self.row_norm(a, i);
            if -s <= tol * (1.0 + b[i].abs() + norm1 * x_inf) {
                continue;
            }
            let v = -s / norm2;
            if v > worst {
                worst = v;
                best = Some(i);
            }
        }
        best
    }

    /// The main loop (module docs), from the dual-feasible `x`, `u`.
    #[inline(never)]
    fn iterate(&mut self, a: &DMatrix<f64>, b: &[f64]) -> DualVerdict {
        let n = self.n;
        loop {
            let Some(p) = self.most_violated(a, b) else {
                return DualVerdict::Optimal;
            };
            // the multiplier of p as it enters
            let mut up = 0.0;
            let mut sp = self.slack[p];
            loop {
                if self.iterations >= self.settings.max_iterations {
                    return DualVerdict::IterationLimit;
                }
                let (d2, dependent) = self.direction_data(a, p);
                let q = self.q;
                factor::solve_upper(&self.r, n, q, &self.d, &mut self.rv);
                // the partial step: the first active multiplier to reach zero
                let mut t1 = f64::INFINITY;
                let mut k = 0;
                for i in 0..q {
                    if self.rv[i] > 0.0 {
                        let t = self.u[i] / self.rv[i];
                        if t < t1 {
                            t1 = t;
                            k = i;
                        }
                    }
                }
                if dependent {
                    if t1 == f64::INFINITY {
                        self.infeasible(p);
                        return DualVerdict::Infeasible;
                    }
                    // a step in the dual only
                    for i in 0..q {
                        self.u[i] -= t1 * self.rv[i];
                    }
                    up += t1;
                    self.drop_at(k);
                    continue;
                }
                // z = J_2 d_2; the full step makes row p active
                self.z.fill(0.0);
                for c in q..n {
                    axpy(self.d[c], &self.j[c * n..(c + 1) * n], &mut self.z);
                }
                let t2 = -sp / d2;
                let t = t1.min(t2);
                axpy(t, &self.z, &mut self.x);
                for i in 0..q {
                    self.u[i] -= t * self.rv[i];
                }
                up += t;
                if t2 <= t1 {
                    self.add(p, up);
                    break;
                }
                self.drop_at(k);
                sp = b[p] - (0..n).map(|c| a[(p, c)] * self.x[c]).sum::<f64>();
            }
        }
    }

    /// The dual ray at a dependent row `p` with no positive `r_j`.
    fn infeasible(&mut self, p: usize) {
        self.certificate.fill(0.0);
        self.certificate[p] = 1.0;
        for i in 0..self.q {
            self.certificate[self.active[i]] = -self.rv[i];
        }
        let top = self.certificate.iter().fold(0.0f64, |m, &v| m.max(v));
        for v in &mut self.certificate {
            *v /= top;
        }
    }
}

/// The marker of a row that is not a bound in `DualActiveSet::bound`.
const NOT_A_BOUND: usize = usize::MAX;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}
