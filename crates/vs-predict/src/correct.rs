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
use crate::estimate::FeatureEstimate;
use crate::estimator::{Estimator, EstimatorData};
use crate::exp_map::exp_se3;
use crate::measurements::Measurements;
use crate::report::{CorrectionReport, FallbackReason};
use crate::scheme::{Correction, Prediction};
use nalgebra::{Vector3, Vector6};
use vs_geom::{GeomError, NormalEquations, Pose};

/// Which buffer holds the projection of the current pose iterate.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Buf {
    Features,
    A,
    B,
}

fn buf(data: &EstimatorData, b: Buf) -> &[FeatureEstimate] {
    match b {
        Buf::Features => &data.features,
        Buf::A => &data.scratch_a,
        Buf::B => &data.scratch_b,
    }
}

/// Sum of squared `s - model` over the visible features.
fn sum_sq(meas: &Measurements, model: &[FeatureEstimate]) -> f64 {
    let mut acc = 0.0;
    for ((s, &vis), m) in meas.s.iter().zip(&meas.visible).zip(model) {
        if vis {
            let (ex, ey) = (s.x - m.s.x, s.y - m.s.y);
            acc += ex * ex + ey * ey;
        }
    }
    acc
}

/// Accumulates the normal equations of the visible rows and returns the sum of
/// squared residuals.
fn accumulate(ne: &mut NormalEquations, meas: &Measurements, model: &[FeatureEstimate]) -> f64 {
    ne.clear();
    let mut acc = 0.0;
    for ((s, &vis), m) in meas.s.iter().zip(&meas.visible).zip(model) {
        if vis {
            let e = [s.x - m.s.x, s.y - m.s.y];
            acc += e[0] * e[0] + e[1] * e[1];
            ne.add_point(&m.s, m.z, e);
        }
    }
    acc
}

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
        if meas.s.len() != n || meas.visible.len() != n {
            return Err(PredictError::DimensionMismatch {
                what: "measurements",
                expected: n,
                got: if meas.s.len() != n {
                    meas.s.len()
                } else {
                    meas.visible.len()
                },
            });
        }
        // one pass: check the visible measurements, count them, and sum the
        // squared innovation s - s_m
        let mut m = 0usize;
        let mut innovation_sq = 0.0;
        for (index, ((s, &vis), f)) in meas
            .s
            .iter()
            .zip(&meas.visible)
            .zip(&data.features)
            .enumerate()
        {
            if vis {
                if !s.is_finite() {
                    return Err(PredictError::NonFinite {
                        what: "measurement",
                        index,
                        value: if s.x.is_finite() { s.y } else { s.x },
                    });
                }
                m += 1;
                let (ex, ey) = (s.x - f.s.x, s.y - f.s.y);
                innovation_sq += ex * ex + ey * ey;
            }
        }
        let rms = |sq: f64| {
            if m == 0 {
                0.0
            } else {
                (sq / (2 * m) as f64).sqrt()
            }
        };
        let innovation = rms(innovation_sq);
        let mut report = CorrectionReport {
            measured: m,
            pose_corrected: false,
            fallback: None,
            iterations: 0,
            residual: innovation,
            innovation,
        };
        if let Correction::ImagePose {
            iterations,
            tolerance,
        } = self.scheme().correction
        {
            let required = self.thresholds().min_points;
            if m < required {
                report.fallback = Some(FallbackReason::TooFewPoints {
                    visible: m,
                    required,
                });
            } else {
                match self.pose_correction(data, meas, m, iterations, tolerance)? {
                    Ok((c_m_o, cur, it, sq)) => {
                        self.commit_pose(data, meas, c_m_o, cur);
                        report.pose_corrected = true;
                        report.iterations = it;
                        report.residual = rms(sq);
                    }
                    Err(reason) => report.fallback = Some(reason),
                }
            }
        }
        if !report.pose_corrected {
            // (9): s_m <- s where measured, everything else as it was
            for ((f, s), &vis) in data.features.iter_mut().zip(&meas.s).zip(&meas.visible) {
                if vis {
                    f.s = *s;
                }
                f.measured = vis;
            }
            if m > 0 {
                data.projected = false;
            }
        }
        data.last = Some(report);
        Ok(report)
    }

    /// Gauss-Newton on the pose model over the visible rows. Writes only the
    /// scratch buffers; returns the final pose, the buffer holding its
    /// projection, the number of updates and the final sum of squared residuals,
    /// or the reason no update was applied.
    #[allow(clippy::type_complexity)]
    fn pose_correction(
        &self,
        data: &mut EstimatorData,
        meas: &Measurements,
        m: usize,
        iterations: usize,
        tolerance: f64,
    ) -> Result<core::result::Result<(Pose, Buf, usize, f64), FallbackReason>> {
        let mut cur = if data.projected {
            Buf::Features
        } else {
            self.target()
                .project(&data.c_m_o_m, &mut data.scratch_a)
                .map_err(|e| PredictError::geom("pose correction (10): f_s(x_m)", e))?;
            Buf::A
        };
        let tol_sq = tolerance * tolerance * (2 * m) as f64;
        let mut pose = data.c_m_o_m;
        let mut it = 0;
        let mut ne = NormalEquations::new();
        loop {
            let solve = it < iterations;
            let sq = if solve {
                accumulate(&mut ne, meas, buf(data, cur))
            } else {
                sum_sq(meas, buf(data, cur))
            };
            if !solve || (tolerance > 0.0 && sq <= tol_sq) {
                return Ok(Ok((pose, cur, it, sq)));
            }
            let delta: Vector6<f64> = match ne.try_solve(self.thresholds().min_pivot_ratio) {
                Ok(d) if d.iter().all(|x| x.is_finite()) => d,
                Ok(_) => {
                    // cannot happen after a passed pivot test on finite input;
                    // refuse rather than propagate a NaN
                    return Ok(first_or_done(
                        it,
                        pose,
                        cur,
                        sq,
                        FallbackReason::IllConditioned {
                            pivot_ratio: 0.0,
                            pivot_index: 0,
                        },
                    ));
                }
                Err(ill) => {
                    return Ok(first_or_done(
                        it,
                        pose,
                        cur,
                        sq,
                        FallbackReason::IllConditioned {
                            pivot_ratio: ill.pivot_ratio,
                            pivot_index: ill.index,
                        },
                    ));
                }
            };
            // cMo_m <- exp(-delta^) cMo_m
            let next = exp_se3(
                &Vector3::new(delta[0], delta[1], delta[2]),
                &Vector3::new(delta[3], delta[4], delta[5]),
                -1.0,
            ) * pose;
            let (next_buf, out) = match cur {
                Buf::Features | Buf::B => (Buf::A, &mut data.scratch_a),
                Buf::A => (Buf::B, &mut data.scratch_b),
            };
            match self.target().project(&next, out) {
                Ok(()) => {}
                Err(GeomError::PointBehindCamera { index, z, .. }) => {
                    return Ok(first_or_done(
                        it,
                        pose,
                        cur,
                        sq,
                        FallbackReason::StepBehindCamera { index, z },
                    ));
                }
                Err(_) => {
                    return Ok(first_or_done(
                        it,
                        pose,
                        cur,
                        sq,
                        FallbackReason::IllConditioned {
                            pivot_ratio: 0.0,
                            pivot_index: 0,
                        },
                    ));
                }
            }
            pose = next;
            cur = next_buf;
            it += 1;
        }
    }

    /// (11) after a pose correction: the pose model, `Z_m <- f_Z(x_m)`, `s_m`.
    fn commit_pose(&self, data: &mut EstimatorData, meas: &Measurements, c_m_o: Pose, cur: Buf) {
        let pose_pred = matches!(self.scheme().prediction, Prediction::Pose(_));
        data.c_m_o_m = c_m_o;
        let EstimatorData {
            features,
            scratch_a,
            scratch_b,
            ..
        } = data;
        let proj: Option<&[FeatureEstimate]> = match cur {
            Buf::Features => None,
            Buf::A => Some(scratch_a),
            Buf::B => Some(scratch_b),
        };
        for (i, f) in features.iter_mut().enumerate() {
            if let Some(p) = proj {
                f.z = p[i].z;
                if pose_pred {
                    f.s = p[i].s;
                }
            }
            let vis = meas.visible[i];
            if vis {
                f.s = meas.s[i];
            }
            f.measured = vis;
        }
        data.projected = false;
    }
}

/// The outcome when an update is refused: a fallback when nothing was applied
/// yet, else the iterate reached so far.
fn first_or_done(
    it: usize,
    pose: Pose,
    cur: Buf,
    sq: f64,
    reason: FallbackReason,
) -> core::result::Result<(Pose, Buf, usize, f64), FallbackReason> {
    if it == 0 {
        Err(reason)
    } else {
        Ok((pose, cur, it, sq))
    }
}
