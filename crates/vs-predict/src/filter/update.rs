//! The measurement update of the pose filter: every measured point gated by
//! its Mahalanobis distance, then an iterated EKF update over the accepted
//! ones, each a rank-2 term of the information (the math is in the module
//! docs of [`crate::filter`]).

use super::{FilterData, FilterReport, PoseFilter, UpdateStart, check_pose, symmetrized};
use crate::error::{PredictError, Result};
use crate::measurements::Measurements;
use nalgebra::{Matrix2, Matrix2x6, Matrix6, Point3, Vector2, Vector6};
use vs_geom::{ImagePoint, MIN_DEPTH, Pose, Twist, VelocityTwistMatrix, point_interaction};

/// What the last update did with one point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PointVerdict {
    /// Not measured in the frame.
    #[default]
    Unmeasured,
    /// Measured and used.
    Accepted,
    /// Measured, rejected by the Mahalanobis gate.
    Gated,
    /// Measured, but predicted at or behind the camera plane: no Jacobian.
    Behind,
    /// Measured and accepted by the gate, then given a robust weight of
    /// (nearly) 0 by the iterations: an outlier among the other points.
    Outlier,
}

/// Most Gauss-Newton iterations of one update: the iterated EKF converges
/// quadratically once the estimate is near the measured rays, and the first
/// iteration is the plain EKF; the bound keeps a frame's work bounded.
pub const MAX_FILTER_ITERATIONS: usize = 10;

/// A point whose robust weight ends below this is reported as an outlier
/// ([`PointVerdict::Outlier`]): it no longer moves the estimate.
const OUTLIER_WEIGHT: f64 = 1e-3;

/// The fewest accepted points for robust weights: the scale is the median
/// absolute deviation of their `2 n` residual coordinates, which says
/// nothing about outliers among one or two points (the gate alone guards
/// those).
const MIN_ROBUST_POINTS: usize = 3;

/// The iterations stop when the step is below this many posterior standard
/// deviations, `(xi_{j+1} - xi_j)^T A (xi_{j+1} - xi_j) <= tol^2` with `A` the
/// information: a unit-free test (metres and radians are not compared), and
/// a step a thousandth of the estimate's own uncertainty changes nothing the
/// filter reports.
const STEP_TOLERANCE: f64 = 1e-3;

impl PoseFilter {
    /// Updates the estimate with every measured point of `meas` (module docs):
    /// each point gated at the prediction, with 3 or more points the PnP
    /// candidates scored as starting points (before the first fix, while
    /// lost, or when a point was gated: [`crate::filter`]'s `reinit`), then
    /// the iterated update over the points that passed. Allocates nothing.
    ///
    /// # Errors
    ///
    /// [`PredictError::DimensionMismatch`] when `meas` is not sized for the
    /// target, [`PredictError::NonFinite`] for a non-finite measured
    /// coordinate, covariance or result; the estimate and covariance are then
    /// unchanged.
    pub fn update(&self, data: &mut FilterData, meas: &Measurements) -> Result<FilterReport> {
        self.check_measurements(meas)?;
        let (mut x0, mut p0) = (data.c_m_o, data.p);
        let mut p0_inv = information(&p0)?;
        let mut report = self.gate(data, meas, &x0, &p0);
        let mut xi = Vector6::zeros();
        let wants_pnp = !data.fixed || data.lost_frames > 0 || report.gated > 0;
        if report.measured >= 3 && wants_pnp {
            match self.pnp_start(data, meas, &x0, &p0_inv) {
                Some((pose, UpdateStart::Reinitialised)) => {
                    x0 = pose;
                    p0 = self.config.prior();
                    p0_inv = information(&p0)?;
                    report = self.gate(data, meas, &x0, &p0);
                    report.start = UpdateStart::Reinitialised;
                }
                Some((pose, start)) => {
                    xi = Twist::log(&x0.inv_mul(&pose)).to_vector6();
                    report = self.gate(data, meas, &pose, &p0);
                    report.start = start;
                }
                None => {}
            }
        }
        if report.accepted == 0 && report.start == UpdateStart::Prediction {
            // nothing to learn: the estimate and covariance stay as they are
            // (bit for bit, not through a round trip of the information)
            data.report = report;
            if report.measured > 0 {
                data.lost_frames += 1;
            }
            return Ok(report);
        }
        let (xi, info, iterations) = self.iterate(data, meas, &x0, &p0_inv, xi, report.accepted);
        report.iterations = iterations;
        for i in 0..self.o_points.len() {
            if data.verdicts[i] == PointVerdict::Accepted && data.weights[i] < OUTLIER_WEIGHT {
                data.verdicts[i] = PointVerdict::Outlier;
                report.accepted -= 1;
                report.outliers += 1;
            }
        }
        let c_m_o = x0 * Twist::from_vector6(&xi).exp(1.0);
        let p = info.cholesky().map(|c| c.inverse()).unwrap_or(p0);
        check_pose(&c_m_o)?;
        if let Some(index) = p.iter().position(|v| !v.is_finite()) {
            return Err(PredictError::NonFinite {
                what: "filter covariance",
                index,
                value: p[index],
            });
        }
        data.c_m_o = c_m_o;
        data.p = symmetrized(&p);
        data.report = report;
        if report.accepted > 0 {
            data.lost_frames = 0;
        } else if report.measured > 0 {
            data.lost_frames += 1;
        }
        data.fixed |= report.accepted >= 3;
        Ok(report)
    }

    /// Gauss-Newton on the frame's MAP cost from `xi` (module docs), in the
    /// error of `x0`: `(P0^-1 + sum w H^T H / s^2) xi' = sum w H^T (r + H xi) / s^2`.
    /// With `H = H_c Ad(x)`, `H_c = -L` at the iterate `x = x0 exp(xi^)`, the
    /// sums are formed in the camera frame and moved once per iteration:
    /// `sum w H^T H = Ad^T (sum w L^T L) Ad`, `sum w H^T (r + H xi) =
    /// Ad^T (sum w H_c^T r + (sum w L^T L) Ad xi)`. Returns the final `xi`,
    /// the information `P0^-1 + sum w H^T H / s^2` at the last iterate and
    /// the number of iterations.
    fn iterate(
        &self,
        data: &mut FilterData,
        meas: &Measurements,
        x0: &Pose,
        p0_inv: &Matrix6<f64>,
        mut xi: Vector6<f64>,
        accepted: usize,
    ) -> (Vector6<f64>, Matrix6<f64>, usize) {
        let inv_var = 1.0 / (self.config.pixel_sigma * self.config.pixel_sigma);
        let mut info = *p0_inv;
        let mut iterations = 0;
        for _ in 0..MAX_FILTER_ITERATIONS {
            iterations += 1;
            let x = *x0 * Twist::from_vector6(&xi).exp(1.0);
            let m = self.project_accepted(data, meas, &x);
            if accepted >= MIN_ROBUST_POINTS {
                self.robust_weights(data, m);
            }
            let (mut a_c, mut g_c) = (Matrix6::zeros(), Vector6::zeros());
            let mut k = 0;
            for i in 0..self.o_points.len() {
                if data.verdicts[i] != PointVerdict::Accepted {
                    continue;
                }
                let r = Vector2::new(data.residuals[2 * k], data.residuals[2 * k + 1]);
                let lin = data.lin[k];
                k += 1;
                // a point accepted at the prediction and carried behind the
                // camera by diverging iterations stops contributing
                let Some((s, z)) = lin else { continue };
                let l = point_interaction(&s, z);
                let w = data.weights[i] * inv_var;
                a_c += l.transpose() * l * w;
                g_c -= l.transpose() * r * w;
            }
            let ad = VelocityTwistMatrix::from_pose(&x).to_matrix();
            let a = p0_inv + ad.transpose() * a_c * ad;
            let b = ad.transpose() * (g_c + a_c * (ad * xi));
            let Some(chol) = a.cholesky() else { break };
            let next = chol.solve(&b);
            info = a;
            // the step in units of the posterior's standard deviation
            let step = next - xi;
            let step_m2 = step.dot(&(a * step));
            xi = next;
            if !(step_m2 > STEP_TOLERANCE * STEP_TOLERANCE) {
                break;
            }
        }
        (xi, info, iterations)
    }

    /// Projects the accepted points at `x`: their image and depth (or `None`
    /// behind the camera) into `data.lin`, their residual coordinates into
    /// `data.residuals`, compacted in the target's order. Returns the number
    /// of residual coordinates.
    fn project_accepted(&self, data: &mut FilterData, meas: &Measurements, x: &Pose) -> usize {
        let mut k = 0;
        for i in 0..self.o_points.len() {
            if data.verdicts[i] != PointVerdict::Accepted {
                continue;
            }
            let c_p = x.transform_point(&self.o_points[i]);
            let (lin, r) = if c_p.z > MIN_DEPTH {
                let s = ImagePoint::new(c_p.x / c_p.z, c_p.y / c_p.z);
                (Some((s, c_p.z)), (meas.x()[i] - s.x, meas.y()[i] - s.y))
            } else {
                (None, (0.0, 0.0))
            };
            data.lin[k] = lin;
            data.residuals[2 * k] = r.0;
            data.residuals[2 * k + 1] = r.1;
            k += 1;
        }
        2 * k
    }

    /// The robust weights of the accepted points from their `m` residual
    /// coordinates at the iterate ([`FilterConfig::robust`]): the
    /// M-estimator of each coordinate, the scale from their median absolute
    /// deviation (floored at the pixel noise), the smaller of its two for
    /// each point. Weights stay as they are without an M-estimator.
    ///
    /// [`FilterConfig::robust`]: super::FilterConfig::robust
    fn robust_weights(&self, data: &mut FilterData, m: usize) {
        let Some(estimator) = self.config.robust else {
            return;
        };
        let FilterData {
            robust,
            residuals,
            residual_weights,
            ..
        } = data;
        if robust
            .weights(estimator, &residuals[..m], &mut residual_weights[..m])
            .is_err()
        {
            return;
        }
        let mut k = 0;
        for i in 0..self.o_points.len() {
            if data.verdicts[i] == PointVerdict::Accepted {
                data.weights[i] = data.residual_weights[k].min(data.residual_weights[k + 1]);
                k += 2;
            }
        }
    }

    fn check_measurements(&self, meas: &Measurements) -> Result<()> {
        let n = self.o_points.len();
        if meas.len() != n {
            return Err(PredictError::DimensionMismatch {
                what: "filter measurements",
                expected: n,
                got: meas.len(),
            });
        }
        for i in (0..n).filter(|&i| meas.visible()[i]) {
            for v in [meas.x()[i], meas.y()[i]] {
                if !v.is_finite() {
                    return Err(PredictError::NonFinite {
                        what: "measurement",
                        index: i,
                        value: v,
                    });
                }
            }
        }
        Ok(())
    }

    /// Gates each measured point by the Mahalanobis distance of its
    /// innovation at the prediction, `d^2 = r^T (H P H^T + s^2 I)^-1 r`: the
    /// verdicts (and weight 1 for the accepted points) go to `data`, the
    /// counts to the report.
    fn gate(
        &self,
        data: &mut FilterData,
        meas: &Measurements,
        x0: &Pose,
        p0: &Matrix6<f64>,
    ) -> FilterReport {
        let r_var = self.config.pixel_sigma * self.config.pixel_sigma;
        // the covariance of the camera-frame error: H P H^T = L (Ad P Ad^T) L^T
        let ad = VelocityTwistMatrix::from_pose(x0).to_matrix();
        let p_c = ad * p0 * ad.transpose();
        let mut report = FilterReport::default();
        for i in 0..self.o_points.len() {
            data.verdicts[i] = PointVerdict::Unmeasured;
            data.weights[i] = 0.0;
            if !meas.visible()[i] {
                continue;
            }
            report.measured += 1;
            let c_p = x0.transform_point(&self.o_points[i]);
            if !(c_p.z > MIN_DEPTH) {
                report.behind += 1;
                data.verdicts[i] = PointVerdict::Behind;
                continue;
            }
            let s = ImagePoint::new(c_p.x / c_p.z, c_p.y / c_p.z);
            let l = point_interaction(&s, c_p.z);
            let r = Vector2::new(meas.x()[i] - s.x, meas.y()[i] - s.y);
            let d2 = mahalanobis2(&(l * p_c * l.transpose() + Matrix2::identity() * r_var), &r);
            if !(d2 <= self.gate_bound) {
                report.gated += 1;
                data.verdicts[i] = PointVerdict::Gated;
                continue;
            }
            data.weights[i] = 1.0;
            data.verdicts[i] = PointVerdict::Accepted;
            report.accepted += 1;
            report.nis += d2;
        }
        report
    }
}

/// The image `s = (X/Z, Y/Z)` of the object point `oP` under `cMo` and its
/// Jacobian with respect to the filter's error `xi` (object frame,
/// `cMo_true = cMo exp(xi^)`), `d s / d xi = -L(x, y, Z) Ad(cMo)` (module docs
/// of [`crate::filter`]); `None` when
/// the point is at or behind the camera plane (`Z <= MIN_DEPTH`).
pub fn measurement_jacobian(
    c_m_o: &Pose,
    o_p: &Point3<f64>,
) -> Option<(ImagePoint, Matrix2x6<f64>)> {
    let c_p = c_m_o.transform_point(o_p);
    if !(c_p.z > MIN_DEPTH) {
        return None;
    }
    let s = ImagePoint::new(c_p.x / c_p.z, c_p.y / c_p.z);
    // -L d xi_c with xi_c = Ad(cMo) xi: the error moved to the camera frame
    let ad = VelocityTwistMatrix::from_pose(c_m_o).to_matrix();
    Some((s, -point_interaction(&s, c_p.z) * ad))
}

/// `P^-1`, by Cholesky.
fn information(p: &Matrix6<f64>) -> Result<Matrix6<f64>> {
    p.cholesky()
        .map(|c| c.inverse())
        .ok_or(PredictError::NonFinite {
            what: "filter covariance (not positive definite)",
            index: 0,
            value: p[(0, 0)],
        })
}

/// `r^T S^-1 r` for a 2 x 2 SPD `S` (infinity when `S` is singular).
fn mahalanobis2(s: &Matrix2<f64>, r: &Vector2<f64>) -> f64 {
    match s.try_inverse() {
        Some(inv) => r.dot(&(inv * r)),
        None => f64::INFINITY,
    }
}
