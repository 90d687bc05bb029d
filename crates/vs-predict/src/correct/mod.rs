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
//!
//! The rooms, each importing only the ones below it:
//!
//! - `image.rs`: (9), the measurements gathered and shown as the features;
//! - `robust.rs`: the weighted residual and the IRLS step of robust weights;
//! - `step_control.rs`: the line search along a Gauss-Newton step;
//! - `pose.rs`: (10)(11), the Gauss-Newton iterations and their commit;
//! - `reinit.rs`: the closed-form (re)initialisation (PnP) and the planar
//!   ambiguity of `recovery`;
//! - `filter.rs`: the pose filter's update and the commit of its estimate;
//! - this file: one frame's correction, tying them together.

mod filter;
mod image;
mod pose;
mod reinit;
mod robust;
mod step_control;

pub use step_control::LINE_SEARCH_HALVINGS;

use crate::error::{PredictError, Result};
use crate::estimator::{Estimator, EstimatorData};
use crate::measurements::Measurements;
use crate::report::{CorrectionReport, FallbackReason};
use crate::scheme::Correction;
use crate::workspace::Source;
use image::show_measurements;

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
    /// - [`Correction::Filter`]: the pose filter's update with every measured
    ///   point ([`crate::PoseFilter::update`]), then (11) on its estimate.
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
            Correction::Image | Correction::Filter => false,
        };
        let defer = pose_step && data.bufs.current_valid && data.bufs.xy == Source::Current;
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
                    self.recover_before(data, meas, m, &mut report)?;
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
                        self.commit_pose(data, meas, u.c_m_o);
                        report.pose_corrected = true;
                        report.iterations = u.iterations;
                        report.residual = u.residual;
                    }
                    Err(reason) => report.fallback = Some(reason),
                }
            }
        }
        if self.scheme().correction == Correction::Filter {
            self.filter_correction(data, meas, &mut report)?;
        }
        if !report.pose_corrected {
            // (9): s_m <- s where measured, everything else as it was
            let from = data.bufs.xy;
            show_measurements(data, meas, from);
        }
        data.last = Some(report);
        Ok(report)
    }
}
