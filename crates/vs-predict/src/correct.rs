//! The correction step: (9), or (10)(11) with partial visibility.
//!
//! Equation (10) of the paper, in our frames: with `L_s` of eq (3) stacked over
//! the M measured features and evaluated at the pose model,
//! `L = L_s(f_s(x_m), f_Z(x_m))`, the camera displacement that explains the
//! measurements is
//!
//! `delta = L^+ (s - f_s(x_m))`,
//!
//! computed by the normal equations `(L^T L) delta = L^T (s - f_s(x_m))`
//! ([`vs_geom::NormalEquations`], no SVD). The model camera is displaced by
//! `exp(delta^)`, so the model target moves the other way:
//!
//! `cMo_m <- exp(-delta^) cMo_m`   (the paper's `x_m <- x_m (+) L_x delta`, exact).
//!
//! This is one Gauss-Newton step of virtual visual servoing; more iterations
//! are taken when the scheme asks for them. Then (11): `s_m <- s` for the
//! measured features and `Z_m <- f_Z(x_m)`.

use crate::error::{PredictError, Result};
use crate::estimator::LINE_SEARCH_HALVINGS;
use crate::estimator::{Estimator, EstimatorData, measured_buffer};
use crate::fused::solve_measured;
use crate::measurements::Measurements;
use crate::recovery::Recovery;
use crate::report::{CorrectionReport, FallbackReason};
use crate::scheme::{Correction, Prediction};
use crate::workspace::{MEASURED_SLOT, MeasuredRows};
use nalgebra::Vector6;
use vs_geom::kernels::reduce::residual_sum_sq;
use vs_geom::kernels::{Xy, Xyz};
use vs_geom::{
    GeomError, IllConditioned, MEstimator, NormalEquations, Pose, Twist, point_interaction,
};

impl Estimator {
    /// Correction with this frame's measurements; sets the measured flags.
    ///
    /// - [`Correction::Image`], eq (9): `s_m <- s` where measured; depths and
    ///   pose untouched.
    /// - [`Correction::ImagePose`], eqs (10)(11): when the measured subset passes
    ///   the test of [`crate::PoseCorrectionThresholds`], Gauss-Newton updates
    ///   `cMo_m <- exp(-delta^) cMo_m` (see the module docs) until `iterations`
    ///   are done or, when `tolerance > 0`, the RMS residual is at most `tolerance`; an update that
    ///   would put a model point at or behind the camera is refused and ends the
    ///   iterations. Then `s_m <- s` where measured, `Z_m <- f_Z(x_m)` for every
    ///   feature, and, with prediction in the pose, `s_m <- f_s(x_m)` for the
    ///   unmeasured ones (with prediction in the image they keep their (4)(5)
    ///   values). When the test fails the frame falls back to (9) and the report
    ///   gives the [`FallbackReason`].
    ///
    /// No allocation.
    ///
    /// # Errors
    ///
    /// A measurement count other than N, a non-finite measurement of a visible
    /// feature (hidden ones are not read), data built for another estimator.
    /// On error `data` is unchanged.
    pub fn correct(
        &self,
        data: &mut EstimatorData,
        meas: &Measurements,
    ) -> Result<CorrectionReport> {
        self.check_data(data)?;
        let n = self.n_features();
        if meas.len() != n {
            return Err(PredictError::DimensionMismatch {
                what: "measurements",
                expected: n,
                got: meas.len(),
            });
        }
        // with every feature visible and the features equal to the cached
        // projection (pose prediction), the first normal equations of (10)
        // give the innovation: its own pass is skipped
        let pose_step = match self.scheme().correction {
            Correction::ImagePose { .. } => n >= self.thresholds().min_points,
            Correction::Image => false,
        };
        let defer = pose_step && data.proj_valid == Some(data.xy);
        let (m, gathered) = Self::gather_measurements(data, meas, defer)?;
        let rms = |sq: f64| {
            if m == 0 {
                0.0
            } else {
                (sq / (2 * m) as f64).sqrt()
            }
        };
        let innovation = rms(gathered.unwrap_or(0.0));
        let mut report = CorrectionReport {
            measured: m,
            pose_corrected: false,
            fallback: None,
            iterations: 0,
            residual: innovation,
            innovation,
            reinitialised: false,
        };
        if let Correction::ImagePose {
            iterations,
            tolerance,
            recovery,
            ..
        } = self.scheme().correction
        {
            let required = self.thresholds().min_points;
            if m < required {
                report.fallback = Some(FallbackReason::TooFewPoints {
                    visible: m,
                    required,
                });
            } else {
                if recovery {
                    // closed form at the start or after refusals; the planar
                    // alternative weighed against the model
                    let r = &data.recovery;
                    let stuck = r.refusals >= self.thresholds().reinit_after_refusals && m >= 4;
                    if !r.initialised || stuck {
                        let current = r.initialised.then_some(data.c_m_o_m);
                        if let Some((pose, _)) = self.closed_form(data, meas, m, current.as_ref()) {
                            self.adopt(data, pose, None)?;
                            report.reinitialised = true;
                        }
                        data.recovery.initialised = true;
                        data.recovery.refusals = 0;
                    } else if self.weigh_alternative(data, meas, m) {
                        let pose = data.c_m_o_m;
                        self.adopt(data, pose, None)?;
                    }
                }
                let gn = self.pose_correction(data, meas, m, iterations, tolerance, recovery)?;
                if gathered.is_none() {
                    if !gn.first_sum_sq.is_finite() {
                        Self::check_measurements(meas)?;
                    }
                    report.innovation = rms(gn.first_sum_sq);
                    report.residual = report.innovation;
                }
                let mut update = gn.update;
                if recovery {
                    update = self.recover_after(data, meas, m, update, &mut report)?;
                }
                match update {
                    Ok(u) => {
                        self.commit_pose(data, meas, u.c_m_o, u.projection);
                        report.pose_corrected = true;
                        report.iterations = u.iterations;
                        report.residual = u.residual;
                    }
                    Err(reason) => report.fallback = Some(reason),
                }
            }
        }
        if !report.pose_corrected {
            // (9): s_m <- s where measured, everything else as it was
            let from = data.xy;
            show_measurements(data, meas, from);
        }
        data.last = Some(report);
        Ok(report)
    }

    /// Gauss-Newton on the pose model over the `m` (> 0) visible rows (packed
    /// in `data.rows` when `m < N`, read from `meas` otherwise). Writes only
    /// the scratch buffers (and caches the projection of the current pose
    /// model); returns the [`PoseUpdate`] reached, or the reason no update was
    /// applied, with the squared residual at the first iterate.
    fn pose_correction(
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
        let mut cur = match data.proj_valid {
            Some(k) => k,
            None => {
                let k = data.free_proj();
                self.target()
                    .project_soa(&data.c_m_o_m, &mut data.proj[k])
                    .map_err(|e| PredictError::geom("pose correction (10): f_s(x_m)", e))?;
                data.proj_valid = Some(k);
                k
            }
        };
        let tol_sq = tolerance * tolerance * (2 * m) as f64;
        let mut pose = data.c_m_o_m;
        let mut it = 0;
        let mut fused_sq = None;
        data.depths_only = false;
        loop {
            let solve = it < iterations;
            let rows = data.rows.packed(&data.proj[cur], meas, m);
            let MeasuredRows { x, y, iz, mx, my } = rows;
            // the residual s - f_s(x_m) over the measured rows, and with it the
            // normal equations when an update is to be taken
            let mut solved = None;
            let ratio = self.thresholds().min_pivot_ratio;
            let sq = if let Some(est) = robust {
                // iteratively reweighted: the weights at this iterate, fixed
                // for its step and line search
                let (wsq, step) = weighted_step(&mut data.recovery, est, rows, solve, ratio)
                    .map_err(|e| PredictError::geom("pose correction (10): robust weights", e))?;
                solved = step;
                Ok(wsq)
            } else if solve {
                solve_measured(Xyz::truncated([x, y, iz]), Xy::truncated([mx, my]), ratio).map(
                    |step| {
                        solved = Some(step.solution);
                        step.sum_sq
                    },
                )
            } else if let Some(sq) = fused_sq.take() {
                Ok(sq)
            } else {
                residual_sum_sq(Xy::truncated([x, y]), Xy::truncated([mx, my]))
            }
            .map_err(|e| PredictError::geom("pose correction (10): normal equations", e))?;
            if it == 0 {
                first_sq = sq;
            }
            // the iterate reached, or, when an update is refused, a fallback
            // if nothing was applied yet
            let reached = || PoseUpdate {
                c_m_o: pose,
                projection: cur,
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
            let next_buf = 1 - cur;
            // with every row visible and no update to follow, the residual
            // at the new pose comes out of the projection itself, and only the
            // depths are stored (the features are the measurements; nothing
            // is cached for a next correction, a prediction projects anew)
            let last_all_visible = m == meas.len() && it + 1 >= iterations && robust.is_none();
            // step control: the full step when it lowers the residual (on the
            // fast path the fused projection gives that residual: one
            // comparison), else the step halved until it does
            let mut alpha = 1.0;
            let mut halvings = 0;
            let next = loop {
                // cMo_m <- exp(-alpha delta^) cMo_m
                let next = Twist::from_vector6(&delta).exp(-alpha) * pose;
                let projected = if last_all_visible {
                    self.target()
                        .project_depths_measured(
                            &next,
                            &mut data.proj[next_buf],
                            meas.x(),
                            meas.y(),
                        )
                        .map(|sq| fused_sq = Some(sq))
                } else {
                    self.target().project_soa(&next, &mut data.proj[next_buf])
                };
                data.depths_only = last_all_visible && projected.is_ok();
                let refusal = match projected {
                    Err(e) => Some(match e {
                        GeomError::PointBehindCamera { index, z, .. } => {
                            FallbackReason::StepBehindCamera { index, z }
                        }
                        _ => FallbackReason::IllConditioned {
                            pivot_ratio: 0.0,
                            pivot_index: 0,
                        },
                    }),
                    Ok(()) if step_control => {
                        let next_sq = match fused_sq {
                            Some(sq) => sq,
                            None => {
                                let MeasuredRows { x, y, mx, my, .. } =
                                    data.rows.packed(&data.proj[next_buf], meas, m);
                                let w = robust.map(|_| &data.recovery.w[..m]);
                                let sq = weighted_sum_sq(x, y, mx, my, w);
                                if robust.is_none() {
                                    fused_sq = Some(sq);
                                }
                                sq
                            }
                        };
                        (!(next_sq <= sq)).then_some(FallbackReason::NoDescent {
                            residual: (sq / (2 * m) as f64).sqrt(),
                        })
                    }
                    Ok(()) => None,
                };
                match refusal {
                    None => break next,
                    Some(FallbackReason::NoDescent { residual })
                        if residual < 1e-12 || delta.norm() < 1e-12 =>
                    {
                        // at the minimum to rounding: nothing to lower, the
                        // model stands (converged, not refused)
                        data.depths_only = false;
                        return done(Ok(reached()));
                    }
                    Some(reason) if !step_control || halvings >= LINE_SEARCH_HALVINGS => {
                        data.depths_only = false;
                        return refuse(reason);
                    }
                    Some(_) => {
                        fused_sq = None;
                        alpha *= 0.5;
                        halvings += 1;
                    }
                }
            };
            if it == 0 {
                // a further update would overwrite the cached projection of
                // cMo_m; from here on the correction ends in a commit
                data.proj_valid = None;
            }
            pose = next;
            cur = next_buf;
            it += 1;
        }
    }

    /// (11) after a pose correction: the pose model, `Z_m <- f_Z(x_m)`, `s_m`.
    fn commit_pose(&self, data: &mut EstimatorData, meas: &Measurements, c_m_o: Pose, cur: usize) {
        let pose_pred = matches!(self.scheme().prediction, Prediction::Pose(_));
        data.c_m_o_m = c_m_o;
        // the unmeasured features: f_s(x_m) with pose prediction, their
        // (4)(5) values with image prediction
        let from = if pose_pred { cur } else { data.xy };
        show_measurements(data, meas, from);
        data.z = cur;
        data.proj_valid = (!data.depths_only).then_some(cur);
    }

    /// Checks the visible measurements, counts them (M), packs them into
    /// `data.rows` and sums the squared innovation `|s - s_m|^2` over them.
    /// With every feature visible the pass is branch-free and vectorised; a
    /// non-finite value is then located by a second, scalar pass.
    fn gather_measurements(
        data: &mut EstimatorData,
        meas: &Measurements,
        defer: bool,
    ) -> Result<(usize, Option<f64>)> {
        let n = meas.len();
        let f = &data.proj[data.xy];
        let (fx, fy) = (&f.x, &f.y);
        let rows = &mut data.rows;
        let (mx, my, visible) = (meas.x(), meas.y(), meas.visible());
        let m = visible.iter().filter(|&&v| v).count();
        rows.measured = m;
        if m == n && defer {
            return Ok((m, None));
        }
        let sq = if m == n {
            // the measurement arrays are read as they are (both of length N:
            // the measurements' checked above, the features' by construction)
            residual_sum_sq(Xy::truncated([fx, fy]), Xy::truncated([mx, my]))
                .map_err(|e| PredictError::geom("innovation", e))?
        } else {
            let mut sq = 0.0;
            let packed = (0..n).filter(|&i| visible[i]);
            for (k, i) in packed.enumerate() {
                rows.index[k] = i;
                rows.mx[k] = mx[i];
                rows.my[k] = my[i];
                let (ex, ey) = (mx[i] - fx[i], my[i] - fy[i]);
                sq += ex * ex + ey * ey;
            }
            sq
        };
        if !sq.is_finite() {
            Self::check_measurements(meas)?;
        }
        Ok((m, Some(sq)))
    }

    /// The error for the first non-finite visible measurement, if any. Called
    /// when a sum over the measurements is not finite: `s_m` is finite (an
    /// invariant of the data), so the cause is a measurement, or an overflow
    /// of finite ones (then `Ok`).
    #[cold]
    fn check_measurements(meas: &Measurements) -> Result<()> {
        let (mx, my, visible) = (meas.x(), meas.y(), meas.visible());
        match (0..meas.len()).find(|&i| visible[i] && !(mx[i].is_finite() && my[i].is_finite())) {
            Some(index) => Err(PredictError::NonFinite {
                what: "measurement",
                index,
                value: if mx[index].is_finite() {
                    my[index]
                } else {
                    mx[index]
                },
            }),
            None => Ok(()),
        }
    }
}

/// Points the features at the measured buffer, holding this frame's
/// measurements where visible and the `s_m` of buffer `from` elsewhere (with
/// every feature visible, the measurements alone: two copies), and sets the
/// measured flags. The visible rows are those packed by the frame's gather.
fn show_measurements(data: &mut EstimatorData, meas: &Measurements, from: usize) {
    let m = data.rows.measured;
    if m == meas.len() {
        let b = &mut data.proj[MEASURED_SLOT];
        b.x.copy_from_slice(meas.x());
        b.y.copy_from_slice(meas.y());
    } else {
        let b = measured_buffer(&mut data.proj, from);
        for (k, &i) in data.rows.index[..m].iter().enumerate() {
            b.x[i] = data.rows.mx[k];
            b.y[i] = data.rows.my[k];
        }
    }
    data.xy = MEASURED_SLOT;
    data.measured.copy_from_slice(meas.visible());
}

/// The result of the Gauss-Newton iterations of (10) that a correction
/// accepted: the pose model reached and what the report and the commit (11)
/// need of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PoseUpdate {
    /// The pose model `cMo_m` reached.
    pub(crate) c_m_o: Pose,
    /// The projection buffer holding `f_s`, `f_Z` of it (its depths only after
    /// a last update with every feature measured).
    pub(crate) projection: usize,
    /// RMS over the 2M measured coordinates of `s - f_s(x_m)` at it.
    pub(crate) residual: f64,
    /// Gauss-Newton updates applied (0: the model as it was, or a closed-form
    /// pose adopted by the recovery).
    pub(crate) iterations: usize,
}

/// What [`Estimator::pose_correction`] returns: the update, or why none was
/// applied, and the squared residual at the first iterate (the innovation when
/// the gather pass did not sum it).
#[derive(Clone, Copy, Debug)]
pub(crate) struct GaussNewton {
    pub(crate) update: core::result::Result<PoseUpdate, FallbackReason>,
    pub(crate) first_sum_sq: f64,
}

/// `sum_k w_k |s_k - (x_k, y_k)|^2` (all weights 1 when `w` is `None`).
fn weighted_sum_sq(x: &[f64], y: &[f64], mx: &[f64], my: &[f64], w: Option<&[f64]>) -> f64 {
    let mut sq = 0.0;
    for k in 0..x.len() {
        let (ex, ey) = (mx[k] - x[k], my[k] - y[k]);
        sq += w.map_or(1.0, |w| w[k]) * (ex * ex + ey * ey);
    }
    sq
}

/// One iterate of iteratively reweighted least squares over the `m` rows:
/// the M-estimator weights of the point residual norms `|s_k - f_s(x_m)_k|`
/// (into `rec.w`), the weighted sum of squares, and, when `solve`, the
/// solution of the weighted normal equations `L^T W L delta = L^T W e`.
#[allow(clippy::type_complexity)]
fn weighted_step(
    rec: &mut Recovery,
    est: MEstimator,
    rows: MeasuredRows<'_>,
    solve: bool,
    min_pivot_ratio: f64,
) -> vs_geom::Result<(
    f64,
    Option<core::result::Result<Vector6<f64>, IllConditioned>>,
)> {
    let MeasuredRows { x, y, iz, mx, my } = rows;
    let m = x.len();
    for k in 0..m {
        let (ex, ey) = (mx[k] - x[k], my[k] - y[k]);
        rec.res[k] = (ex * ex + ey * ey).sqrt();
    }
    rec.weights.weights(est, &rec.res[..m], &mut rec.w[..m])?;
    let wsq = weighted_sum_sq(x, y, mx, my, Some(&rec.w[..m]));
    if !solve {
        return Ok((wsq, None));
    }
    let mut ne = NormalEquations::new();
    for k in 0..m {
        let sw = rec.w[k].sqrt();
        if !(sw > 0.0) {
            continue;
        }
        let l = point_interaction(&vs_geom::ImagePoint::new(x[k], y[k]), 1.0 / iz[k]);
        ne.add_row(&(l.row(0) * sw), (mx[k] - x[k]) * sw);
        ne.add_row(&(l.row(1) * sw), (my[k] - y[k]) * sw);
    }
    Ok((wsq, Some(ne.try_solve(min_pivot_ratio))))
}
