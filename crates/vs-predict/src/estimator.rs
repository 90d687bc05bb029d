//! The estimator (the model: target, scheme, thresholds) and its workspace
//! (the data: feature and pose models, scratch).

use crate::error::{PredictError, Result};
use crate::filter::{FilterConfig, FilterData, PoseFilter};
use crate::recovery::Recovery;
use crate::report::CorrectionReport;
use crate::scheme::Scheme;
use crate::target::Target;
use crate::workspace::{Buffers, VisibleRows};
use nalgebra::Point3;
use vs_geom::{FAST_PATH_MIN_PIVOT_RATIO, FeaturesRef, Pose};

/// When the measured subset is allowed to correct the pose, (10)(11).
///
/// The test, over the M features measured this frame (rows of `L_s` evaluated at
/// the pose model, `f_s(x_m)` and `f_Z(x_m)`):
///
/// 1. `M >= min_points` (default 3: two points give 4 rows for 6 unknowns);
/// 2. the `L D L^T` factorisation of `L^T L` (the normal equations accumulated by
///    [`vs_geom::NormalEquations::add_point`]) has all pivots positive and
///    `min D_i > min_pivot_ratio * max D_i` (default
///    [`vs_geom::FAST_PATH_MIN_PIVOT_RATIO`] = 1e-8, i.e. `cond(L)` up to about
///    1e4, where the normal equations still give some 8 digits).
///
/// Three or more points that are coincident or collinear in the image, or a
/// set on the critical cylinder of P3P, make `L` rank deficient and fail (2).
/// A frame that fails falls back to (9) and its [`CorrectionReport`] says why.
///
/// With `recovery` ([`crate::Correction::ImagePose`]) the pose model is solved
/// in closed form ([`vs_geom::solve_pnp`]) from the M measured points, when
/// `M >= min_points`:
///
/// - at the first such frame after [`EstimatorData::new`] or
///   [`EstimatorData::reset`];
/// - after `reinit_after_refusals` frames in a row whose update was refused,
///   with 4 or more points measured;
/// - with 4 or more points measured, when the RMS residual after the update
///   exceeds `reinit_residual` (the
///   model does not explain the image: it converged to a wrong minimum or has
///   not converged yet); the closed-form pose replaces the model only when its
///   residual is lower.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseCorrectionThresholds {
    /// Minimum number of measured features (>= 3). Default 3.
    pub min_points: usize,
    /// Minimum pivot ratio of the normal equations, in (0, 1). Default 1e-8.
    pub min_pivot_ratio: f64,
    /// With `recovery`: refused frames in a row before a closed-form
    /// re-initialisation (>= 1). Default 3.
    pub reinit_after_refusals: usize,
    /// With `recovery`: the RMS reprojection residual (normalized units, > 0)
    /// above which the model is taken as inconsistent with the image. Default
    /// 2e-3, about 1.6 px at a focal length of 800 px: some ten times the
    /// residual that 0.1 px of noise and 1 % of focal error leave.
    pub reinit_residual: f64,
    /// With robust weights: the floor of the scale, normalized units (> 0).
    /// Default [`vs_geom::DEFAULT_MIN_SCALE`] (ViSP's 0.0017).
    pub robust_min_scale: f64,
}

impl Default for PoseCorrectionThresholds {
    fn default() -> Self {
        Self {
            min_points: 3,
            min_pivot_ratio: FAST_PATH_MIN_PIVOT_RATIO,
            reinit_after_refusals: 3,
            reinit_residual: 2e-3,
            robust_min_scale: vs_geom::DEFAULT_MIN_SCALE,
        }
    }
}

impl PoseCorrectionThresholds {
    /// Checks `min_points >= 3` and `0 < min_pivot_ratio < 1`.
    pub fn validate(&self) -> Result<()> {
        if self.min_points < 3 {
            return Err(PredictError::InvalidParameter {
                what: "min_points (must be >= 3)",
                value: self.min_points as f64,
            });
        }
        if !(self.min_pivot_ratio > 0.0 && self.min_pivot_ratio < 1.0) {
            return Err(PredictError::InvalidParameter {
                what: "min_pivot_ratio (must be in (0, 1))",
                value: self.min_pivot_ratio,
            });
        }
        if self.reinit_after_refusals == 0 {
            return Err(PredictError::InvalidParameter {
                what: "reinit_after_refusals (must be >= 1)",
                value: 0.0,
            });
        }
        for (what, v) in [
            (
                "reinit_residual (must be finite and > 0)",
                self.reinit_residual,
            ),
            (
                "robust_min_scale (must be finite and > 0)",
                self.robust_min_scale,
            ),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PredictError::InvalidParameter { what, value: v });
            }
        }
        Ok(())
    }
}

/// The estimator's model: the target points (object frame), the scheme and the
/// thresholds of the pose correction. Immutable during the loop; the state lives
/// in an [`EstimatorData`].
///
/// What each scheme keeps and does (N features, M measured this frame):
///
/// | scheme | state | `predict` | `correct` |
/// |---|---|---|---|
/// | `image_pred_image_corr` | `s_m`, `Z_m` | (4)(5) on every feature | (9): `s_m <- s` where measured |
/// | `image_pred_pose_corr` | `s_m`, `Z_m`, `cMo_m` | (4)(5) on every feature; `cMo_m <- exp(-tau v^) cMo_m` | (10)(11) on `cMo_m`; `s_m <- s` where measured; `Z_m <- f_Z(x_m)` for every feature; unmeasured `s_m` keep their (4)(5) values |
/// | `pose_pred_image_corr` | `cMo_m` (+ `s_m`, `Z_m`) | (8); `s_m = f_s(x_m)`, `Z_m = f_Z(x_m)` | (9): `s_m <- s` where measured; `Z_m`, `cMo_m` untouched |
/// | `pose_pred_pose_corr` | `cMo_m` (+ `s_m`, `Z_m`) | (8); `s_m = f_s(x_m)`, `Z_m = f_Z(x_m)` | (10)(11) on `cMo_m`; `s_m <- s` where measured, `f_s(x_m)` elsewhere; `Z_m <- f_Z(x_m)` |
///
/// When the pose test of [`PoseCorrectionThresholds`] fails, (10)(11) falls back
/// to (9) for that frame.
///
/// With [`crate::Correction::Filter`] (`pose_pred_filter_corr`) the pose model
/// is the estimate of a [`PoseFilter`] (its parameters: [`Self::with_filter`]):
/// predicted with the motion as (8), updated by every measured point, and its
/// covariance kept beside it ([`EstimatorData::filter`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Estimator {
    target: Target,
    scheme: Scheme,
    thresholds: PoseCorrectionThresholds,
    /// The pose filter, for the filter correction only.
    filter: Option<PoseFilter>,
}

impl Estimator {
    /// An estimator for the target `o_points` (object frame, metres; at least
    /// one, all finite) and a scheme (checked by [`Scheme::validate`]).
    ///
    /// The filter correction gets [`FilterConfig::default`]; see
    /// [`Self::with_filter`].
    pub fn new(o_points: Vec<Point3<f64>>, scheme: Scheme) -> Result<Self> {
        scheme.validate()?;
        let filter = match scheme.correction {
            crate::Correction::Filter => {
                Some(PoseFilter::new(o_points.clone(), FilterConfig::default())?)
            }
            _ => None,
        };
        Ok(Self {
            target: Target::new(o_points)?,
            scheme,
            thresholds: PoseCorrectionThresholds::default(),
            filter,
        })
    }

    /// Replaces the filter's parameters (checked by
    /// [`FilterConfig::validate`]); the prior covariance of the initial model
    /// is [`FilterConfig::prior`]. For a scheme without the filter
    /// correction this is [`PredictError::InvalidParameter`] (the parameters
    /// would be ignored).
    pub fn with_filter(mut self, config: FilterConfig) -> Result<Self> {
        if self.filter.is_none() {
            return Err(PredictError::InvalidParameter {
                what: "filter parameters (the scheme's correction is not \"filter\")",
                value: 0.0,
            });
        }
        self.filter = Some(PoseFilter::new(self.target.points().to_vec(), config)?);
        Ok(self)
    }

    /// The pose filter, for the filter correction.
    pub fn filter(&self) -> Option<&PoseFilter> {
        self.filter.as_ref()
    }

    /// Replaces the pose-correction thresholds (checked).
    pub fn with_thresholds(mut self, thresholds: PoseCorrectionThresholds) -> Result<Self> {
        thresholds.validate()?;
        self.thresholds = thresholds;
        Ok(self)
    }

    /// Number of features N (target points).
    pub fn n_features(&self) -> usize {
        self.target.len()
    }

    /// The scheme.
    pub fn scheme(&self) -> &Scheme {
        &self.scheme
    }

    /// The pose-correction thresholds.
    pub fn thresholds(&self) -> &PoseCorrectionThresholds {
        &self.thresholds
    }

    /// The target model.
    pub fn target(&self) -> &Target {
        &self.target
    }

    /// The target points, object frame.
    pub fn o_points(&self) -> &[Point3<f64>] {
        self.target.points()
    }

    pub(crate) fn check_data(&self, data: &EstimatorData) -> Result<()> {
        let n = self.n_features();
        if data.bufs.flags.len() != n
            || data.has_pose != self.scheme.keeps_pose()
            || data.filter.is_some() != self.filter.is_some()
        {
            return Err(PredictError::DimensionMismatch {
                what: "estimator data (built for another estimator)",
                expected: n,
                got: data.bufs.flags.len(),
            });
        }
        Ok(())
    }
}

/// The estimator's workspace: the feature models `s_m`, `Z_m` with their
/// measured flags, the pose model `cMo_m` when the scheme keeps one, and the
/// scratch buffers of the per-frame steps. Sized once in [`Self::new`]; the
/// steps allocate nothing.
///
/// The features are kept as separate x / y / Z / flag arrays, in whichever
/// buffer the last step wrote them (the projection of the pose model, an image
/// step, the copied measurements: the steps switch buffers instead of
/// copying);
/// [`Self::estimate`] lends them to the control law
/// (`vs_control::Ibvs::control`) without a copy.
///
/// Equality compares the state (feature models, flags, pose model, last
/// report), not the scratch buffers.
#[derive(Clone, Debug)]
pub struct EstimatorData {
    /// The buffers by role (see `workspace.rs`): `current` and `next`
    /// projections of the target (the pose model or iterate, and a pose
    /// tried), `image` and `image_next` the image steps (4)(5), `measured`
    /// the measured features; which of them the features are read from, and
    /// their measured flags.
    pub(crate) bufs: Buffers,
    /// Set by a pose correction whose last update projected the depths only
    /// (every feature measured): `bufs.current` then holds `f_Z(x_m)` but no
    /// `f_s(x_m)`, and nothing is cached.
    pub(crate) depths_only: bool,
    /// The measured rows of the current frame.
    pub(crate) rows: VisibleRows,
    pub(crate) c_m_o_m: Pose,
    pub(crate) has_pose: bool,
    pub(crate) last: Option<CorrectionReport>,
    /// The state and scratch of step control, closed-form re-initialisation
    /// and robust weights (see `recovery.rs` and `correct/reinit.rs`).
    pub(crate) recovery: Recovery,
    /// Set when an image prediction failed (the feature and its value):
    /// predictions are then refused with [`PredictError::ModelLost`] until
    /// [`Self::reset`].
    pub(crate) lost: Option<(usize, f64)>,
    /// The filter's estimate and covariance, for the filter correction; its
    /// estimate is `c_m_o_m`.
    pub(crate) filter: Option<FilterData>,
}

impl PartialEq for EstimatorData {
    fn eq(&self, other: &Self) -> bool {
        self.estimate() == other.estimate()
            && self.c_m_o_m == other.c_m_o_m
            && self.has_pose == other.has_pose
            && self.last == other.last
            && self.lost == other.lost
            && self.filter.as_ref().map(|f| (f.c_m_o(), f.covariance()))
                == other.filter.as_ref().map(|f| (f.c_m_o(), f.covariance()))
    }
}

impl EstimatorData {
    /// The initial model from `x_m(t0)`: `s_m = f_s(cMo_m)`, `Z_m = f_Z(cMo_m)`,
    /// all flagged predicted. The pose model is kept when the scheme has one
    /// ([`Scheme::keeps_pose`]); with the filter correction, the filter starts
    /// there with the prior covariance [`FilterConfig::prior`].
    ///
    /// A non-finite pose or a model point at or behind the camera is an error.
    pub fn new(est: &Estimator, c_m_o_model: &Pose) -> Result<Self> {
        let n = est.n_features();
        let mut data = Self {
            bufs: Buffers::new(n),
            depths_only: false,
            rows: VisibleRows::new(n),
            c_m_o_m: Pose::identity(),
            has_pose: est.scheme().keeps_pose(),
            last: None,
            recovery: Recovery::new(n, est.thresholds().robust_min_scale),
            lost: None,
            filter: match est.filter() {
                Some(f) => Some(f.data(c_m_o_model)?),
                None => None,
            },
        };
        data.reset(est, c_m_o_model)?;
        Ok(data)
    }

    /// Re-initialises the model from `x_m` as [`Self::new`] does, without
    /// allocating; this is also how a lost image model
    /// ([`PredictError::ModelLost`]) is recovered. On error the data is
    /// unchanged.
    pub fn reset(&mut self, est: &Estimator, c_m_o_model: &Pose) -> Result<()> {
        est.check_data(self)?;
        let t = c_m_o_model.translation();
        let q = c_m_o_model.rotation().into_inner().coords;
        let comps = [t.x, t.y, t.z, q.x, q.y, q.z, q.w];
        if let Some(index) = comps.iter().position(|v| !v.is_finite()) {
            return Err(PredictError::NonFinite {
                what: "initial pose model (translation, then quaternion i j k w)",
                index,
                value: comps[index],
            });
        }
        est.target()
            .project_soa(c_m_o_model, self.bufs.free_next())
            .map_err(|e| PredictError::geom("initial model f_s(x_m)", e))?;
        self.bufs.show_next();
        self.c_m_o_m = *c_m_o_model;
        self.last = None;
        self.recovery.restart();
        self.lost = None;
        if let (Some(f), Some(d)) = (est.filter(), self.filter.as_mut()) {
            d.reset(c_m_o_model, &f.config().prior())?;
        }
        Ok(())
    }

    /// The estimate: per feature, the value the control law uses (the
    /// measurement when the feature was measured this frame, else the
    /// prediction `s_m`), the depth model `Z_m` and the measured flag. A view
    /// of the estimator's arrays, no copy: hand it to `vs_control::Ibvs::control`.
    pub fn estimate(&self) -> FeaturesRef<'_> {
        self.bufs.estimate()
    }
}

impl EstimatorData {
    /// The pose model `cMo_m` when the scheme keeps one.
    pub fn c_m_o_model(&self) -> Option<Pose> {
        self.has_pose.then_some(self.c_m_o_m)
    }

    /// The filter's state (estimate, covariance, last update), for the
    /// filter correction.
    pub fn filter(&self) -> Option<&FilterData> {
        self.filter.as_ref()
    }

    /// The report of the last [`Estimator::correct`] (None before the first
    /// one, or after [`Self::reset`]).
    pub fn last_correction(&self) -> Option<&CorrectionReport> {
        self.last.as_ref()
    }
}
