//! Correction in the pose, eqs (10)(11): Gauss-Newton on the pose model over
//! the measured rows (see the parent module's docs), then the commit (11).

use super::image::show_measurements;
use super::robust::{Step, weighted_step};
use super::step_control::{StepTrial, TrialOutcome};
use crate::error::{PredictError, Result};
use crate::estimator::{Estimator, EstimatorData};
use crate::fused::solve_measured;
use crate::measurements::Measurements;
use crate::report::FallbackReason;
use crate::scheme::Prediction;
use crate::workspace::{MeasuredRows, Source};
use nalgebra::Vector6;
use vs_geom::Pose;
use vs_geom::kernels::reduce::residual_sum_sq;
use vs_geom::kernels::{Xy, Xyz};

/// The result of the Gauss-Newton iterations of (10) that a correction
/// accepted: the pose model reached and what the report and the commit (11)
/// need of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PoseUpdate {
    /// The pose model `cMo_m` reached.
    pub(crate) c_m_o: Pose,
    /// RMS over the 2M measured coordinates of `s - f_s(x_m)` at it.
    pub(crate) residual: f64,
    /// Gauss-Newton updates applied (0: the model as it was, or a closed-form
    /// pose adopted by the recovery).
    pub(crate) iterations: usize,
}

/// What a pose correction produced: the update, or why it was refused.
pub(crate) type PoseOutcome = core::result::Result<PoseUpdate, FallbackReason>;

/// What [`Estimator::pose_correction`] returns: the update, or why none was
/// applied, and the squared residual at the first iterate (the innovation when
/// the gather pass did not sum it).
#[derive(Clone, Copy, Debug)]
pub(crate) struct GaussNewton {
    pub(crate) update: PoseOutcome,
    pub(crate) first_sum_sq: f64,
}

impl Estimator {
    /// Gauss-Newton on the pose model over the `m` (> 0) visible rows (packed
    /// in `data.rows` when `m < N`, read from `meas` otherwise). Writes only
    /// the scratch buffers (and caches the projection of the current pose
    /// model); returns the [`PoseUpdate`] reached, or the reason no update was
    /// applied, with the squared residual at the first iterate.
    pub(super) fn pose_correction(
        &self,
        data: &mut EstimatorData,
        meas: &Measurements,
        m: usize,
        iterations: usize,
        tolerance: f64,
        step_control: bool,
    ) -> Result<GaussNewton> {
        let robust = self.robust();
        let rms = |sq: f64| (sq / (2 * m) as f64).sqrt();
        let mut first_sq = f64::NAN;
        // the iterate's projection is `bufs.current` throughout (its depths
        // only after a last update with every feature measured), the trial's
        // `bufs.next`
        if !data.bufs.current_valid {
            self.target()
                .project_soa(&data.c_m_o_m, data.bufs.free_next())
                .map_err(|e| PredictError::geom("pose correction (10): f_s(x_m)", e))?;
            data.bufs.swap_pose();
            data.bufs.current_valid = true;
        }
        let tol_sq = tolerance * tolerance * (2 * m) as f64;
        let mut pose = data.c_m_o_m;
        let mut it = 0;
        let mut fused_sq = None;
        data.depths_only = false;
        loop {
            let solve = it < iterations;
            let (sq, solved) = self.residual_and_step(data, meas, m, solve, &mut fused_sq)?;
            if it == 0 {
                first_sq = sq;
            }
            // the iterate reached, or, when an update is refused, a fallback
            // if nothing was applied yet
            let reached = || PoseUpdate {
                c_m_o: pose,
                residual: rms(sq),
                iterations: it,
            };
            let done = |update| {
                Ok(GaussNewton {
                    update,
                    first_sum_sq: first_sq,
                })
            };
            let refuse = |reason| done(if it == 0 { Err(reason) } else { Ok(reached()) });
            if !solve || (tolerance > 0.0 && sq <= tol_sq) {
                return done(Ok(reached()));
            }
            let delta: Vector6<f64> = match solved {
                Some(Ok(d)) if d.iter().all(|x| x.is_finite()) => d,
                refused => {
                    // a non-finite step cannot follow a passed pivot test on
                    // finite input; refuse it rather than propagate a NaN
                    let (pivot_ratio, pivot_index) = refused
                        .and_then(|r| r.err())
                        .map_or((0.0, 0), |ill| (ill.pivot_ratio, ill.index));
                    return refuse(FallbackReason::IllConditioned {
                        pivot_ratio,
                        pivot_index,
                    });
                }
            };
            // with every row visible and no update to follow, the residual
            // at the new pose comes out of the projection itself, and only the
            // depths are stored (the features are the measurements; nothing
            // is cached for a next correction, a prediction projects anew)
            let last_all_visible = m == meas.len() && it + 1 >= iterations && robust.is_none();
            let trial = StepTrial {
                pose,
                delta,
                sum_sq: sq,
                m,
                depths_only: last_all_visible,
                step_control,
            };
            let next = match self.try_step(data, meas, trial, &mut fused_sq) {
                TrialOutcome::Accepted(next) => next,
                TrialOutcome::Converged => return done(Ok(reached())),
                TrialOutcome::Refused(reason) => return refuse(reason),
            };
            if it == 0 {
                // a further update would overwrite the cached projection of
                // cMo_m; from here on the correction ends in a commit
                data.bufs.current_valid = false;
            }
            pose = next;
            data.bufs.swap_pose();
            it += 1;
        }
    }

    /// The residual `s - f_s(x_m)` over the `m` measured rows at the iterate
    /// projected in `bufs.current` (its squared norm, weighted with robust
    /// weights), and with it, when `solve`, the Gauss-Newton step from the
    /// normal equations. Without `solve`, a residual `fused_sq` already holds
    /// is taken from it.
    fn residual_and_step(
        &self,
        data: &mut EstimatorData,
        meas: &Measurements,
        m: usize,
        solve: bool,
        fused_sq: &mut Option<f64>,
    ) -> Result<(f64, Option<Step>)> {
        let rows = data.rows.packed(&data.bufs.current, meas, m);
        let MeasuredRows { x, y, iz, mx, my } = rows;
        let mut solved = None;
        let ratio = self.thresholds().min_pivot_ratio;
        let sq = if let Some(est) = self.robust() {
            // iteratively reweighted: the weights at this iterate, fixed
            // for its step and line search
            let (wsq, step) = weighted_step(&mut data.recovery, est, rows, solve, ratio)
                .map_err(|e| PredictError::geom("pose correction (10): robust weights", e))?;
            solved = step;
            Ok(wsq)
        } else if solve {
            solve_measured(Xyz::truncated([x, y, iz]), Xy::truncated([mx, my]), ratio).map(|step| {
                solved = Some(step.solution);
                step.sum_sq
            })
        } else if let Some(sq) = fused_sq.take() {
            Ok(sq)
        } else {
            residual_sum_sq(Xy::truncated([x, y]), Xy::truncated([mx, my]))
        }
        .map_err(|e| PredictError::geom("pose correction (10): normal equations", e))?;
        Ok((sq, solved))
    }

    /// (11) after a pose correction to `c_m_o`, projected in `bufs.current`:
    /// the pose model, `Z_m <- f_Z(x_m)`, `s_m`.
    pub(super) fn commit_pose(&self, data: &mut EstimatorData, meas: &Measurements, c_m_o: Pose) {
        let pose_pred = matches!(self.scheme().prediction, Prediction::Pose(_));
        data.c_m_o_m = c_m_o;
        // the unmeasured features: f_s(x_m) with pose prediction, their
        // (4)(5) values with image prediction
        let from = if pose_pred {
            Source::Current
        } else {
            data.bufs.xy
        };
        show_measurements(data, meas, from);
        data.bufs.z = Source::Current;
        data.bufs.current_valid = !data.depths_only;
    }
}
