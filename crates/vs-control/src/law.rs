//! The laws (14) and (15) with missing features, and the task sequence they
//! drive.
//!
//! # The frame's solve
//!
//! With `e_i = s_i - s*_i` and a weight `w_i` per feature (1 for `Predict`; 1
//! or 0 for `Drop`; the visibility weight for `Weight`), every law computes
//!
//! `q = (W Lhat)^+ W e`,  `W = diag(w_0, w_0, w_1, w_1, ...)`,
//!
//! and then `c_v = -lambda q` (14) or `e_v = lambda eVc q` (15). Zero rows do
//! not change the pseudo-inverse of the other rows (`[A; 0]^+ = [A^+, 0]`), so
//! `Drop` is `Weight` with 0/1 weights, and the buffers keep their size `2N`
//! whatever the number of features measured.
//!
//! Three paths, cheapest first (the one taken is [`ControlOutput::solve`]):
//!
//! 1. `Desired` with every weight 1: `q = L*^+ e`, with `L*^+` computed once
//!    per task at construction (SVD of `L*`). Below 16 features its columns
//!    are read in one pass over the features, `q = sum_i K_i e_i`; from 16,
//!    `q = P L*^T e` with `P = (L*^T L*)^+` formed at construction and
//!    `L*^T e` summed in one vectorised pass from `s*` and `1/Z*`
//!    (`sums.rs`, on vs-geom's public kernels), so that no `2N`-column matrix is
//!    read per frame. Both passes also give `|e|` and `|e|_inf`.
//! 2. Otherwise the 6 x 6 normal equations `(A^T A) q = A^T b`, `A = W Lhat`,
//!    `b = W e`, accumulated feature by feature (for `Desired` from the
//!    precomputed `L*_i^T L*_i`) and solved by vs-geom's `ldlt_solve6`. For
//!    [`Inverse::Pinv`] the fast path is refused when the pivot ratio is below
//!    `max(1e-8, rcond^2)` (`FAST_PATH_MIN_PIVOT_RATIO`, about `cond(A) = 1e4`);
//!    for [`Inverse::Dls`] the system is `(A^T A + mu^2 I) q = A^T b`.
//! 3. The fall-back: the SVD pseudo-inverse of `[A; D]` (`(2N + 6) x 6`, with
//!    `D = mu I` for damped least squares, whose pseudo-inverse then gives
//!    exactly `(A^T A + mu^2 I)^-1 A^T b`, and `D = 0` otherwise) in
//!    vs-geom's preallocated `PinvWorkspace`, threshold `rcond`.
//!
//! The pivot ratio only bounds the conditioning from one side (a ratio
//! `r` implies `cond(A)^2 >= 1/r`): a small ratio always means poor
//! conditioning, and the SVD is then used; a system whose pivots pass but with
//! a singular value below `rcond sigma_max` would be solved as full rank,
//! which with interaction matrices of points we have not met.

use crate::config::{InteractionChoice, Inverse, MissingPolicy};
use crate::data::{IbvsData, TaskStart};
use crate::error::{ControlError, Result};
use crate::ibvs::{Ibvs, TaskModel};
use crate::mount::Mount;
use crate::sums::{column_pairs_error_product, interaction_error_sums};
use crate::task::{Status, StopOutcome};
use crate::weight::visibility_weight;
use nalgebra::{Matrix2x6, Matrix6, Vector2, Vector6};
use vs_geom::{
    DEFAULT_RCOND, FAST_PATH_MIN_PIVOT_RATIO, FeaturesRef, ImagePoint, MIN_DEPTH, Twist,
    kernels::{Xy, Xyz},
    ldlt_solve6, point_interaction,
};

/// How a frame's `Lhat^+ W e` was computed (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LawSolve {
    /// The inverse of `L*` computed at construction (`Desired`, all weights 1).
    Precomputed,
    /// The 6 x 6 normal equations (well conditioned).
    NormalEquations,
    /// The SVD fall-back, with the numerical rank found.
    Svd {
        /// Singular values kept.
        rank: usize,
    },
    /// No law computed: the frame finished the run.
    Stopped,
}

/// The result of one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    /// The twist to apply: the camera twist in the camera frame (14), or the
    /// end-effector twist in the effector frame (15); saturated. Zero when the
    /// frame finished the run.
    pub twist: Twist,
    /// `||s - s*||_2` over the features used by the law (those with a non-zero
    /// weight; unweighted), for the task served at this frame.
    pub error_norm: f64,
    /// Running, switched task, or finished with an outcome.
    pub status: Status,
    /// The task served by `twist`.
    pub task_index: usize,
    /// The saturation factor applied, in `(0, 1]` (1: not saturated).
    pub saturation: f64,
    /// Features with a non-zero weight.
    pub used_features: usize,
    /// Which path computed `Lhat^+ W e`.
    pub solve: LawSolve,
}

/// The weights of a frame (see `Ibvs::weights`).
struct Weighting {
    used: usize,
    all_one: bool,
    e2: f64,
    desired: Option<DesiredLaw>,
}

/// The law with every weight 1 and `Lhat = L*` (see `Ibvs::desired_law`).
#[derive(Clone, Copy)]
struct DesiredLaw {
    /// `L*^+ e`.
    q: Vector6<f64>,
    /// `|e|^2`.
    sum_sq: f64,
    /// `|e|_inf`.
    max_abs: f64,
}

/// The law's terms before the twist is formed: `q`, the gain and what the
/// output reports.
struct LawTerms {
    /// `q - q0 exp(-mu (t - t0))` (continuity applied).
    q: Vector6<f64>,
    lambda: f64,
    error_norm: f64,
    status: Status,
    used: usize,
    solve: LawSolve,
}

impl Ibvs {
    /// The law of one frame, for the camera's [`Mount`]:
    ///
    /// - eye-in-hand, eq (14): the camera twist (camera frame)
    ///   `c_v = -lambda (W Lhat)^+ W (s - s*)`;
    /// - eye-to-hand, eq (15): the end-effector twist (effector frame)
    ///   `e_v = lambda eVc (W Lhat)^+ W (s - s*)`, for a static camera
    ///   observing a target carried by the effector; the feature motion it
    ///   produces is that of a camera moving with
    ///   `c_v = -cVe e_v = -lambda (W Lhat)^+ W e`, the law (14).
    ///
    /// `features` is the frame's estimate, read without a copy (for example
    /// `vs_predict::EstimatorData::estimate`): `s` per feature (measured or
    /// predicted, normalized coordinates), its depth `Z` (metres) and whether
    /// it was measured; `t` is the time since the start (seconds; used by the
    /// continuity term only). The weights `W` follow [`crate::MissingPolicy`];
    /// `Lhat` follows [`crate::InteractionChoice`] (`Z` is read only by
    /// `Current` and `Mean`). Then the sequence rule ([`crate::StopRule`]) is
    /// applied and the twist saturated. No allocation.
    ///
    /// Errors: a feature count other than [`Ibvs::n_features`]
    /// (`DimensionMismatch` named `"features"`); a non-finite `s` for a feature
    /// the law may use (all of them for `Predict`, the measured ones
    /// otherwise); a non-finite or too small `Z` of a used feature when `Lhat`
    /// depends on it; a non-finite `t` or one before the task's start; a
    /// non-finite `eVc`. A data built for another model is a
    /// `DimensionMismatch`.
    ///
    /// ```
    /// use nalgebra::Point3;
    /// use vs_control::{Ibvs, IbvsConfig, IbvsData, Mount, Status, StopRule, Task};
    /// use vs_geom::{FeatureState, ImagePoint, Pose, VelocityTwistMatrix, project_points};
    /// # fn main() -> Result<(), vs_control::ControlError> {
    /// let o_points = [
    ///     Point3::new(-0.05, -0.05, 0.0), Point3::new(0.05, -0.05, 0.0),
    ///     Point3::new(0.05, 0.05, 0.0), Point3::new(-0.05, 0.05, 0.0),
    /// ];
    /// let task = Task::from_pose(&Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0])?, &o_points)?;
    /// let ibvs = Ibvs::new(IbvsConfig::default(), vec![task], StopRule::default())?;
    /// let mut data = IbvsData::new(&ibvs);
    /// // the target a little further than desired: the camera moves forward
    /// let c_m_o = Pose::from_vector6(&[0.0, 0.0, 0.6, 0.0, 0.0, 0.0])?;
    /// let (mut s, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
    /// project_points(&c_m_o, &o_points, &mut s, &mut z)?;
    /// let features = FeatureState::from_points(&s, &z, &[true; 4])?;
    /// let out = ibvs.control(&mut data, features.view(), 0.0, Mount::EyeInHand)?;
    /// assert_eq!(out.status, Status::Running);
    /// assert!(out.twist.v.z > 0.0 && out.twist.v.x.abs() < 1e-12);
    ///
    /// // the same error seen by a static camera whose frame is the effector's:
    /// // the effector (carrying the target) moves towards the camera
    /// let mut data = IbvsData::new(&ibvs);
    /// let e_v_c = VelocityTwistMatrix::identity();
    /// let e_v = ibvs.control(&mut data, features.view(), 0.0, Mount::EyeToHand { e_v_c: &e_v_c })?;
    /// assert!((e_v.twist.to_vector6() + out.twist.to_vector6()).norm() < 1e-15);
    /// # Ok(()) }
    /// ```
    pub fn control(
        &self,
        data: &mut IbvsData,
        features: FeaturesRef<'_>,
        t: f64,
        mount: Mount<'_>,
    ) -> Result<ControlOutput> {
        match mount {
            Mount::EyeInHand => {
                let terms = self.law(data, &features, t)?;
                let raw = Twist::from_vector6(&(terms.q * -terms.lambda));
                Ok(self.finish_output(data, terms, raw))
            }
            Mount::EyeToHand { e_v_c } => {
                crate::error::check_finite("e_v_c (rotation)", e_v_c.r.as_slice())?;
                crate::error::check_finite("e_v_c (translation)", e_v_c.t.as_slice())?;
                let terms = self.law(data, &features, t)?;
                let raw = e_v_c.apply(&Twist::from_vector6(&(terms.q * terms.lambda)));
                Ok(self.finish_output(data, terms, raw))
            }
        }
    }

    fn finish_output(&self, data: &IbvsData, f: LawTerms, raw: Twist) -> ControlOutput {
        let (twist, saturation) = if f.status.is_finished() {
            (Twist::zero(), 1.0)
        } else {
            raw.saturated(self.config.v_max, self.config.w_max)
        };
        ControlOutput {
            twist,
            error_norm: f.error_norm,
            status: f.status,
            task_index: data.task_index,
            saturation,
            used_features: f.used,
            solve: f.solve,
        }
    }

    fn check_data(&self, data: &IbvsData) -> Result<()> {
        if data.n != self.n || data.n_tasks != self.tasks.len() {
            return Err(ControlError::DimensionMismatch {
                what: "data (built for another model)",
                expected: self.n,
                got: data.n,
            });
        }
        Ok(())
    }

    fn check_inputs(&self, data: &IbvsData, f: &FeaturesRef<'_>, t: f64) -> Result<()> {
        self.check_data(data)?;
        if f.len() != self.n {
            return Err(ControlError::DimensionMismatch {
                what: "features",
                expected: self.n,
                got: f.len(),
            });
        }
        if !t.is_finite() {
            return Err(ControlError::NonFinite {
                what: "t",
                index: 0,
                value: t,
            });
        }
        if let Some(start) = &data.start
            && t < start.t0
            && data.finished.is_none()
        {
            return Err(ControlError::TimeBackwards { t, start: start.t0 });
        }
        Ok(())
    }

    /// The law with every weight 1 and `Lhat = L*` for task `task`:
    /// `q = L*^+ e`, `|e|^2` and `|e|_inf`, with the check that every `s` is
    /// finite. Below `PINV_COLUMNS_BELOW` (16) features, `sum_i K_i e_i` over the
    /// stored columns of `L*^+`; from there, `P L*^T e` with `L*^T e` summed
    /// by the vectorised [`interaction_error_sums`] (both are `L*^+ e`: see
    /// `TaskModel::p`).
    fn desired_law(task: &TaskModel, f: &FeaturesRef<'_>) -> Result<DesiredLaw> {
        let features = Xy::new([f.x(), f.y()])?;
        let (q, sums) = if task.pinv_columns.is_empty() {
            let desired = Xyz::new([&task.x_star, &task.y_star, &task.inv_z_star])?;
            let sums = interaction_error_sums(desired, features)?;
            (task.p * sums.l_t_e, sums)
        } else {
            // K e over the stored columns of L*^+ (its `l_t_e` is K e)
            let desired = Xy::new([&task.x_star, &task.y_star])?;
            let k_e = column_pairs_error_product(&task.pinv_columns, desired, features)?;
            (k_e.l_t_e, k_e)
        };
        let law = DesiredLaw {
            q,
            sum_sq: sums.sum_sq,
            max_abs: sums.max_abs,
        };
        if !law.sum_sq.is_finite() {
            // a non-finite s, or finite ones whose squares overflow (then the
            // norm is infinite and the run diverges)
            if let Some(i) = (0..f.len()).find(|&i| !f.point(i).is_finite()) {
                return Err(Self::non_finite_s(i, &f.point(i)));
            }
        }
        Ok(law)
    }

    /// Fills `data.weights`, checks the values the law will read; returns the
    /// number of features with a non-zero weight, whether all weights are 1,
    /// `||s - s*||^2` over them for task `task`, and, for `Desired` with every
    /// feature used, the law itself (`Self::desired_law`).
    fn weights(
        &self,
        data: &mut IbvsData,
        task: &TaskModel,
        f: &FeaturesRef<'_>,
    ) -> Result<Weighting> {
        let desired = self.config.interaction == InteractionChoice::Desired;
        let policy = self.config.missing;
        let n = self.n;
        let (x, y, z, measured) = (&f.x()[..n], &f.y()[..n], &f.z()[..n], &f.measured()[..n]);
        let s_star = &task.task.s_star[..n];
        if policy == MissingPolicy::Predict {
            // every feature, weight 1
            let (e2, law) = if desired {
                let law = Self::desired_law(task, f)?;
                (law.sum_sq, Some(law))
            } else {
                let mut e2 = 0.0;
                for i in 0..n {
                    let (ex, ey) = (x[i] - s_star[i].x, y[i] - s_star[i].y);
                    if !(ex.is_finite() && ey.is_finite()) {
                        return Err(Self::non_finite_s(i, &f.point(i)));
                    }
                    Self::check_depth(i, z[i])?;
                    e2 += ex * ex + ey * ey;
                }
                (e2, None)
            };
            if !data.weights_all_one {
                data.weights.fill(1.0);
                data.weights_all_one = true;
            }
            return Ok(Weighting {
                used: n,
                all_one: true,
                e2,
                desired: law,
            });
        }
        let weights = &mut data.weights[..n];
        let mut e2 = 0.0;
        let mut used = 0;
        let mut all_one = true;
        for i in 0..n {
            let si = f.point(i);
            let w = if measured[i] {
                if !si.is_finite() {
                    return Err(Self::non_finite_s(i, &si));
                }
                if policy == MissingPolicy::Drop {
                    1.0
                } else {
                    visibility_weight(
                        &self.window,
                        &self.config.camera,
                        self.config.weight_border,
                        &si,
                    )
                }
            } else {
                0.0
            };
            if w > 0.0 {
                used += 1;
                if !desired {
                    Self::check_depth(i, z[i])?;
                }
                let (ex, ey) = (si.x - s_star[i].x, si.y - s_star[i].y);
                e2 += ex * ex + ey * ey;
            }
            all_one &= w == 1.0;
            weights[i] = w;
        }
        data.weights_all_one = all_one;
        Ok(Weighting {
            used,
            all_one,
            e2,
            desired: None,
        })
    }

    #[cold]
    fn non_finite_s(index: usize, s: &ImagePoint) -> ControlError {
        ControlError::NonFinite {
            what: "s",
            index,
            value: if s.x.is_finite() { s.y } else { s.x },
        }
    }

    #[inline]
    fn check_depth(index: usize, z: f64) -> Result<()> {
        if z.is_finite() && z > MIN_DEPTH {
            Ok(())
        } else if z.is_finite() {
            Err(ControlError::DepthTooSmall {
                what: "z",
                index,
                z,
                min: MIN_DEPTH,
            })
        } else {
            Err(ControlError::NonFinite {
                what: "z",
                index,
                value: z,
            })
        }
    }

    fn error_norm(task: &TaskModel, f: &FeaturesRef<'_>, weights: &[f64]) -> f64 {
        let mut acc = 0.0;
        for (((x, y), ss), &w) in f.x().iter().zip(f.y()).zip(&task.task.s_star).zip(weights) {
            if w > 0.0 {
                let (ex, ey) = (x - ss.x, y - ss.y);
                acc += ex * ex + ey * ey;
            }
        }
        acc.sqrt()
    }

    fn stop(data: &mut IbvsData, outcome: StopOutcome, error_norm: f64, used: usize) -> LawTerms {
        data.finished = Some(outcome);
        data.last_error_norm = error_norm;
        data.last_used = used;
        LawTerms {
            q: Vector6::zeros(),
            lambda: 0.0,
            error_norm,
            status: Status::Finished(outcome),
            used,
            solve: LawSolve::Stopped,
        }
    }

    /// Inputs, weights, sequence rule, then the solve.
    fn law(&self, data: &mut IbvsData, f: &FeaturesRef<'_>, t: f64) -> Result<LawTerms> {
        self.check_inputs(data, f, t)?;
        if let Some(outcome) = data.finished {
            let (e, u) = (data.last_error_norm, data.last_used);
            return Ok(Self::stop(data, outcome, e, u));
        }
        let Weighting {
            used,
            all_one,
            e2,
            mut desired,
        } = self.weights(data, &self.tasks[data.task_index], f)?;
        data.iteration += 1;
        let sw = &self.stop;
        let mut error_norm = e2.sqrt();
        if used < self.config.min_points {
            return Ok(Self::stop(
                data,
                StopOutcome::TooFewFeatures,
                error_norm,
                used,
            ));
        }
        if !(error_norm <= sw.diverge_above) {
            return Ok(Self::stop(data, StopOutcome::Diverged, error_norm, used));
        }
        let mut status = Status::Running;
        // with `require_measured`, a frame with a predicted feature does not count
        if error_norm < sw.eps && (!sw.require_measured || f.measured().iter().all(|&m| m)) {
            data.below += 1;
        } else {
            data.below = 0;
        }
        if data.below >= sw.frames {
            if data.task_index + 1 < self.tasks.len() {
                let from = data.task_index;
                data.task_index += 1;
                data.below = 0;
                data.start = None;
                status = Status::TaskSwitched {
                    from,
                    to: data.task_index,
                };
                let next = &self.tasks[data.task_index];
                error_norm = match desired {
                    Some(_) => {
                        let next_law = Self::desired_law(next, f)?;
                        desired = Some(next_law);
                        next_law.sum_sq.sqrt()
                    }
                    None => Self::error_norm(next, f, &data.weights),
                };
                if !(error_norm <= sw.diverge_above) {
                    return Ok(Self::stop(data, StopOutcome::Diverged, error_norm, used));
                }
            } else {
                return Ok(Self::stop(data, StopOutcome::Converged, error_norm, used));
            }
        }
        if data.iteration >= sw.max_iterations {
            return Ok(Self::stop(
                data,
                StopOutcome::IterationLimit,
                error_norm,
                used,
            ));
        }
        let task = &self.tasks[data.task_index];
        let (mut q, solve, x_inf) = self.solve(data, task, f, all_one, desired)?;
        crate::error::check_finite("Lhat^+ e", q.as_slice())?;
        let lambda = self.config.gain.value(x_inf);
        if let Some(mu) = self.config.continuity_mu {
            let start = *data.start.get_or_insert(TaskStart { t0: t, q0: q });
            q -= start.q0 * (-mu * (t - start.t0)).exp();
        }
        data.last_error_norm = error_norm;
        data.last_used = used;
        Ok(LawTerms {
            q,
            lambda,
            error_norm,
            status,
            used,
            solve,
        })
    }

    /// The rows of `Lhat` for feature `i`.
    #[inline]
    fn lhat(&self, task: &TaskModel, i: usize, s: &ImagePoint, z: f64) -> Matrix2x6<f64> {
        match self.config.interaction {
            InteractionChoice::Desired => task.l_star[i],
            InteractionChoice::Current => point_interaction(s, z),
            InteractionChoice::Mean => (point_interaction(s, z) + task.l_star[i]) * 0.5,
        }
    }

    /// `q = (W Lhat)^+ W e` and the infinity norm of `W e`.
    fn solve(
        &self,
        data: &mut IbvsData,
        task: &TaskModel,
        f: &FeaturesRef<'_>,
        all_one: bool,
        desired: Option<DesiredLaw>,
    ) -> Result<(Vector6<f64>, LawSolve, f64)> {
        let s_star = &task.task.s_star;
        let w = &data.weights;
        let mut x_inf = 0.0_f64;
        let (x, y, z) = (f.x(), f.y(), f.z());
        let err = |i: usize| Vector2::new(x[i] - s_star[i].x, y[i] - s_star[i].y);
        if all_one && self.config.interaction == InteractionChoice::Desired {
            // q = L*^+ e, one pass over the features (`Self::desired_law`)
            let law = match desired {
                Some(law) => law,
                None => Self::desired_law(task, f)?,
            };
            return Ok((law.q, LawSolve::Precomputed, law.max_abs));
        }
        let mut ata = Matrix6::zeros();
        let mut atb = Vector6::zeros();
        for i in 0..self.n {
            let wi = w[i];
            if wi <= 0.0 {
                continue;
            }
            let e = err(i);
            x_inf = x_inf.max((e * wi).amax());
            let w2 = wi * wi;
            if self.config.interaction == InteractionChoice::Desired {
                ata += task.gram[i] * w2;
                atb += task.l_star[i].tr_mul(&e) * w2;
            } else {
                let l = self.lhat(task, i, &f.point(i), z[i]);
                ata += l.tr_mul(&l) * w2;
                atb += l.tr_mul(&e) * w2;
            }
        }
        let (rcond, damping) = match self.config.inverse {
            Inverse::Pinv { rcond } => (rcond, 0.0),
            Inverse::Dls { mu } => (DEFAULT_RCOND, mu),
        };
        let threshold = if damping > 0.0 {
            for k in 0..6 {
                ata[(k, k)] += damping * damping;
            }
            0.0
        } else {
            FAST_PATH_MIN_PIVOT_RATIO.max(rcond * rcond)
        };
        if let Ok(q) = ldlt_solve6(&ata, &atb, threshold) {
            return Ok((q, LawSolve::NormalEquations, x_inf));
        }
        // SVD fall-back on [W L; D] (zero rows for zero weights).
        let n = self.n;
        for i in 0..n {
            let wi = data.weights[i];
            let (l, e) = if wi > 0.0 {
                (self.lhat(task, i, &f.point(i), z[i]) * wi, err(i) * wi)
            } else {
                (Matrix2x6::zeros(), Vector2::zeros())
            };
            data.a.fixed_view_mut::<2, 6>(2 * i, 0).copy_from(&l);
            data.b[2 * i] = e.x;
            data.b[2 * i + 1] = e.y;
        }
        for r in 0..6 {
            for c in 0..6 {
                data.a[(2 * n + r, c)] = if r == c { damping } else { 0.0 };
            }
            data.b[2 * n + r] = 0.0;
        }
        let rank = data.ws.compute(&data.a, rcond, &mut data.a_pinv)?;
        let mut q = Vector6::zeros();
        for (j, &bj) in data.b.iter().enumerate() {
            q += data.a_pinv.fixed_view::<6, 1>(0, j) * bj;
        }
        Ok((q, LawSolve::Svd { rank }, x_inf))
    }
}
