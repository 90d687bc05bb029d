//! The error type of `vs-mpc`.

use vs_geom::GeomError;
use vs_predict::PredictError;

/// Everything that can go wrong in `vs-mpc`: each variant names the offending
/// value, size or solver status.
///
/// A failed [`crate::Mpc::solve`] leaves the warm start of the
/// [`crate::MpcData`] unchanged (the next frame starts from the last good
/// solution); [`crate::Mpc::control`] turns every error into the documented
/// fallback.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MpcError {
    /// A configuration parameter out of its domain.
    #[error("invalid MPC parameter {what} = {value}: {reason}")]
    InvalidParameter {
        /// Which parameter (`"np"`, `"feature_weight"`, ...).
        what: &'static str,
        /// Its value.
        value: f64,
        /// The domain it must lie in.
        reason: &'static str,
    },
    /// Two sizes that must agree do not.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// The size the model requires.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// A NaN or infinite number in an input.
    #[error("non-finite value in {what} at index {index}: {value}")]
    NonFinite {
        /// What the value is (`"desired features"`, `"joint positions"`, ...).
        what: &'static str,
        /// Index of the component.
        index: usize,
        /// The value itself.
        value: f64,
    },
    /// A geometric failure (bad intrinsics or window, a non-finite pose).
    #[error("{context}: {source}")]
    Geom {
        /// Where it happened.
        context: &'static str,
        /// The underlying error.
        #[source]
        source: GeomError,
    },
    /// The prediction over the horizon failed (for example a model point
    /// reaching the camera plane at step `step`).
    #[error("prediction over the horizon failed at step {step}: {source}")]
    Prediction {
        /// The horizon step (1-based) at which it failed.
        step: usize,
        /// The underlying error.
        #[source]
        source: PredictError,
    },
    /// A model point at or behind the camera plane at a horizon step, at the
    /// current iterate.
    #[error("model point {index} at depth {z} (not in front of the camera) at horizon step {step}")]
    PointBehindCamera {
        /// The point's index.
        index: usize,
        /// Its depth, m.
        z: f64,
        /// The horizon step (0 is the current frame).
        step: usize,
    },
    /// The first QP was infeasible: no twist sequence within the bounds meets
    /// the hard rows (joints already beyond what their velocity limits can
    /// bring back within the horizon; with `slack_weight = None` also a
    /// feature already outside the narrowed window). With the default soft
    /// visibility rows a feature outside the window is not infeasible: the
    /// soft QP is solved instead.
    #[error("the MPC problem is infeasible (QP status {status})")]
    Infeasible {
        /// The QP solver's status.
        status: &'static str,
    },
    /// The QP solver stopped without a solution (iteration or time limit,
    /// numerical failure).
    #[error("the QP solver failed (status {status}) at SQP iteration {iteration}")]
    SolverFailed {
        /// The QP solver's status.
        status: &'static str,
        /// The SQP iteration (0-based).
        iteration: usize,
    },
    /// A QP's matrix `H` is not positive definite to working precision (the
    /// dual active-set solver needs a strictly convex QP): the Cholesky pivot
    /// `index` was `value`.
    #[error("the QP matrix is not positive definite: Cholesky pivot {index} = {value}")]
    NotPositiveDefinite {
        /// The pivot's index.
        index: usize,
        /// The pivot (before its square root).
        value: f64,
    },
    /// The QP solver refused the problem data (a setup error of the solver).
    #[error("the QP solver refused the problem: {reason}")]
    Setup {
        /// The solver's message.
        reason: String,
    },
}

impl MpcError {
    /// Wraps a [`GeomError`] with the place it happened.
    pub fn geom(context: &'static str, source: GeomError) -> Self {
        Self::Geom { context, source }
    }
}

/// `Result` with [`MpcError`].
pub type Result<T> = core::result::Result<T, MpcError>;

/// `Err(NonFinite)` naming the first non-finite value of `values`.
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(MpcError::NonFinite {
            what,
            index,
            value: values[index],
        }),
    }
}
