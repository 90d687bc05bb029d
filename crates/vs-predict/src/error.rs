//! The error type of `vs-predict`.

use vs_geom::GeomError;

/// Everything that can go wrong in `vs-predict`: each variant names the
/// offending value and, where there is one, its index.
///
/// When [`crate::Estimator::predict`] or [`crate::Estimator::correct`] returns
/// an error, the [`crate::EstimatorData`] it was given is left exactly as it was
/// before the call (every step is computed into scratch buffers and committed
/// only once it has been checked).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PredictError {
    /// A geometric failure from `vs-geom`, with the step in which it happened.
    /// A model point at or behind the camera plane is reported here as
    /// [`GeomError::PointBehindCamera`], carrying the point's index and depth.
    #[error("{context}: {source}")]
    Geom {
        /// Which step failed (for example `"pose prediction (8)"`).
        context: &'static str,
        /// The underlying error.
        #[source]
        source: GeomError,
    },
    /// A NaN or infinite number where a finite one is required.
    #[error("non-finite value in {what} at index {index}: {value}")]
    NonFinite {
        /// What the value is (`"camera twist"`, `"measurement"`, ...).
        what: &'static str,
        /// Index of the component (twist) or feature (measurement, prediction).
        index: usize,
        /// The value itself.
        value: f64,
    },
    /// The frame period is not a positive finite number of seconds.
    #[error("invalid frame period tau = {tau} s (must be finite and > 0)")]
    BadPeriod {
        /// The period given, seconds.
        tau: f64,
    },
    /// Two sizes that must agree do not (measurements or workspace built for a
    /// target with another number of points).
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which buffer or argument.
        what: &'static str,
        /// The size the estimator's target requires.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// The target has no point.
    #[error("the target model has no point")]
    EmptyTarget,
    /// The image model is lost: an earlier image prediction (4)(5) (or the
    /// pose model moved with it) put feature `index` at or behind the camera
    /// plane or made it non-finite. The estimate stays the last consistent
    /// one (the features measured since are still copied in by
    /// [`crate::Estimator::correct`]), and every
    /// [`crate::Estimator::predict`] is refused with this error until the
    /// model is re-initialised by [`crate::EstimatorData::reset`] (from a pose
    /// found by a closed-form PnP of the measured points, for example
    /// `vs_geom::solve_pnp`).
    #[error(
        "image model lost (feature {index} reached {value} at the prediction that failed): \
         re-initialise it with EstimatorData::reset"
    )]
    ModelLost {
        /// The feature whose prediction failed first.
        index: usize,
        /// Its predicted depth (m), or the non-finite value.
        value: f64,
    },
    /// A scheme or threshold parameter out of its domain.
    #[error("invalid parameter {what} = {value}")]
    InvalidParameter {
        /// Which parameter (`"correction iterations"`, `"correction tolerance"`, ...).
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The filter correction after a prediction other than the exact pose
    /// prediction (8): the filter propagates its estimate and covariance
    /// with the exact motion, so `image` (4)(5) or `euler` would keep two
    /// models that disagree.
    #[error(
        "correction = \"filter\" needs prediction = {{ pose = \"exact\" }} (the filter's own prediction)"
    )]
    FilterNeedsExactPose,
}

impl PredictError {
    /// Wraps a [`GeomError`] with the step in which it happened.
    pub fn geom(context: &'static str, source: GeomError) -> Self {
        Self::Geom { context, source }
    }

    /// The index of the model point at or behind the camera, when that is the
    /// error.
    pub fn point_behind_camera(&self) -> Option<usize> {
        match self {
            Self::Geom {
                source: GeomError::PointBehindCamera { index, .. },
                ..
            } => Some(*index),
            _ => None,
        }
    }
}

/// Shorthand for results of this crate.
pub type Result<T> = core::result::Result<T, PredictError>;
