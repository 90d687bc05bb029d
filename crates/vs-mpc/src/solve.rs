//! One frame of the predictive controller: sequential quadratic programming
//! on the horizon's prediction, each QP solved by the dual active set of
//! [`crate::dual`] (the default) or by clarabel.
//!
//! With `U` the stacked twists (`6 Nc`), `s_k(U)` the predicted features
//! ([`crate::horizon`]) offset by `d`, `r_k` the tracked reference (`s*`, or
//! the exponential reference trajectory) and `w_k` the step weights
//! (`feature_weight`, `terminal_weight` at `k = Np`):
//!
//! `J(U) = sum_{k=1..Np} w_k |s_k(U) + d - r_k|^2 + sum_j (r_v |v_j|^2 + r_w |w_j|^2)`,
//!
//! subject to the rows listed in [`crate::Mpc`]. Each SQP iteration
//! linearises `s_k(U + delta) = s_k(U) + G_k delta` (the analytic Jacobian)
//! and solves the QP in `x = U + delta`:
//!
//! `P = 2 (sum_k w_k G_k^T G_k + R)`, `q = 2 sum_k w_k G_k^T (e_k - G_k U)`,
//! `e_k = s_k(U) + d - r_k`,
//!
//! visibility rows `G_k x <= x_max - (s_k + d - G_k U)` (and the three
//! others), the velocity and joint rows being linear in `x` already. The step
//! `x - U` is accepted with a backtracking on the exact L1 merit function
//! `J(U) + mu sum max(0, violation)` (`mu` above the largest QP multiplier),
//! halving the step up to three times. The first iterate is the previous
//! frame's solution shifted by one step (`U_j <- U_{j+1}`, the last held),
//! clipped to the velocity bounds.

use crate::config::QpSolver;
use crate::data::{MpcData, MpcInput, MpcOutcome, MpcOutput, MpcSolution};
use crate::error::{MpcError, Result};
use crate::horizon::{Horizon, twist_of};
use crate::mpc::Mpc;
use crate::qp::{QpOutcome, QpWorkspace};
use vs_geom::Twist;

/// Backtracking factors tried on an SQP step.
const STEP_FRACTIONS: [f64; 4] = [1.0, 0.5, 0.25, 0.125];

/// A trial iterate may not raise the largest violation above the current
/// one or this (pixels for the features, the rows' units for the linear
/// rows), whichever is larger: an iterate that starts feasible stays
/// feasible to this tolerance (a feasible SQP), so that the plan returned
/// after a few iterations keeps the features in the window even when the
/// SQP has not converged.
const VIOLATION_TOLERANCE: f64 = 0.1;

/// The cost, L1 violation and largest violation of one iterate.
#[derive(Clone, Copy, Debug)]
struct Evaluation {
    /// `J`.
    cost: f64,
    /// The soft visibility penalty `sum_k rho v_k + beta v_k^2`, `v_k` the
    /// largest excursion at step `k` (the slack the step needs); 0 with hard
    /// constraints.
    penalty: f64,
    /// The L1 violation of the hard rows.
    viol: f64,
    /// The largest violation (pixels for the features).
    worst: f64,
}

/// What the SQP of one frame did, for [`MpcSolution`].
#[derive(Clone, Copy, Debug, Default)]
struct SqpStats {
    sqp_iterations: usize,
    qp_iterations: u32,
    qp_solves: u32,
    rows_max: usize,
    slack_px: f64,
    converged: bool,
}

impl SqpStats {
    /// Adds a QP's solves, iterations and rows.
    fn count(&mut self, qp: &QpWorkspace) {
        self.qp_solves += qp.solves;
        self.qp_iterations += qp.iterations;
        self.rows_max = self.rows_max.max(qp.rows_solved);
    }
}

impl Mpc {
    /// The cost `J`, the L1 violation (normalized units for the features,
    /// the rows' own units for the linear rows) and the largest violation
    /// (pixels for the features, the rows' units otherwise) of a prediction
    /// at `u`.
    #[inline(never)]
    fn evaluate(&self, data: &MpcData, h: &Horizon, u: &[f64]) -> Evaluation {
        let n = self.o_points.len();
        let (px, py) = (self.camera.px, self.camera.py);
        let soft = self.config.slack_weight;
        let mut cost = 0.0;
        let mut viol = 0.0;
        let mut penalty = 0.0;
        let mut worst: f64 = 0.0;
        for k in 1..=self.config.np {
            let w = self.step_weight(k);
            // the largest excursion of step k, the slack it needs
            let mut step_max: f64 = 0.0;
            for i in 0..n {
                let [x_lo, x_hi, y_lo, y_hi] = data.bounds[i];
                let p = h.point(k, i);
                let x = p.x + data.offset[2 * i];
                let y = p.y + data.offset[2 * i + 1];
                let row = 2 * ((k - 1) * n + i);
                let ex = x - data.reference[row];
                let ey = y - data.reference[row + 1];
                cost += w * (ex * ex + ey * ey);
                let (vx, vy) = (
                    (x - x_hi).max(x_lo - x).max(0.0),
                    (y - y_hi).max(y_lo - y).max(0.0),
                );
                step_max = step_max.max(vx).max(vy);
                if soft.is_none() {
                    viol += vx + vy;
                }
                worst = worst.max(px * vx).max(py * vy);
            }
            if let Some(rho) = soft {
                penalty += rho * step_max + self.config.slack_quadratic * step_max * step_max;
            }
        }
        for j in 0..self.config.nc {
            let t = twist_of(u, j);
            cost += self.config.effort_v * t.v.norm_squared()
                + self.config.effort_w * t.w.norm_squared();
        }
        // the linear rows (velocity, joints) of the hard QP, constant over
        // the frame
        let qp = &data.qp;
        for r in self.n_visibility_rows()..qp.m {
            let mut ax = 0.0;
            for (c, uc) in u.iter().enumerate() {
                ax += qp.a[(r, c)] * uc;
            }
            let v = (ax - qp.b[r]).max(0.0);
            viol += v;
            worst = worst.max(v);
        }
        Evaluation {
            cost,
            penalty,
            viol,
            worst,
        }
    }

    /// One frame of the predictive controller (module docs of `solve`): the
    /// twists over the control horizon that minimise the predicted feature
    /// errors under the visibility, velocity and joint constraints; returns
    /// the twist to apply now. The plan is then in `data`
    /// ([`MpcData::predicted_feature`], [`MpcData::planned_twist`]) and the
    /// next frame warm-starts from it.
    ///
    /// Errors: inputs of the wrong size or not finite; a model point at or
    /// behind the camera over the horizon even for zero twists
    /// ([`MpcError::PointBehindCamera`]); an infeasible first QP
    /// ([`MpcError::Infeasible`]: with hard rows, or with `slack_weight` the
    /// soft QP infeasible too); a solver failure at the first QP
    /// ([`MpcError::SolverFailed`]). A later QP that fails ends the SQP at
    /// the last accepted iterate. On error the warm start is kept.
    pub fn solve(&self, data: &mut MpcData, input: &MpcInput<'_>) -> Result<MpcSolution> {
        self.check_input(data, input)?;
        self.feature_bounds(data, input.s_star);
        // the first iterate: the shifted warm start, clipped to the bounds
        data.u.copy_from_slice(&data.warm);
        self.clip_to_bounds(&mut data.u);
        if data
            .horizon
            .predict(&input.c_m_o, &self.o_points, &data.u, self.tau, true)
            .is_err()
        {
            // the warm start drives a point through the camera plane: start
            // from rest instead
            data.u.fill(0.0);
            data.horizon
                .predict(&input.c_m_o, &self.o_points, &data.u, self.tau, true)?;
        }
        self.offset_and_reference(data, input);
        self.fill_linear_rows(data);
        let mut st = SqpStats::default();
        let current = self.sqp(data, input, &mut st)?;
        // the warm start of the next frame: shifted by one step
        let nc = self.config.nc;
        for j in 0..nc {
            let src = (j + 1).min(nc - 1);
            for c in 0..6 {
                data.warm[6 * j + c] = data.u[6 * src + c];
            }
        }
        let c_v = twist_of(&data.u, 0);
        if c_v.check_finite().is_err() {
            return Err(MpcError::SolverFailed {
                status: "non-finite twist",
                iteration: st.sqp_iterations,
            });
        }
        Ok(MpcSolution {
            c_v,
            sqp_iterations: st.sqp_iterations,
            qp_iterations: st.qp_iterations,
            qp_solves: st.qp_solves,
            qp_rows: st.rows_max,
            cost: current.cost,
            max_violation_px: self.max_violation_px(data),
            slack_px: st.slack_px,
            converged: st.converged,
        })
    }

    /// The QP of the current linearisation (in `data.qp`): with clarabel
    /// the hard QP, and the soft one built from it only when the hard one is
    /// infeasible (where the hard QP is feasible the soft one has its
    /// solution, the exact penalty, so the soft QP and its twice as many
    /// interior-point iterations are spent only where needed); with the dual
    /// active set and `slack_weight`, the soft QP alone (its slacks' rows are
    /// in its warm-started active set: one QP per SQP iteration).
    #[inline(never)]
    fn solve_qp(&self, data: &mut MpcData, st: &mut SqpStats) -> Result<QpOutcome> {
        data.soft_active = false;
        let direct_soft = self.config.solver == QpSolver::DualActiveSet;
        let mut outcome = if direct_soft && data.qp_soft.is_some() {
            QpOutcome::Infeasible("not solved")
        } else {
            let o = data.qp.solve(&data.u)?;
            st.count(&data.qp);
            o
        };
        if let (QpOutcome::Infeasible(_), Some(rho), Some(soft_qp)) =
            (outcome, self.config.slack_weight, data.qp_soft.as_mut())
        {
            self.fill_soft(&data.qp, soft_qp, rho);
            outcome = soft_qp.solve(&data.u)?;
            st.count(soft_qp);
            data.soft_active = true;
        }
        Ok(outcome)
    }

    /// The SQP iterations of one frame from `data.u` (module docs): each
    /// linearises, solves the QP and accepts a fraction of its step on the
    /// exact penalty merit; returns the evaluation of the last iterate.
    fn sqp(
        &self,
        data: &mut MpcData,
        input: &MpcInput<'_>,
        st: &mut SqpStats,
    ) -> Result<Evaluation> {
        let soft = self.config.slack_weight.is_some();
        let nc = self.config.nc;
        let mut current = self.evaluate(data, &data.horizon, &data.u);
        let mut mu: f64 = 0.0;
        for it in 0..self.config.sqp_iterations {
            self.fill_linearisation(data);
            let outcome = self.solve_qp(data, st)?;
            st.sqp_iterations += 1;
            match outcome {
                QpOutcome::Solved => {}
                QpOutcome::Infeasible(status) if it == 0 => {
                    return Err(MpcError::Infeasible { status });
                }
                QpOutcome::Failed(status) if it == 0 => {
                    return Err(MpcError::SolverFailed {
                        status,
                        iteration: it,
                    });
                }
                _ => break,
            }
            // the exact-penalty weight of the hard rows: above each of their
            // multipliers (with soft visibility the visibility rows are in
            // the merit through their own exact penalty, `penalty`)
            let hard = if soft {
                self.n_visibility_rows()..data.qp.m
            } else {
                0..data.qp.m
            };
            let z_max = data.active_qp().z[hard]
                .iter()
                .fold(0.0f64, |a, &b| a.max(b));
            mu = mu.max(2.0 * z_max + 1e-6);
            // the trial's Jacobian is needed only by a next SQP iteration
            // (the next frame predicts afresh)
            let jacobian = it + 1 < self.config.sqp_iterations;
            let Some((alpha, t)) = self.line_search(data, input, &current, mu, jacobian) else {
                break;
            };
            let scale = self.camera.px.max(self.camera.py);
            st.slack_px = data.active_qp().x[6 * nc..]
                .iter()
                .fold(0.0f64, |a, &s| a.max(scale * s));
            let step = data
                .u
                .iter()
                .zip(&data.u_try)
                .fold(0.0f64, |a, (u, t)| a.max((u - t).abs()));
            core::mem::swap(&mut data.u, &mut data.u_try);
            core::mem::swap(&mut data.horizon, &mut data.horizon_try);
            current = t;
            if alpha == 1.0 && step < self.config.step_tolerance {
                st.converged = true;
                break;
            }
        }
        Ok(current)
    }

    /// The backtracking on the QP's step `x - u` (into `data.u_try` and
    /// `data.horizon_try`): the first fraction whose trial decreases the
    /// merit `J + P + mu viol` (rounding slack 1e-12 relative) without
    /// raising the largest violation above the current one or
    /// [`VIOLATION_TOLERANCE`]; `None` when no fraction is accepted. The
    /// trial's Jacobian is computed only with `jacobian`.
    #[inline(never)]
    fn line_search(
        &self,
        data: &mut MpcData,
        input: &MpcInput<'_>,
        current: &Evaluation,
        mu: f64,
        jacobian: bool,
    ) -> Option<(f64, Evaluation)> {
        let merit = current.cost + current.penalty + mu * current.viol;
        let worst_allowed = current.worst.max(VIOLATION_TOLERANCE);
        for &alpha in &STEP_FRACTIONS {
            for c in 0..data.u.len() {
                let x = data.active_qp().x[c];
                data.u_try[c] = data.u[c] + alpha * (x - data.u[c]);
            }
            if data
                .horizon_try
                .predict(
                    &input.c_m_o,
                    &self.o_points,
                    &data.u_try,
                    self.tau,
                    jacobian,
                )
                .is_err()
            {
                continue;
            }
            let t = self.evaluate(data, &data.horizon_try, &data.u_try);
            if t.cost + t.penalty + mu * t.viol <= merit + 1e-12 * merit.abs()
                && t.worst <= worst_allowed
            {
                return Some((alpha, t));
            }
        }
        None
    }

    /// The largest excursion, in pixels, of a predicted feature (with the
    /// offset) beyond the margin-narrowed window, over steps `1..=Np`.
    pub(crate) fn max_violation_px(&self, data: &MpcData) -> f64 {
        let mut worst: f64 = 0.0;
        for k in 1..=self.config.np {
            for i in 0..self.o_points.len() {
                let [x_lo, x_hi, y_lo, y_hi] = data.bounds[i];
                let p = data.horizon.point(k, i);
                let x = p.x + data.offset[2 * i];
                let y = p.y + data.offset[2 * i + 1];
                worst = worst
                    .max(self.camera.px * (x - x_hi))
                    .max(self.camera.px * (x_lo - x))
                    .max(self.camera.py * (y - y_hi))
                    .max(self.camera.py * (y_lo - y));
            }
        }
        worst
    }

    /// [`Mpc::solve`] with the documented safe fallback: when the solve
    /// fails for any reason, the caller's `fallback` twist (the IBVS law (14)
    /// with prediction, typically) is applied instead, saturated to the
    /// velocity bounds by one factor (its direction kept), or the zero twist
    /// if it is not finite; the warm start becomes that twist held. Never
    /// panics, never returns a NaN twist.
    pub fn control(&self, data: &mut MpcData, input: &MpcInput<'_>, fallback: &Twist) -> MpcOutput {
        match self.solve(data, input) {
            Ok(sol) => MpcOutput {
                c_v: sol.c_v,
                outcome: MpcOutcome::Solved(sol),
            },
            Err(e) => {
                let c_v = if fallback.check_finite().is_ok() {
                    fallback.saturated(self.config.v_max, self.config.w_max).0
                } else {
                    Twist::zero()
                };
                data.warm_start_with(&c_v);
                MpcOutput {
                    c_v,
                    outcome: MpcOutcome::Fallback(e),
                }
            }
        }
    }
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{JointLimits, MpcConfig, QpSolver};
    use crate::data::{JointState, MpcData, MpcInput};
    use crate::qp::{QpOutcome, QpWorkspace};
    use nalgebra::{DMatrix, Point3};
    use proptest::prelude::*;
    use vs_geom::{CameraIntrinsics, ImagePoint, ImageWindow, Pose, project_points};

    /// The KKT residuals of the last QP held in `data`: stationarity
    /// `|P x + q + A^T z|_inf`, primal feasibility `max (A x - b)`, dual
    /// feasibility `-min z`, complementarity `max |z_i (b - A x)_i|`.
    fn kkt(data: &MpcData) -> [f64; 4] {
        kkt_of(data.active_qp())
    }

    fn kkt_of(qp: &crate::qp::QpWorkspace) -> [f64; 4] {
        let x = nalgebra::DVector::from_column_slice(&qp.x);
        let z = nalgebra::DVector::from_column_slice(&qp.z);
        let q = nalgebra::DVector::from_column_slice(&qp.q);
        let b = nalgebra::DVector::from_column_slice(&qp.b);
        let stat = (&qp.p * &x + q + qp.a.transpose() * &z).amax();
        let slack = b - &qp.a * &x;
        let primal = slack.iter().fold(0.0f64, |a, &s| a.max(-s));
        let dual = z.iter().fold(0.0f64, |a, &v| a.max(-v));
        let comp = slack
            .iter()
            .zip(z.iter())
            .fold(0.0f64, |a, (s, v)| a.max((s * v).abs()));
        [stat, primal, dual, comp]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(40))]

        /// On random problems (poses, desired poses, horizons, with and
        /// without joints) the QP's solution satisfies the KKT conditions,
        /// with either solver: clarabel stops when its relative gap and
        /// residuals are below 1e-8 of the data's norms (entries of order 1
        /// to 10 here, a few hundred rows), so stationarity and
        /// complementarity within 1e-6 and feasibility within 1e-7 hold with
        /// margin; the dual active set is exact to rounding.
        #[test]
        fn kkt_residuals_are_small(x in prop::array::uniform6(-1.0..1.0f64),
                                   d in prop::array::uniform6(-1.0..1.0f64),
                                   np in 1usize..15, nc in 1usize..4, arm in any::<bool>(),
                                   soft in any::<bool>(), dual in any::<bool>(),
                                   m_entries in prop::collection::vec(-1.0..1.0f64, 36)) {
            let nc = nc.min(np);
            let o = vec![
                Point3::new(-0.05, -0.05, 0.0), Point3::new(0.05, -0.05, 0.0),
                Point3::new(0.05, 0.05, 0.0), Point3::new(-0.05, 0.05, 0.0),
            ];
            let cam = CameraIntrinsics::default();
            let window = ImageWindow::centered_normalized(&cam, 0.2, 0.2).expect("window");
            let limits = if arm {
                JointLimits { q_min: vec![-0.5; 6], q_max: vec![0.5; 6], q_dot_max: vec![0.8; 6] }
            } else {
                JointLimits::default()
            };
            let slack_weight = soft.then_some(1e3);
            let solver = if dual { QpSolver::DualActiveSet } else { QpSolver::Clarabel };
            let config = MpcConfig { np, nc, sqp_iterations: 1, slack_weight, solver, ..Default::default() };
            let mpc = Mpc::new(config, o.clone(), cam, window, 0.04, limits).expect("model");
            let mut data = MpcData::new(&mpc).expect("data");
            let c_m_o = Pose::from_vector6(&[0.1 * x[0], 0.1 * x[1], 0.9 + 0.3 * x[2], 0.3 * x[3], 0.3 * x[4], 0.5 * x[5]]).expect("pose");
            let desired = Pose::from_vector6(&[0.03 * d[0], 0.03 * d[1], 0.5 + 0.1 * d[2], 0.1 * d[3], 0.1 * d[4], 0.5 * d[5]]).expect("pose");
            let (mut s_star, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
            project_points(&desired, &o, &mut s_star, &mut z).expect("in front");
            let m = DMatrix::from_column_slice(6, 6, &m_entries);
            let q = [0.1 * x[0], -0.2 * x[1], 0.0, 0.3 * d[0], 0.0, 0.1];
            let joints = arm.then_some(JointState { q: &q, q_dot_from_c_v: &m });
            let input = MpcInput { c_m_o, s_star: &s_star, s_current: None, joints };
            match mpc.solve(&mut data, &input) {
                Ok(_) => {
                    let [stat, primal, dual, comp] = kkt(&data);
                    prop_assert!(stat < 1e-6, "stationarity {stat}");
                    prop_assert!(primal < 1e-7, "primal {primal}");
                    prop_assert!(dual < 1e-7, "dual {dual}");
                    prop_assert!(comp < 1e-6, "complementarity {comp}");
                }
                // hard rows and a start with a feature outside the window:
                // infeasible, said so (soft rows are always feasible here: the
                // joints start within their limits and u = 0 meets the rest)
                Err(MpcError::Infeasible { .. }) if !soft => {
                    let [x_lo, x_hi, y_lo, y_hi] = mpc.bounds;
                    let outside = (0..4).any(|i| {
                        let p = data.horizon.point(0, i);
                        p.x < x_lo || p.x > x_hi || p.y < y_lo || p.y > y_hi
                    });
                    // with every feature inside, u = 0 is feasible (joints start within
                    // their limits)
                    prop_assert!(outside, "infeasible with every feature inside");
                }
                Err(e) => prop_assert!(false, "{e}"),
            }
        }

        /// Soft visibility constraints are an exact penalty: on random
        /// problems (starts partly outside windows of half-size 0.08 to 0.25,
        /// random goals, `Np` 1..14, `Nc` 1..3, screened), when the hard QP is
        /// feasible the sum of its multipliers over each step's visibility
        /// rows is below the default weight `rho = 1e3` (the condition of
        /// exactness), and the soft QP built from it at the same
        /// linearisation has zero slacks (below 1e-3 px: the interior point
        /// stops with `sigma_k (rho - sum lambda)` of the order of its gap
        /// tolerance 1e-8, so `sigma_k` below 1e-8 normalized, 1e-5 px), the
        /// hard QP's objective (1e-6 relative, as for the screening) and
        /// small KKT residuals (the tolerances of `kkt_residuals_are_small`):
        /// solving the hard QP first, and the soft one only when it is
        /// infeasible, changes nothing but the time. When the hard QP is
        /// infeasible, `solve` solves the soft one: a positive slack, a
        /// finite twist, small KKT residuals. The dual active set, which
        /// solves the soft QP directly, gives the same: zero slacks (below
        /// 1e-6 px: its solution is exact to rounding) and the hard QP's
        /// objective where the hard QP is feasible, the soft QP's objective
        /// where it is not.
        #[test]
        fn slacks_are_zero_when_the_hard_problem_is_feasible(
            x in prop::array::uniform6(-1.0..1.0f64),
            d in prop::array::uniform6(-1.0..1.0f64),
            np in 1usize..15, nc in 1usize..4, half in 0.08..0.25f64) {
            let nc = nc.min(np);
            let o = vec![
                Point3::new(-0.05, -0.05, 0.0), Point3::new(0.05, -0.05, 0.0),
                Point3::new(0.05, 0.05, 0.0), Point3::new(-0.05, 0.05, 0.0),
            ];
            let cam = CameraIntrinsics::default();
            let window = ImageWindow::centered_normalized(&cam, half, half).expect("window");
            let soft = MpcConfig { np, nc, solver: QpSolver::Clarabel, ..Default::default() };
            let hard = MpcConfig { slack_weight: None, ..soft };
            let direct = MpcConfig { solver: QpSolver::DualActiveSet, ..soft };
            let rho = soft.slack_weight.expect("soft by default");
            let c_m_o = Pose::from_vector6(&[0.15 * x[0], 0.15 * x[1], 0.9 + 0.3 * x[2], 0.3 * x[3], 0.3 * x[4], 0.5 * x[5]]).expect("pose");
            let desired = Pose::from_vector6(&[0.05 * d[0], 0.05 * d[1], 0.5 + 0.1 * d[2], 0.2 * d[3], 0.2 * d[4], 0.5 * d[5]]).expect("pose");
            let (mut s_star, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
            project_points(&desired, &o, &mut s_star, &mut z).expect("in front");
            let input = MpcInput { c_m_o, s_star: &s_star, s_current: None, joints: None };
            let mpc_s = Mpc::new(soft, o.clone(), cam, window, 0.04, JointLimits::default()).expect("model");
            let mpc_h = Mpc::new(hard, o, cam, window, 0.04, JointLimits::default()).expect("model");
            let mut data_s = MpcData::new(&mpc_s).expect("data");
            let mut data_h = MpcData::new(&mpc_h).expect("data");
            let mpc_d = Mpc::new(direct, mpc_s.o_points.clone(), cam, window, 0.04, JointLimits::default()).expect("model");
            let mut data_d = MpcData::new(&mpc_d).expect("data");
            let rs = mpc_s.solve(&mut data_s, &input);
            let rh = mpc_h.solve(&mut data_h, &input);
            let rd = mpc_d.solve(&mut data_d, &input);
            let objective = |qp: &QpWorkspace| {
                let x = nalgebra::DVector::from_column_slice(&qp.x);
                let q = nalgebra::DVector::from_column_slice(&qp.q);
                0.5 * x.dot(&(&qp.p * &x)) + q.dot(&x)
            };
            // complementarity relative to the objective: clarabel's duality
            // gap tolerance (1e-8) is relative to the objective, which the
            // slacks' cost `rho sigma` raises to tens or hundreds when the
            // hard QP is infeasible (multipliers up to rho = 1e3)
            let small = |r: [f64; 4], f: f64| {
                r[0] < 1e-6 && r[1] < 1e-7 && r[2] < 1e-7 && r[3] < 1e-6 * (1.0 + f.abs())
            };
            let fd = objective(data_d.active_qp());
            match (rs, rh) {
                (Ok(a), Ok(_)) => {
                    let d = rd.expect("the dual active set solves the soft QP");
                    prop_assert!(d.slack_px < 1e-6, "slack {} px", d.slack_px);
                    let fh = objective(&data_h.qp);
                    prop_assert!((fd - fh).abs() < 1e-6 * (1.0 + fh.abs()), "objective {fd} vs {fh}");
                    prop_assert!(!data_s.soft_active && a.slack_px == 0.0);
                    let per_step = 4 * 4;
                    let largest = data_h.qp.z[..mpc_h.n_visibility_rows()]
                        .chunks(per_step)
                        .map(|c| c.iter().sum::<f64>())
                        .fold(0.0f64, f64::max);
                    prop_assert!(largest < rho, "multipliers of a step sum to {largest}");
                    // the soft QP at the hard QP's linearisation
                    let soft_qp = data_s.qp_soft.as_mut().expect("soft workspace");
                    mpc_s.fill_soft(&data_h.qp, soft_qp, rho);
                    prop_assert_eq!(soft_qp.solve(&data_h.u).expect("runs"), QpOutcome::Solved);
                    let slack_px = soft_qp.x[6 * nc..].iter().fold(0.0f64, |m, &s| m.max(800.0 * s));
                    prop_assert!(slack_px < 1e-3, "slack {slack_px} px");
                    let (fs, fh) = (objective(soft_qp), objective(&data_h.qp));
                    prop_assert!((fs - fh).abs() < 1e-6 * (1.0 + fh.abs()), "objective {fs} vs {fh}");
                    let r = kkt_of(soft_qp);
                    prop_assert!(small(r, fs), "{r:?}");
                }
                (Ok(a), Err(MpcError::Infeasible { .. })) => {
                    prop_assert!(data_s.soft_active && a.slack_px > 0.0);
                    prop_assert!(a.c_v.check_finite().is_ok());
                    let r = kkt(&data_s);
                    let f = objective(data_s.active_qp());
                    prop_assert!(small(r, f), "{r:?}, objective {f}");
                    let d = rd.expect("the dual active set solves the soft QP");
                    prop_assert!(d.slack_px > 0.0);
                    prop_assert!((fd - f).abs() < 1e-6 * (1.0 + f.abs()), "objective {fd} vs {f}");
                }
                (a, b) => prop_assert!(false, "soft {a:?}, hard {b:?}"),
            }
        }

        /// Screening (the reduced QP over the rows near the border, rows it
        /// violates added and the QP solved again) gives the full QP's
        /// solution: the KKT conditions of the full QP hold (zero multipliers
        /// on the rows left out; tolerances of `kkt_residuals_are_small`) and
        /// the objective is the full QP's within 1e-6 relative (both stop at
        /// a relative duality gap of 1e-8; the twists themselves are not
        /// compared: along the weak direction of `P`, eigenvalue 2e-6 from the
        /// effort weight, a gap of 1e-8 leaves them free to about 1e-5 or more). A band
        /// of 0 px selects only the rows already violated, so that the
        /// constraint generation must add the others itself.
        #[test]
        fn screening_gives_the_full_qp(x in prop::array::uniform6(-1.0..1.0f64),
                                       d in prop::array::uniform6(-1.0..1.0f64),
                                       np in 1usize..15, nc in 1usize..4,
                                       band in prop::sample::select(vec![0.0, 5.0, 20.0, 80.0]),
                                       slots in 1usize..40) {
            let nc = nc.min(np);
            let o = vec![
                Point3::new(-0.05, -0.05, 0.0), Point3::new(0.05, -0.05, 0.0),
                Point3::new(0.05, 0.05, 0.0), Point3::new(-0.05, 0.05, 0.0),
            ];
            let cam = CameraIntrinsics::default();
            let window = ImageWindow::centered_normalized(&cam, 0.15, 0.15).expect("window");
            let screened = MpcConfig { np, nc, sqp_iterations: 1, screen_band_px: Some(band), screen_slots: slots, solver: QpSolver::Clarabel, ..Default::default() };
            let full = MpcConfig { screen_band_px: None, ..screened };
            let c_m_o = Pose::from_vector6(&[0.1 * x[0], 0.1 * x[1], 0.9 + 0.3 * x[2], 0.3 * x[3], 0.3 * x[4], 0.5 * x[5]]).expect("pose");
            let desired = Pose::from_vector6(&[0.05 * d[0], 0.05 * d[1], 0.5 + 0.1 * d[2], 0.2 * d[3], 0.2 * d[4], 0.5 * d[5]]).expect("pose");
            let (mut s_star, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
            project_points(&desired, &o, &mut s_star, &mut z).expect("in front");
            let input = MpcInput { c_m_o, s_star: &s_star, s_current: None, joints: None };
            let mpc_s = Mpc::new(screened, o.clone(), cam, window, 0.04, JointLimits::default()).expect("model");
            let mpc_f = Mpc::new(full, o, cam, window, 0.04, JointLimits::default()).expect("model");
            let mut data_s = MpcData::new(&mpc_s).expect("data");
            let mut data_f = MpcData::new(&mpc_f).expect("data");
            let rs = mpc_s.solve(&mut data_s, &input);
            let rf = mpc_f.solve(&mut data_f, &input);
            match (rs, rf) {
                (Ok(a), Ok(b)) => {
                    let f = |d: &MpcData| {
                        let x = nalgebra::DVector::from_column_slice(&d.qp.x);
                        let q = nalgebra::DVector::from_column_slice(&d.qp.q);
                        0.5 * x.dot(&(&d.qp.p * &x)) + q.dot(&x)
                    };
                    let (fs, ff) = (f(&data_s), f(&data_f));
                    prop_assert!((fs - ff).abs() < 1e-6 * (1.0 + ff.abs()), "objective {fs} vs {ff}");
                    prop_assert!(a.qp_rows <= b.qp_rows);
                    let [stat, primal, dual, comp] = kkt(&data_s);
                    prop_assert!(stat < 1e-6, "stationarity {stat}");
                    prop_assert!(primal < 1e-7, "primal {primal}");
                    prop_assert!(dual < 1e-7, "dual {dual}");
                    prop_assert!(comp < 1e-6, "complementarity {comp}");
                }
                (Err(MpcError::Infeasible { .. }), Err(MpcError::Infeasible { .. })) => {}
                (a, b) => prop_assert!(false, "screened {a:?}, full {b:?}"),
            }
        }
    }
}
