//! The QP of one SQP iteration, on the interior-point solver `clarabel`:
//!
//! `min 1/2 x^T P x + q^T x  subject to  A x <= b`
//!
//! (clarabel's `A x + s = b`, `s` in the nonnegative cone). `P` and `A` are
//! filled dense here and copied into fixed sparsity patterns set once, so the
//! solver is set up once (symbolic factorisation included) and each solve
//! only overwrites its data (clarabel's data updates; presolve, equilibration
//! and zero dropping are off, so that updates are always accepted and the
//! problem keeps the scaling it is written in).

use crate::error::{MpcError, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus,
};
use nalgebra::DMatrix;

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

/// The QP's dense data, its sparsity patterns and the solver.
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
    /// Dual solution of the last solve (one per row of `A`, >= 0).
    pub z: Vec<f64>,
    /// Interior-point iterations of the last solve.
    pub iterations: u32,
    p_nz: Vec<f64>,
    a_nz: Vec<f64>,
    /// `(row, col)` of each stored entry of `A`, in CSC order.
    a_entries: Vec<(usize, usize)>,
    solver: DefaultSolver<f64>,
}

impl core::fmt::Debug for QpWorkspace {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("QpWorkspace")
            .field("n", &self.n)
            .field("m", &self.m)
            .field("a_nnz", &self.a_entries.len())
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

impl QpWorkspace {
    /// A workspace for `n` variables and the rows of `structure` (`m x n`,
    /// true where an entry of `A` may be non-zero).
    pub fn new(n: usize, structure: &DMatrix<bool>, max_iter: u32) -> Result<Self> {
        let m = structure.nrows();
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
            for r in 0..m {
                if structure[(r, c)] {
                    a_rowval.push(r);
                    a_entries.push((r, c));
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
            n,
            m,
            p: DMatrix::zeros(n, n),
            q,
            a: DMatrix::zeros(m, n),
            b,
            x: vec![0.0; n],
            z: vec![0.0; m],
            iterations: 0,
            p_nz,
            a_nz,
            a_entries,
            solver,
        })
    }

    /// Solves the QP held in `p`, `q`, `a`, `b`; the solution lands in `x`
    /// and `z`.
    pub fn solve(&mut self) -> Result<QpOutcome> {
        let mut idx = 0;
        for c in 0..self.n {
            for r in 0..=c {
                self.p_nz[idx] = self.p[(r, c)];
                idx += 1;
            }
        }
        for (v, &(r, c)) in self.a_nz.iter_mut().zip(&self.a_entries) {
            *v = self.a[(r, c)];
        }
        let setup =
            |e: clarabel::solver::implementations::default::DataUpdateError| MpcError::Setup {
                reason: e.to_string(),
            };
        self.solver.update_P(&self.p_nz).map_err(setup)?;
        self.solver.update_q(&self.q).map_err(setup)?;
        self.solver.update_A(&self.a_nz).map_err(setup)?;
        self.solver.update_b(&self.b).map_err(setup)?;
        self.solver.solve();
        let sol = &self.solver.solution;
        self.iterations = sol.iterations;
        let outcome = match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => QpOutcome::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpOutcome::Infeasible(status_name(sol.status))
            }
            s => QpOutcome::Failed(status_name(s)),
        };
        if outcome == QpOutcome::Solved {
            if sol.x.iter().chain(&sol.z).any(|v| !v.is_finite()) {
                return Ok(QpOutcome::Failed("non-finite solution"));
            }
            self.x.copy_from_slice(&sol.x);
            self.z.copy_from_slice(&sol.z);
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
        let mut qp = QpWorkspace::new(2, &structure, 50).expect("setup");
        qp.p = DMatrix::identity(2, 2) * 2.0;
        qp.q = vec![-2.0, -4.0];
        qp.a[(0, 0)] = 1.0;
        qp.a[(0, 1)] = 1.0;
        qp.b[0] = 1.0;
        assert_eq!(qp.solve().expect("solves"), QpOutcome::Solved);
        // interior point to its tolerance 1e-8
        assert!(
            (qp.x[0]).abs() < 1e-7 && (qp.x[1] - 1.0).abs() < 1e-7,
            "{:?}",
            qp.x
        );
        assert!((qp.z[0] - 2.0).abs() < 1e-6, "{:?}", qp.z);
        // the same workspace, new data: x0 + x1 <= -10 and x0 >= 0 ... infeasible
        let structure = DMatrix::from_element(2, 2, true);
        let mut qp = QpWorkspace::new(2, &structure, 50).expect("setup");
        qp.p = DMatrix::identity(2, 2);
        qp.a[(0, 0)] = 1.0;
        qp.a[(0, 1)] = 1.0;
        qp.b[0] = -10.0;
        qp.a[(1, 0)] = -1.0;
        qp.a[(1, 1)] = -1.0;
        qp.b[1] = -10.0;
        // x0 + x1 <= -10 and x0 + x1 >= 10
        assert!(matches!(
            qp.solve().expect("runs"),
            QpOutcome::Infeasible(_)
        ));
    }
}
