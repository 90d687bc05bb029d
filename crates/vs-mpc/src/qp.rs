//! The QP of one SQP iteration,
//!
//! `min 1/2 x^T P x + q^T x  subject to  A x <= b`,
//!
//! held dense and solved by the dual active-set method of [`crate::dual`]
//! (warm-started from the previous solve's active set, every row) or by the
//! interior-point solver `clarabel` (the reference), below.
//!
//! **clarabel** (`A x + s = b`, `s` in the nonnegative cone). `P` and `A` are
//! filled dense here and copied into fixed sparsity patterns set once, so the
//! solvers are set up once (symbolic factorisation included) and each solve
//! only overwrites their data (clarabel's data updates; presolve,
//! equilibration and zero dropping are off, so that updates are always
//! accepted and the problem keeps the scaling it is written in).
//!
//! **Screening.** Most visibility rows are far from active: a feature in the
//! middle of the image cannot reach the border in one SQP step. The first
//! `n_screened` rows of `A` (the visibility rows) are therefore screened:
//! only those whose slack `b_r - A_r u` at the current iterate `u` is below
//! the row's band enter a second, smaller solver, whose pattern holds `slots`
//! dense rows (filled with the selected rows, the unused ones `0 x <= 1`)
//! and the other rows of `A` as they are. Its solution is then checked on
//! every row of `A`: the rows it violates (by more than [`ADD_TOLERANCE`])
//! join the selection and the reduced QP is solved again. When no row is
//! violated, the reduced QP's optimum is feasible for the full QP, whose
//! feasible set is a subset of the reduced one's, so it is the full QP's
//! optimum (constraint generation): the multipliers of the unselected rows
//! are zero and the KKT conditions of the full QP hold. A reduced QP that is
//! infeasible proves the full one infeasible (fewer rows). When the selection
//! outgrows the slots, after [`MAX_ROUNDS`] rounds, or when the reduced
//! solver fails, the full QP is solved instead.

use crate::dual::{DualActiveSet, DualSettings, DualVerdict};
use crate::error::{MpcError, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus,
};
use nalgebra::DMatrix;

/// A row of `A` the reduced QP's solution may exceed (`A_r x - b_r`) without
/// the row joining the selection: normalized image units for the visibility
/// rows, 1e-9 being 1e-6 px at 1000 px of focal length, far below the
/// interior point's own feasibility tolerance on the rows it holds.
pub(crate) const ADD_TOLERANCE: f64 = 1e-9;

/// At most this many reduced solves per QP before the full QP is solved.
pub(crate) const MAX_ROUNDS: u32 = 3;

/// An unused slot of the reduced solver, or a row that is not there.
const NONE: usize = usize::MAX;

/// What became of one QP.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum QpOutcome {
    /// A solution (full or reduced accuracy).
    Solved,
    /// Primal infeasible (a certificate, full or reduced accuracy).
    Infeasible(&'static str),
    /// Anything else: iteration limit, numerical error, no progress.
    Failed(&'static str),
}

/// One clarabel solver over a fixed pattern whose rows map to rows of the
/// workspace's dense `A` (`rows[l]`, or [`NONE`] for an unused slot).
struct Clarabel {
    /// Global row of each local row.
    rows: Vec<usize>,
    p_nz: Vec<f64>,
    a_nz: Vec<f64>,
    /// `(local row, col)` of each stored entry of `A`, in CSC order.
    a_entries: Vec<(usize, usize)>,
    b: Vec<f64>,
    solver: DefaultSolver<f64>,
}

/// The solver behind a [`QpWorkspace`].
enum Backend {
    /// None: the workspace only holds data (the hard QP's, when the soft QP
    /// built from it is the one solved).
    Data,
    /// clarabel, on every row and, with screening, on a reduced set.
    Clarabel {
        full: Box<Clarabel>,
        reduced: Option<Box<Clarabel>>,
    },
    /// The dual active-set method, warm-started from its last active set.
    Dual(Box<DualActiveSet>),
}

/// The QP's dense data, the screening and the solvers.
pub(crate) struct QpWorkspace {
    pub n: usize,
    pub m: usize,
    /// Full symmetric `P` (only its upper triangle is passed on).
    pub p: DMatrix<f64>,
    pub q: Vec<f64>,
    pub a: DMatrix<f64>,
    pub b: Vec<f64>,
    /// Primal solution of the last solve.
    pub x: Vec<f64>,
    /// Dual solution of the last solve (one per row of `A`, >= 0; zero on
    /// the rows screened out).
    pub z: Vec<f64>,
    /// Interior-point iterations of the last solve (summed over its rounds).
    pub iterations: u32,
    /// Rows of `A` held by the solver that gave the last solution.
    pub rows_solved: usize,
    /// Clarabel solves made by the last solve (rounds, the full QP included).
    pub solves: u32,
    /// The first `n_screened` rows are screened.
    n_screened: usize,
    /// Band of each screened row (its units), below which its slack at the
    /// current iterate selects it.
    band: Vec<f64>,
    selected: Vec<bool>,
    backend: Backend,
}

impl core::fmt::Debug for QpWorkspace {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let solver = match &self.backend {
            Backend::Data => "none",
            Backend::Clarabel { .. } => "clarabel",
            Backend::Dual(_) => "dual active set",
        };
        f.debug_struct("QpWorkspace")
            .field("n", &self.n)
            .field("m", &self.m)
            .field("solver", &solver)
            .field("n_screened", &self.n_screened)
            .field("slots", &self.slots())
            .field("iterations", &self.iterations)
            .finish_non_exhaustive()
    }
}

fn status_name(s: SolverStatus) -> &'static str {
    match s {
        SolverStatus::Unsolved => "unsolved",
        SolverStatus::Solved => "solved",
        SolverStatus::PrimalInfeasible => "primal infeasible",
        SolverStatus::DualInfeasible => "dual infeasible",
        SolverStatus::AlmostSolved => "almost solved",
        SolverStatus::AlmostPrimalInfeasible => "almost primal infeasible",
        SolverStatus::AlmostDualInfeasible => "almost dual infeasible",
        SolverStatus::MaxIterations => "iteration limit",
        SolverStatus::MaxTime => "time limit",
        SolverStatus::NumericalError => "numerical error",
        SolverStatus::InsufficientProgress => "insufficient progress",
        SolverStatus::CallbackTerminated => "terminated by callback",
    }
}

fn settings(max_iter: u32) -> Result<DefaultSettings<f64>> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(max_iter)
        .presolve_enable(false)
        .equilibrate_enable(false)
        .input_sparse_dropzeros(false)
        .build()
        .map_err(|e| MpcError::Setup {
            reason: e.to_string(),
        })
}

/// `A_r x - b_r`.
fn excess(a: &DMatrix<f64>, b: &[f64], r: usize, x: &[f64]) -> f64 {
    let mut ax = 0.0;
    for (c, xc) in x.iter().enumerate() {
        ax += a[(r, c)] * xc;
    }
    ax - b[r]
}

fn setup_error(e: clarabel::solver::implementations::default::DataUpdateError) -> MpcError {
    MpcError::Setup {
        reason: e.to_string(),
    }
}

impl Clarabel {
    /// A solver over `n` variables and the local rows `rows` (global rows of
    /// `structure`; [`NONE`] rows are dense slots).
    fn new(n: usize, rows: Vec<usize>, structure: &DMatrix<bool>, max_iter: u32) -> Result<Self> {
        let m = rows.len();
        // P: the full upper triangle, column by column
        let mut p_colptr = Vec::with_capacity(n + 1);
        let mut p_rowval = Vec::with_capacity(n * (n + 1) / 2);
        p_colptr.push(0);
        for c in 0..n {
            p_rowval.extend(0..=c);
            p_colptr.push(p_rowval.len());
        }
        let p_nz = vec![0.0; p_rowval.len()];
        let mut a_colptr = Vec::with_capacity(n + 1);
        let mut a_rowval = Vec::new();
        let mut a_entries = Vec::new();
        a_colptr.push(0);
        for c in 0..n {
            for (l, &g) in rows.iter().enumerate() {
                if g == NONE || structure[(g, c)] {
                    a_rowval.push(l);
                    a_entries.push((l, c));
                }
            }
            a_colptr.push(a_rowval.len());
        }
        let a_nz = vec![0.0; a_rowval.len()];
        let p_csc = CscMatrix::new(n, n, p_colptr, p_rowval, p_nz.clone());
        let a_csc = CscMatrix::new(m, n, a_colptr, a_rowval, a_nz.clone());
        let q = vec![0.0; n];
        let b = vec![1.0; m];
        let cones = [NonnegativeConeT(m)];
        let solver = DefaultSolver::new(&p_csc, &q, &a_csc, &b, &cones, settings(max_iter)?)
            .map_err(|e| MpcError::Setup {
                reason: e.to_string(),
            })?;
        Ok(Self {
            rows,
            p_nz,
            a_nz,
            a_entries,
            b,
            solver,
        })
    }

    /// Copies the QP's data into the pattern (an unused slot: `0 x <= 1`)
    /// and solves. (`q` is a `&Vec`: clarabel's `update_q` takes a sized
    /// type, not a slice.)
    #[allow(clippy::ptr_arg)]
    fn solve(&mut self, p: &DMatrix<f64>, q: &Vec<f64>, a: &DMatrix<f64>, b: &[f64]) -> Result<()> {
        let mut idx = 0;
        for c in 0..p.ncols() {
            for r in 0..=c {
                self.p_nz[idx] = p[(r, c)];
                idx += 1;
            }
        }
        for (v, &(l, c)) in self.a_nz.iter_mut().zip(&self.a_entries) {
            let g = self.rows[l];
            *v = if g == NONE { 0.0 } else { a[(g, c)] };
        }
        for (v, &g) in self.b.iter_mut().zip(&self.rows) {
            *v = if g == NONE { 1.0 } else { b[g] };
        }
        self.solver.update_P(&self.p_nz).map_err(setup_error)?;
        self.solver.update_q(q).map_err(setup_error)?;
        self.solver.update_A(&self.a_nz).map_err(setup_error)?;
        self.solver.update_b(&self.b).map_err(setup_error)?;
        self.solver.solve();
        Ok(())
    }

    fn outcome(&self) -> QpOutcome {
        let sol = &self.solver.solution;
        let outcome = match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => QpOutcome::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpOutcome::Infeasible(status_name(sol.status))
            }
            s => QpOutcome::Failed(status_name(s)),
        };
        if outcome == QpOutcome::Solved && sol.x.iter().chain(&sol.z).any(|v| !v.is_finite()) {
            return QpOutcome::Failed("non-finite solution");
        }
        outcome
    }
}

impl QpWorkspace {
    /// The dense data of a QP of `n` variables and `m` rows, no solver.
    fn with_backend(n: usize, m: usize, backend: Backend) -> Self {
        Self {
            n,
            m,
            p: DMatrix::zeros(n, n),
            q: vec![0.0; n],
            a: DMatrix::zeros(m, n),
            b: vec![1.0; m],
            x: vec![0.0; n],
            z: vec![0.0; m],
            iterations: 0,
            rows_solved: 0,
            solves: 0,
            n_screened: 0,
            band: Vec::new(),
            selected: Vec::new(),
            backend,
        }
    }

    /// A workspace that only holds a QP's data ([`QpWorkspace::solve`]
    /// fails).
    pub fn data_only(n: usize, m: usize) -> Self {
        Self::with_backend(n, m, Backend::Data)
    }

    /// A workspace on the dual active-set solver, at most `max_iterations`
    /// active-set changes per solve.
    pub fn dual(n: usize, m: usize, max_iterations: u32) -> Result<Self> {
        let settings = DualSettings {
            max_iterations,
            ..Default::default()
        };
        let solver = DualActiveSet::new(n, m, settings)?;
        Ok(Self::with_backend(n, m, Backend::Dual(Box::new(solver))))
    }

    /// The slots of the screened clarabel solver, if any.
    fn slots(&self) -> Option<usize> {
        match &self.backend {
            Backend::Clarabel {
                reduced: Some(r), ..
            } => Some(r.rows.len() - (self.m - self.n_screened)),
            _ => None,
        }
    }

    /// Forgets the warm start of the dual active-set solver.
    pub fn reset(&mut self) {
        if let Backend::Dual(d) = &mut self.backend {
            d.reset();
        }
    }

    /// A workspace on clarabel for `n` variables and the rows of `structure`
    /// (`m x n`, true where an entry of `A` may be non-zero), whose first
    /// `band.len()` rows are screened with these bands into `slots` dense
    /// rows (no screening when `slots` is 0 or not below `band.len()`).
    pub fn new(
        n: usize,
        structure: &DMatrix<bool>,
        max_iter: u32,
        band: Vec<f64>,
        slots: usize,
    ) -> Result<Self> {
        let m = structure.nrows();
        let n_screened = band.len().min(m);
        let full = Box::new(Clarabel::new(n, (0..m).collect(), structure, max_iter)?);
        let reduced = if slots > 0 && slots < n_screened {
            let rows = core::iter::repeat_n(NONE, slots)
                .chain(n_screened..m)
                .collect();
            Some(Box::new(Clarabel::new(n, rows, structure, max_iter)?))
        } else {
            None
        };
        let mut qp = Self::with_backend(n, m, Backend::Clarabel { full, reduced });
        qp.n_screened = n_screened;
        qp.band = band;
        qp.selected = vec![false; n_screened];
        Ok(qp)
    }

    /// Takes the solution of clarabel `s` (its local rows scattered into
    /// `z`).
    fn take(x: &mut [f64], z: &mut [f64], s: &Clarabel) -> usize {
        x.copy_from_slice(&s.solver.solution.x);
        z.fill(0.0);
        let mut held = 0;
        for (&g, &zl) in s.rows.iter().zip(&s.solver.solution.z) {
            if g != NONE {
                z[g] = zl;
                held += 1;
            }
        }
        held
    }

    /// Solves the QP held in `p`, `q`, `a`, `b` (with clarabel, screening
    /// its rows at the current iterate `u`, module docs); the solution lands
    /// in `x` and `z`.
    pub fn solve(&mut self, u: &[f64]) -> Result<QpOutcome> {
        self.iterations = 0;
        self.solves = 0;
        match &mut self.backend {
            Backend::Data => Err(MpcError::Setup {
                reason: "this QP workspace holds data only".into(),
            }),
            Backend::Dual(d) => {
                self.solves = 1;
                let verdict = d.solve(&self.p, &self.q, &self.a, &self.b, true);
                self.iterations = d.iterations();
                let outcome = match verdict {
                    Ok(DualVerdict::Optimal) => {
                        self.x.copy_from_slice(d.x());
                        self.z.copy_from_slice(d.multipliers());
                        self.rows_solved = self.m;
                        QpOutcome::Solved
                    }
                    Ok(DualVerdict::Infeasible) => QpOutcome::Infeasible("infeasible (dual ray)"),
                    Ok(DualVerdict::IterationLimit) => QpOutcome::Failed("iteration limit"),
                    Err(MpcError::NotPositiveDefinite { .. }) => {
                        QpOutcome::Failed("P not positive definite")
                    }
                    Err(e) => return Err(e),
                };
                Ok(outcome)
            }
            Backend::Clarabel { .. } => self.solve_clarabel(u),
        }
    }

    fn solve_clarabel(&mut self, u: &[f64]) -> Result<QpOutcome> {
        let Backend::Clarabel { full, reduced } = &mut self.backend else {
            return Ok(QpOutcome::Failed("not a clarabel workspace"));
        };
        if let Some(red) = reduced.as_mut() {
            let slots = red.rows.len() - (self.m - self.n_screened);
            let mut count = 0;
            for r in 0..self.n_screened {
                let sel = -excess(&self.a, &self.b, r, u) < self.band[r];
                self.selected[r] = sel;
                count += usize::from(sel);
            }
            let mut rounds = 0;
            while count <= slots && rounds < MAX_ROUNDS {
                rounds += 1;
                let mut l = 0;
                for (r, &sel) in self.selected.iter().enumerate() {
                    if sel {
                        red.rows[l] = r;
                        l += 1;
                    }
                }
                red.rows[l..slots].fill(NONE);
                red.solve(&self.p, &self.q, &self.a, &self.b)?;
                self.solves += 1;
                self.iterations += red.solver.solution.iterations;
                match red.outcome() {
                    // fewer rows than the full QP: the full QP is infeasible too
                    o @ QpOutcome::Infeasible(_) => return Ok(o),
                    QpOutcome::Failed(_) => break,
                    QpOutcome::Solved => {}
                }
                // the rows the reduced solution violates join the selection
                let mut added = 0;
                for r in 0..self.n_screened {
                    if !self.selected[r]
                        && excess(&self.a, &self.b, r, &red.solver.solution.x) > ADD_TOLERANCE
                    {
                        self.selected[r] = true;
                        added += 1;
                    }
                }
                if added == 0 {
                    self.rows_solved = Self::take(&mut self.x, &mut self.z, red);
                    return Ok(QpOutcome::Solved);
                }
                count += added;
            }
        }
        full.solve(&self.p, &self.q, &self.a, &self.b)?;
        self.solves += 1;
        self.iterations += full.solver.solution.iterations;
        let outcome = full.outcome();
        if outcome == QpOutcome::Solved {
            self.rows_solved = Self::take(&mut self.x, &mut self.z, full);
        }
        Ok(outcome)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2-variable QP with a known solution: min (x0 - 1)^2 + (x1 - 2)^2
    /// subject to x0 + x1 <= 1: x = (0, 1), multiplier 2.
    #[test]
    fn small_qp_and_its_multiplier() {
        let structure = DMatrix::from_element(1, 2, true);
        let mut qp = QpWorkspace::new(2, &structure, 50, Vec::new(), 0).expect("setup");
        qp.p = DMatrix::identity(2, 2) * 2.0;
        qp.q = vec![-2.0, -4.0];
        qp.a[(0, 0)] = 1.0;
        qp.a[(0, 1)] = 1.0;
        qp.b[0] = 1.0;
        assert_eq!(qp.solve(&[0.0, 0.0]).expect("solves"), QpOutcome::Solved);
        // interior point to its tolerance 1e-8
        assert!(
            (qp.x[0]).abs() < 1e-7 && (qp.x[1] - 1.0).abs() < 1e-7,
            "{:?}",
            qp.x
        );
        assert!((qp.z[0] - 2.0).abs() < 1e-6, "{:?}", qp.z);
        // the same workspace, new data: x0 + x1 <= -10 and x0 >= 0 ... infeasible
        let structure = DMatrix::from_element(2, 2, true);
        let mut qp = QpWorkspace::new(2, &structure, 50, Vec::new(), 0).expect("setup");
        qp.p = DMatrix::identity(2, 2);
        qp.a[(0, 0)] = 1.0;
        qp.a[(0, 1)] = 1.0;
        qp.b[0] = -10.0;
        qp.a[(1, 0)] = -1.0;
        qp.a[(1, 1)] = -1.0;
        qp.b[1] = -10.0;
        // x0 + x1 <= -10 and x0 + x1 >= 10
        assert!(matches!(
            qp.solve(&[0.0, 0.0]).expect("runs"),
            QpOutcome::Infeasible(_)
        ));
    }
}
