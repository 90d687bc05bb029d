//! A filter on the pose model: `cMo` on SE(3) with a 6 x 6 covariance,
//! predicted with the camera motion and updated by every measured point, one
//! at a time, so that one or two points already teach it what they can.
//!
//! # The error state
//!
//! The error is on the right, in the object frame (an invariant EKF in the
//! sense of Barrau and Bonnabel, IEEE TAC 2017, for a pose observed through
//! points known in the object frame):
//!
//! ```text
//! cMo_true = cMo_est exp(xi^),      xi = (rho, phi) ~ N(0, P),  object frame
//! ```
//!
//! Why this one: the directions that the measured points cannot fix are
//! rotations about those points (one point: the 3 rotations about it; two
//! points: the rotation about their line), and in the object frame they are
//! `rho = oP_i x phi`, fixed by the target alone. With the error in the camera
//! frame (an ordinary error-state EKF) they depend on the estimate, which
//! moves at every update, so the filter gains information it does not have
//! in exactly those directions and becomes overconfident (measured with one
//! point: the truth inside the 99 % ellipsoid in 74 % of the frames; in the
//! object frame, in 98 %). The object frame is also where the target's prior
//! is said: "the model may be 5 cm and 0.3 rad off".
//!
//! # Prediction
//!
//! The camera moves by `c0Mc1` over the period ([`Motion`]); the target is
//! static, so `cMo <- c1Mc0 cMo` with `c1Mc0 = c0Mc1^-1` (for a twist,
//! `exp(-tau c_v^)`). The true motion differs from the reported one by a
//! twist noise `w ~ N(0, Q_w)`, `Q_w = diag(sigma_v^2 I, sigma_w^2 I)`, held
//! over the period; then
//!
//! ```text
//! cMo_true' = exp(-tau (c_v + w)^) cMo_est exp(xi^) = cMo_est' exp(xi'^)
//! xi' = xi - tau Ad(oMc) w      (first order in w; exact in xi)
//! P'  = P + tau^2 Ad(oMc) Q_w Ad(oMc)^T
//! ```
//!
//! with `Ad(aMb) = [aRb, [a t_b]x aRb; 0, aRb]` on `(v, w)` twists
//! ([`vs_geom::VelocityTwistMatrix`]): a known camera motion does not change
//! the error at all, only the noise of the motion adds to it.
//!
//! # Update: every point, iterated
//!
//! The point `i` is predicted at `cP = cMo_est oP_i`, `s_i = (X/Z, Y/Z)`. The
//! error `xi` moves the model as the camera-frame error `Ad(cMo) xi`
//! (`cMo exp(xi^) = exp((Ad(cMo) xi)^) cMo`), which moves the point by
//! `rho_c + phi_c x cP` (first order), so
//!
//! ```text
//! H_i = d s_i / d xi = [1/Z 0 -x/Z; 0 1/Z -y/Z] [I, -[cP]x] Ad(cMo) = -L_i(x, y, Z) Ad(cMo)
//! ```
//!
//! with the interaction matrix (3) of the point ([`vs_geom::point_interaction`]):
//! the image moves under a motion of the model as it moves under the opposite
//! motion of the camera. Each measured point is first gated at the
//! prediction: with the innovation `r_i = s_meas - s_i` and its covariance
//! `S_i = H_i P H_i^T + sigma^2 I2`, a point whose Mahalanobis distance
//! `d_i^2 = r_i^T S_i^-1 r_i` is beyond the chi-square quantile of 2 degrees of
//! freedom ([`FilterConfig::gate`]) is rejected as an outlier or a wrong
//! association. With robust weights ([`FilterConfig::robust`]) every
//! iteration below re-weights the accepted points by an M-estimator of their
//! residuals at the iterate (scale from the median absolute deviation, as
//! the robust correction), so that an outlier that the gate let through while
//! the covariance was still wide ends with weight 0.
//!
//! The accepted points then update the estimate as an iterated EKF: Gauss-Newton
//! on the frame's maximum a posteriori cost
//!
//! ```text
//! J(xi) = xi^T P^-1 xi + sum_i w_i |s_meas,i - s_i(cMo_est exp(xi^))|^2 / sigma^2
//! (P^-1 + sum_i w_i H_i^T H_i / sigma^2) xi_{j+1} = sum_i w_i H_i^T (r_i + H_i xi_j) / sigma^2
//! ```
//!
//! every `H_i`, `r_i` at the iterate `cMo_est exp(xi_j^)` (the first iteration
//! is the plain EKF), then `cMo_est <- cMo_est exp(xi^)` and
//! `P <- (P^-1 + sum_i w_i H_i^T H_i / sigma^2)^-1`. Relinearising matters:
//! a single EKF step from a model centimetres off keeps the linearisation
//! error in the estimate (measured: a 7 mm bias of a single point after 200
//! frames of exact measurements). In the information form the work
//! is a 6 x 6 factorisation per iteration, linear in the points, and each
//! point adds a rank-2 term: one point fixes its own 3-D position after the
//! camera has translated, two fix 5 of the 6 degrees of freedom, three or
//! more all 6; nothing is refused for too few points.
//!
//! # What is known
//!
//! [`FilterData::known_directions`] counts the eigen-directions of the
//! covariance whitened by the prior, `P0^-1/2 P P0^-1/2`, whose variance fell
//! below [`FilterConfig::known_below`] of the prior's: a unit-free measure
//! (metres and radians are not compared with each other) of how many of the
//! 6 degrees of freedom the measurements have fixed.

mod reinit;
mod update;

pub use reinit::UpdateStart;
pub use update::{MAX_FILTER_ITERATIONS, PointVerdict, measurement_jacobian};

use crate::error::{PredictError, Result};
use crate::motion::Motion;
use nalgebra::{Matrix6, Point3, SymmetricEigen, Vector6};
use vs_geom::{MEstimator, Pose, RobustWeights, VelocityTwistMatrix};

/// The chi-square quantile of 2 degrees of freedom at probability `p`:
/// `-2 ln(1 - p)` (the 2-dof distribution is exponential with mean 2).
pub fn chi_square_2(p: f64) -> f64 {
    -2.0 * (1.0 - p).ln()
}

/// The chi-square quantile of 6 degrees of freedom at probability `p`, by
/// bisection of the closed-form distribution function
/// `F(x) = 1 - exp(-x/2) (1 + x/2 + x^2/8)` (to 1e-12 relative).
pub fn chi_square_6(p: f64) -> f64 {
    let cdf = |x: f64| 1.0 - (-0.5 * x).exp() * (1.0 + 0.5 * x + 0.125 * x * x);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while cdf(hi) < p && hi < 1e6 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The filter's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterConfig {
    /// Standard deviation of a measured point's coordinates, normalized units
    /// (pixel noise over the focal length). Default 1e-3 (about 0.8 px at the
    /// paper's 800 px focal length).
    pub pixel_sigma: f64,
    /// Standard deviation of the twist noise, linear (m/s): the error of the
    /// reported camera velocity. Default 1e-2.
    pub velocity_sigma_v: f64,
    /// Standard deviation of the twist noise, angular (rad/s). Default 1e-2.
    pub velocity_sigma_w: f64,
    /// The period (s) over which the twist noise acts when the motion is
    /// given as a displacement ([`Motion::Displacement`] carries no period).
    /// Default 0.04 (25 Hz).
    pub period: f64,
    /// The prior: standard deviation of the initial model's translation
    /// error (m, per axis, object frame). Default 0.5.
    pub prior_sigma_t: f64,
    /// The prior: standard deviation of the initial model's rotation error
    /// (rad, per axis). Default 0.5.
    pub prior_sigma_r: f64,
    /// Probability of the Mahalanobis gate (chi-square, 2 dof): a point whose
    /// innovation is beyond this quantile is rejected as an outlier or a wrong
    /// association. Default 0.9999 (`d^2 <= 18.4`); 1 disables the gate.
    pub gate: f64,
    /// M-estimator weights on the accepted points, re-weighted at every
    /// iteration (iteratively reweighted least squares, the scale from the
    /// median absolute deviation as ViSP's `vpRobust`, floored at
    /// `pixel_sigma`), or `None` for plain least squares. Default
    /// `Some(Tukey)`: redescending, so that a gross outlier among the
    /// accepted points ends with weight 0.
    pub robust: Option<MEstimator>,
    /// A direction is known when its whitened variance is below this fraction
    /// of the prior's (in (0, 1)). Default 1e-2 (its standard deviation a
    /// tenth of the prior's).
    pub known_below: f64,
    /// Frames in a row with every measured point gated after which the
    /// estimate is lost: with 3 or more points the best PnP candidate then
    /// replaces it and the covariance is reset to the prior (`reinit`).
    /// Default 3; at least 1.
    pub lost_after: usize,
}

impl Default for FilterConfig {
    fn default() -> Self {
        Self {
            pixel_sigma: 1e-3,
            velocity_sigma_v: 1e-2,
            velocity_sigma_w: 1e-2,
            period: 0.04,
            prior_sigma_t: 0.5,
            prior_sigma_r: 0.5,
            gate: 0.9999,
            robust: Some(MEstimator::Tukey),
            known_below: 1e-2,
            lost_after: 3,
        }
    }
}

impl FilterConfig {
    /// Checks every parameter: the standard deviations finite and > 0 (the
    /// twist noise may be 0), the gate in (0, 1], `known_below` in (0, 1). [`PredictError::InvalidParameter`] names
    /// the first one out of its domain.
    pub fn validate(&self) -> Result<()> {
        let bad =
            |what: &'static str, value: f64| Err(PredictError::InvalidParameter { what, value });
        let positive = [
            ("filter pixel_sigma", self.pixel_sigma),
            ("filter period", self.period),
            ("filter prior_sigma_t", self.prior_sigma_t),
            ("filter prior_sigma_r", self.prior_sigma_r),
        ];
        for (what, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(what, v);
            }
        }
        for (what, v) in [
            ("filter velocity_sigma_v", self.velocity_sigma_v),
            ("filter velocity_sigma_w", self.velocity_sigma_w),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(what, v);
            }
        }
        if !(self.gate > 0.0 && self.gate <= 1.0) {
            return bad("filter gate", self.gate);
        }
        if !(self.known_below > 0.0 && self.known_below < 1.0) {
            return bad("filter known_below", self.known_below);
        }
        if self.lost_after == 0 {
            return bad("filter lost_after", 0.0);
        }
        Ok(())
    }

    /// The prior covariance `P0 = diag(sigma_t^2 I, sigma_r^2 I)`.
    pub fn prior(&self) -> Matrix6<f64> {
        let (t, r) = (self.prior_sigma_t.powi(2), self.prior_sigma_r.powi(2));
        Matrix6::from_diagonal(&Vector6::new(t, t, t, r, r, r))
    }

    /// The gate's bound on `d^2` (infinity when the gate is off).
    fn gate_bound(&self) -> f64 {
        if self.gate >= 1.0 {
            f64::INFINITY
        } else {
            chi_square_2(self.gate)
        }
    }

    /// The bound on a PnP candidate's `xi^T P^-1 xi` (6 dof, the gate's
    /// probability; infinity when the gate is off).
    fn consistent_bound(&self) -> f64 {
        if self.gate >= 1.0 {
            f64::INFINITY
        } else {
            chi_square_6(self.gate)
        }
    }
}

/// The filter (the model): the target's points and the parameters; immutable.
///
/// ```
/// use nalgebra::Point3;
/// use vs_geom::{ImagePoint, Pose, Twist};
/// use vs_predict::{FilterConfig, Measurements, Motion, PoseFilter};
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let o_points = vec![
///     Point3::new(-0.05, -0.05, 0.0), Point3::new(0.05, -0.05, 0.0),
///     Point3::new(0.05, 0.05, 0.0), Point3::new(-0.05, 0.05, 0.0),
/// ];
/// let filter = PoseFilter::new(o_points.clone(), FilterConfig::default())?;
/// let mut truth = Pose::from_vector6(&[0.0, 0.0, 0.6, 0.0, 0.0, 0.1])?;
/// let model = Pose::from_vector6(&[0.02, -0.01, 0.65, 0.05, 0.0, 0.15])?;
/// let mut data = filter.data(&model)?;
/// let c_v = Twist::new([0.05, 0.0, 0.0], [0.0; 3]);
/// let mut meas = Measurements::new(4);
/// for _ in 0..100 {
///     // only the first point is in view: a rank-2 update every frame
///     let c_p = truth.transform_point(&o_points[0]);
///     meas.set(0, ImagePoint::new(c_p.x / c_p.z, c_p.y / c_p.z));
///     filter.update(&mut data, &meas)?;
///     filter.predict(&mut data, &Motion::Twist { c_v, tau: 0.04 })?;
///     truth = c_v.exp(-0.04) * truth;
/// }
/// // the translating camera has fixed that point's 3-D position: 3 of the 6
/// // directions are known, the rotations about the point are not
/// assert_eq!(data.known_directions(&filter), 3);
/// # Ok(()) }
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PoseFilter {
    o_points: Vec<Point3<f64>>,
    config: FilterConfig,
    gate_bound: f64,
    consistent_bound: f64,
    /// `P0^-1/2`, for the whitened covariance of [`FilterData::known_directions`].
    prior_inv_sqrt: Vector6<f64>,
}

/// One run's filter state (the data): the estimate `cMo`, its covariance and
/// the last update's counts. Sized at construction; no step allocates.
#[derive(Clone, Debug)]
pub struct FilterData {
    c_m_o: Pose,
    p: Matrix6<f64>,
    report: FilterReport,
    verdicts: Vec<PointVerdict>,
    /// The accepted points' robust weights, 0 for the others.
    weights: Vec<f64>,
    /// Scratch of the robust weights: the residual coordinates of the
    /// accepted points, their weights, the median's buffer.
    residuals: Vec<f64>,
    residual_weights: Vec<f64>,
    /// The accepted points' image and depth at the iterate, compacted.
    lin: Vec<Option<(vs_geom::ImagePoint, f64)>>,
    robust: RobustWeights,
    /// The measured points compacted for PnP.
    pnp_o: Vec<Point3<f64>>,
    pnp_x: Vec<f64>,
    pnp_y: Vec<f64>,
    /// Frames in a row with every measured point gated.
    lost_frames: usize,
    /// Whether an update has accepted 3 or more points since the estimate
    /// was set.
    fixed: bool,
}

/// What the last [`PoseFilter::update`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FilterReport {
    /// Points measured in the frame.
    pub measured: usize,
    /// Points that updated the estimate.
    pub accepted: usize,
    /// Points rejected by the Mahalanobis gate.
    pub gated: usize,
    /// Points accepted by the gate and then given a robust weight of
    /// (nearly) 0.
    pub outliers: usize,
    /// Points that could not be used: predicted at or behind the camera.
    pub behind: usize,
    /// Where the iterated update started (PnP candidates, module `reinit`).
    pub start: UpdateStart,
    /// Gauss-Newton iterations of the update (at most
    /// [`MAX_FILTER_ITERATIONS`]).
    pub iterations: usize,
    /// Sum of the accepted points' `d^2` (the normalized innovation squared,
    /// chi-square with `2 accepted` dof when the filter is consistent).
    pub nis: f64,
}

impl PoseFilter {
    /// A filter for the target `o_points` (object frame, m).
    ///
    /// # Errors
    ///
    /// [`PredictError::EmptyTarget`] without points,
    /// [`PredictError::NonFinite`] for a non-finite point, and the errors of
    /// [`FilterConfig::validate`].
    pub fn new(o_points: Vec<Point3<f64>>, config: FilterConfig) -> Result<Self> {
        if o_points.is_empty() {
            return Err(PredictError::EmptyTarget);
        }
        if let Some((index, p)) = o_points
            .iter()
            .enumerate()
            .find(|(_, p)| !p.coords.iter().all(|v| v.is_finite()))
        {
            let value = p
                .coords
                .iter()
                .copied()
                .find(|v| !v.is_finite())
                .unwrap_or(f64::NAN);
            return Err(PredictError::NonFinite {
                what: "target point",
                index,
                value,
            });
        }
        config.validate()?;
        let prior_inv_sqrt = config.prior().diagonal().map(|v| 1.0 / v.sqrt());
        Ok(Self {
            o_points,
            config,
            gate_bound: config.gate_bound(),
            consistent_bound: config.consistent_bound(),
            prior_inv_sqrt,
        })
    }

    /// The parameters.
    pub fn config(&self) -> &FilterConfig {
        &self.config
    }

    /// The target's points, object frame.
    pub fn o_points(&self) -> &[Point3<f64>] {
        &self.o_points
    }

    /// A run's state from the initial model `cMo` with the prior covariance
    /// [`FilterConfig::prior`].
    ///
    /// # Errors
    ///
    /// [`PredictError::NonFinite`] for a non-finite pose.
    pub fn data(&self, c_m_o: &Pose) -> Result<FilterData> {
        self.data_with_covariance(c_m_o, &self.config.prior())
    }

    /// A run's state from `cMo` and a covariance of its error in the object
    /// frame (`(rho, phi)` order, module docs).
    ///
    /// # Errors
    ///
    /// [`PredictError::NonFinite`] for a non-finite pose or covariance,
    /// [`PredictError::InvalidParameter`] for a covariance that is not
    /// symmetric positive definite.
    pub fn data_with_covariance(&self, c_m_o: &Pose, p: &Matrix6<f64>) -> Result<FilterData> {
        check_pose(c_m_o)?;
        if let Some(index) = p.iter().position(|v| !v.is_finite()) {
            return Err(PredictError::NonFinite {
                what: "filter covariance",
                index,
                value: p[index],
            });
        }
        let asym = (p - p.transpose()).abs().max();
        // symmetric to rounding: 1e-12 of the largest entry
        if asym > 1e-12 * p.abs().max() || p.cholesky().is_none() {
            return Err(PredictError::InvalidParameter {
                what: "filter covariance (not symmetric positive definite; its smallest diagonal entry)",
                value: p.diagonal().min(),
            });
        }
        Ok(FilterData {
            c_m_o: *c_m_o,
            p: *p,
            report: FilterReport::default(),
            verdicts: vec![PointVerdict::Unmeasured; self.o_points.len()],
            weights: vec![0.0; self.o_points.len()],
            residuals: vec![0.0; 2 * self.o_points.len()],
            residual_weights: vec![0.0; 2 * self.o_points.len()],
            lin: vec![None; self.o_points.len()],
            robust: RobustWeights::new(2 * self.o_points.len())
                .with_min_scale(self.config.pixel_sigma)
                .map_err(|e| PredictError::geom("filter robust weights", e))?,
            pnp_o: vec![Point3::origin(); self.o_points.len()],
            pnp_x: vec![0.0; self.o_points.len()],
            pnp_y: vec![0.0; self.o_points.len()],
            lost_frames: 0,
            fixed: false,
        })
    }

    /// The prediction over one frame period: `cMo <- c1Mc0 cMo`,
    /// `P <- P + tau^2 Ad(oMc) Q_w Ad(oMc)^T` (module docs).
    ///
    /// # Errors
    ///
    /// The errors of [`Motion::validate`]; the data is then unchanged.
    pub fn predict(&self, data: &mut FilterData, motion: &Motion) -> Result<()> {
        motion.validate()?;
        let tau = match motion {
            Motion::Twist { tau, .. } => *tau,
            Motion::Displacement { .. } => self.config.period,
        };
        let (qv, qw) = (
            (tau * self.config.velocity_sigma_v).powi(2),
            (tau * self.config.velocity_sigma_w).powi(2),
        );
        let q = Matrix6::from_diagonal(&Vector6::new(qv, qv, qv, qw, qw, qw));
        let c_m_o = motion.move_target(&data.c_m_o);
        let ad = VelocityTwistMatrix::from_pose(&c_m_o.inverse()).to_matrix();
        let p = data.p + ad * q * ad.transpose();
        check_pose(&c_m_o)?;
        data.c_m_o = c_m_o;
        data.p = symmetrized(&p);
        Ok(())
    }
}

impl FilterData {
    /// The estimate `cMo`.
    pub fn c_m_o(&self) -> &Pose {
        &self.c_m_o
    }

    /// The covariance of the estimate's error `(rho, phi)`, object frame
    /// (`cMo_true = cMo_est exp(xi^)`).
    pub fn covariance(&self) -> &Matrix6<f64> {
        &self.p
    }

    /// What the last update did.
    pub fn report(&self) -> &FilterReport {
        &self.report
    }

    /// What the last update did with each point, in the target's order.
    pub fn verdicts(&self) -> &[PointVerdict] {
        &self.verdicts
    }

    /// Replaces the estimate and its covariance (a re-initialisation, for
    /// example from a PnP solution consistent with the filter).
    ///
    /// # Errors
    ///
    /// [`PredictError::NonFinite`] for a non-finite pose; the data is then
    /// unchanged.
    pub fn reset(&mut self, c_m_o: &Pose, p: &Matrix6<f64>) -> Result<()> {
        check_pose(c_m_o)?;
        self.c_m_o = *c_m_o;
        self.p = symmetrized(p);
        self.lost_frames = 0;
        self.fixed = false;
        Ok(())
    }

    /// Puts back an estimate and covariance saved before an update, keeping
    /// the counters (an update whose estimate the caller could not use).
    pub(crate) fn restore(&mut self, c_m_o: &Pose, p: &Matrix6<f64>) {
        self.c_m_o = *c_m_o;
        self.p = *p;
    }

    /// The squared Mahalanobis distance of the true pose from the estimate,
    /// `xi^T P^-1 xi` with `exp(xi^) = cMo_est^-1 cMo_true` (the normalized
    /// estimation error squared, chi-square with 6 dof when the filter is
    /// consistent); `None` when the covariance cannot be factored.
    pub fn nees(&self, c_m_o_true: &Pose) -> Option<f64> {
        let xi = vs_geom::Twist::log(&self.c_m_o.inv_mul(c_m_o_true)).to_vector6();
        let l = self.p.cholesky()?;
        Some(xi.dot(&l.solve(&xi)))
    }

    /// The number of known directions: eigenvalues of the whitened covariance
    /// `P0^-1/2 P P0^-1/2` below `known_below` (module docs), 0 to 6.
    pub fn known_directions(&self, filter: &PoseFilter) -> usize {
        let w = &filter.prior_inv_sqrt;
        let white = Matrix6::from_fn(|i, j| self.p[(i, j)] * w[i] * w[j]);
        SymmetricEigen::new(white)
            .eigenvalues
            .iter()
            .filter(|&&l| l < filter.config.known_below)
            .count()
    }
}

fn symmetrized(p: &Matrix6<f64>) -> Matrix6<f64> {
    (p + p.transpose()) * 0.5
}

fn check_pose(c_m_o: &Pose) -> Result<()> {
    let v = c_m_o.to_vector6();
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(PredictError::NonFinite {
            what: "filter pose cMo (t, theta u)",
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}
