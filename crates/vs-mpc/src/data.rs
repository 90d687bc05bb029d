//! The workspace of the predictive controller, and the per-frame inputs and
//! outputs.

use crate::config::QpSolver;
use crate::error::Result;
use crate::horizon::{Horizon, twist_of};
use crate::mpc::Mpc;
use crate::qp::QpWorkspace;
use nalgebra::DMatrix;
use vs_geom::{ImagePoint, Pose, Twist};

/// The workspace of an [`Mpc`] (Pinocchio's model/data split): the warm
/// start, the predicted trajectories, the QP's data and the solver, all sized
/// once by [`MpcData::new`]. [`Mpc::solve`] writes into it and, with the
/// dual active-set solver, allocates nothing (what clarabel allocates per
/// solve is measured in the crate's tests and in `docs/vs-mpc.md`).
#[derive(Debug)]
pub struct MpcData {
    /// The current SQP iterate (stacked twists, `6 Nc`).
    pub(crate) u: Vec<f64>,
    /// A trial iterate of the step acceptance.
    pub(crate) u_try: Vec<f64>,
    /// The warm start of the next frame.
    pub(crate) warm: Vec<f64>,
    /// The prediction at `u`, with its Jacobian.
    pub(crate) horizon: Horizon,
    /// The prediction at `u_try`.
    pub(crate) horizon_try: Horizon,
    /// The output offset `d_i = s_i - s_model,i(0)` (x then y per point).
    pub(crate) offset: Vec<f64>,
    /// The bounds of each feature this frame, normalized `(x_min, x_max,
    /// y_min, y_max)`: the margin-narrowed window, widened where needed to
    /// hold the feature's desired position (up to the window itself).
    pub(crate) bounds: Vec<[f64; 4]>,
    /// The tracked reference at steps `1..=Np`: row layout of `Horizon::g`.
    pub(crate) reference: Vec<f64>,
    /// The weighted residuals and Jacobian of the cost.
    pub(crate) e_w: nalgebra::DVector<f64>,
    pub(crate) g_w: DMatrix<f64>,
    /// The QP with hard visibility rows (its data only, with the dual
    /// active set and `slack_weight`).
    pub(crate) qp: QpWorkspace,
    /// The QP with soft visibility rows (`slack_weight`): with clarabel
    /// solved when the hard one is infeasible, with the dual active set the
    /// one solved.
    pub(crate) qp_soft: Option<QpWorkspace>,
    /// True when the last QP solved was the soft one.
    pub(crate) soft_active: bool,
    /// Per-frame joint data copied from the input: `q` and `M` (nq x 6).
    pub(crate) q: Vec<f64>,
    pub(crate) m: DMatrix<f64>,
}

impl MpcData {
    /// Sizes the workspace for `mpc` and sets up the QP solver (this
    /// allocates; the per-frame solve reuses everything).
    pub fn new(mpc: &Mpc) -> Result<Self> {
        let (np, nc, n) = (mpc.config.np, mpc.config.nc, mpc.o_points.len());
        let nx = 6 * nc;
        let (qp, qp_soft) = match mpc.config.solver {
            QpSolver::Clarabel => {
                let qp = QpWorkspace::new(
                    nx,
                    &mpc.structure(false),
                    mpc.config.qp_iterations,
                    mpc.screen_bands(),
                    mpc.config.screen_slots,
                )?;
                let qp_soft = match mpc.config.slack_weight {
                    Some(_) => Some(QpWorkspace::new(
                        nx + mpc.n_slacks(),
                        &mpc.structure(true),
                        mpc.config.qp_iterations,
                        mpc.screen_bands(),
                        mpc.config.screen_slots,
                    )?),
                    None => None,
                };
                (qp, qp_soft)
            }
            QpSolver::DualActiveSet => {
                let (m, iterations) = (mpc.n_constraints(), mpc.config.active_set_iterations);
                match mpc.config.slack_weight {
                    // the hard QP's data, from which the soft QP is built
                    Some(_) => (
                        QpWorkspace::data_only(nx, m),
                        Some(QpWorkspace::dual(
                            nx + mpc.n_slacks(),
                            m + mpc.n_slacks(),
                            iterations,
                        )?),
                    ),
                    None => (QpWorkspace::dual(nx, m, iterations)?, None),
                }
            }
        };
        Ok(Self {
            u: vec![0.0; nx],
            u_try: vec![0.0; nx],
            warm: vec![0.0; nx],
            horizon: Horizon::new(np, nc, n),
            horizon_try: Horizon::new(np, nc, n),
            offset: vec![0.0; 2 * n],
            bounds: vec![mpc.bounds; n],
            reference: vec![0.0; 2 * n * np],
            e_w: nalgebra::DVector::zeros(2 * n * np),
            g_w: DMatrix::zeros(2 * n * np, nx),
            qp,
            qp_soft,
            soft_active: false,
            q: vec![0.0; mpc.joints.len()],
            m: DMatrix::zeros(mpc.joints.len(), 6),
        })
    }

    /// The QP solved last: the hard one, or the soft one when the hard one
    /// was infeasible.
    pub(crate) fn active_qp(&self) -> &QpWorkspace {
        match (&self.qp_soft, self.soft_active) {
            (Some(soft), true) => soft,
            _ => &self.qp,
        }
    }

    /// Forgets the warm start (the next solve starts from zero twists, and
    /// the dual active-set solver from no active row), as at the start of a
    /// new task.
    pub fn reset(&mut self) {
        self.warm.fill(0.0);
        self.qp.reset();
        if let Some(soft) = self.qp_soft.as_mut() {
            soft.reset();
        }
    }

    /// Forgets the dual active-set solver's active sets only (the twists'
    /// warm start is kept): the next QP starts from the unconstrained
    /// minimiser, to measure what the active set's warm start saves.
    pub fn forget_active_sets(&mut self) {
        self.qp.reset();
        if let Some(soft) = self.qp_soft.as_mut() {
            soft.reset();
        }
    }

    /// Sets the warm start to the twist `c_v` held over the control horizon
    /// (what [`Mpc::control`] does after a fallback).
    pub fn warm_start_with(&mut self, c_v: &Twist) {
        let v = c_v.to_vector6();
        for w in self.warm.chunks_exact_mut(6) {
            w.copy_from_slice(v.as_slice());
        }
    }

    /// The twist `j < Nc` of the last solution (`None` past the control
    /// horizon).
    pub fn planned_twist(&self, j: usize) -> Option<Twist> {
        (6 * (j + 1) <= self.u.len()).then(|| twist_of(&self.u, j))
    }

    /// The prediction horizon `Np` this workspace was sized for.
    pub fn horizon_len(&self) -> usize {
        self.horizon.np
    }

    /// Feature `i` as the last solution predicts it at step `k` (`0..=Np`;
    /// step 0 is the current frame), with the output offset: the trajectory
    /// the controller plans. `None` out of range.
    pub fn predicted_feature(&self, k: usize, i: usize) -> Option<ImagePoint> {
        let h = &self.horizon;
        (k <= h.np && i < h.n).then(|| {
            let p = h.point(k, i);
            ImagePoint::new(p.x + self.offset[2 * i], p.y + self.offset[2 * i + 1])
        })
    }

    /// The model pose `c_k M o` the last solution predicts at step `k`.
    pub fn predicted_pose(&self, k: usize) -> Option<Pose> {
        self.horizon.c_m_o.get(k).copied()
    }
}

/// The arm's state for one frame: the joint positions and the map from the
/// camera twist to the joint velocities, `q_dot = M c_v` (see
/// [`crate::JointLimits`] for `M` eye-in-hand and eye-to-hand).
#[derive(Clone, Copy, Debug)]
pub struct JointState<'a> {
    /// Joint positions, one per joint of the model's [`crate::JointLimits`].
    pub q: &'a [f64],
    /// `M`, `nq x 6`.
    pub q_dot_from_c_v: &'a DMatrix<f64>,
}

/// One frame's input of [`Mpc::solve`].
#[derive(Clone, Copy, Debug)]
pub struct MpcInput<'a> {
    /// The estimator's pose model `cMo_m` (the prediction starts there).
    pub c_m_o: Pose,
    /// The desired features `s*`, one per target point.
    pub s_star: &'a [ImagePoint],
    /// The current features the law would use (measured or predicted, from
    /// the estimate). When given, the prediction is offset by
    /// `d = s - s_model(0)` over the whole horizon (the internal-model
    /// correction of Allibert et al.), so that a pose model that does not
    /// reproduce the measurements exactly still keeps the *measured*
    /// features in the window. `None`: no offset.
    pub s_current: Option<&'a [ImagePoint]>,
    /// The joints' state; required when the model has joints, ignored
    /// otherwise.
    pub joints: Option<JointState<'a>>,
}

/// What one frame's solve found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcSolution {
    /// The camera twist to apply now, `U_0` (camera frame, m/s and rad/s).
    pub c_v: Twist,
    /// SQP iterations made (QPs solved).
    pub sqp_iterations: usize,
    /// The QP solver's iterations, summed over the QPs: interior-point
    /// iterations with clarabel, active-set changes (adds and drops, the
    /// warm start's re-added rows included) with the dual active set.
    pub qp_iterations: u32,
    /// QP solves, summed over the QPs: one per QP; with clarabel more when
    /// the hard QP was infeasible (the soft one solved after it) or a
    /// screened QP's solution violated a row left out and the rows were
    /// added (see `screen_band_px` of [`crate::MpcConfig`]).
    pub qp_solves: u32,
    /// The most constraint rows a QP of this frame was solved with (all of
    /// them, [`crate::Mpc::n_constraints`], without screening).
    pub qp_rows: usize,
    /// The cost at the solution.
    pub cost: f64,
    /// The largest excursion of a predicted feature beyond the
    /// margin-narrowed window at the solution (nonlinear prediction, not the
    /// linearised one), pixels; 0 when every feature is inside. (Where a
    /// desired feature lies in the margin, that feature's bound is widened
    /// to hold it.)
    pub max_violation_px: f64,
    /// The largest slack of the last QP, pixels (the larger focal length):
    /// positive only when the hard QP is infeasible (with `slack_weight`);
    /// 0 otherwise (to rounding with the dual active set, which solves the
    /// soft QP directly).
    pub slack_px: f64,
    /// True when the last full SQP step was below `step_tolerance`.
    pub converged: bool,
}

/// Why [`Mpc::control`] used the fallback.
pub type FallbackReason = crate::error::MpcError;

/// What [`Mpc::control`] decided.
#[derive(Clone, Debug, PartialEq)]
pub enum MpcOutcome {
    /// The MPC solved; its twist is applied.
    Solved(MpcSolution),
    /// The MPC failed (infeasible problem, solver failure, a model point
    /// reaching the camera plane over the horizon); the caller's fallback
    /// twist is applied (saturated to the MPC's velocity bounds; zero if it
    /// is not finite).
    Fallback(FallbackReason),
}

/// The twist to apply and where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct MpcOutput {
    /// The camera twist, never NaN.
    pub c_v: Twist,
    /// Solved, or the fallback and why.
    pub outcome: MpcOutcome,
}
