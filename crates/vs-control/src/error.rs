//! The error type of `vs-control`.

use vs_geom::GeomError;

/// Everything that can go wrong in `vs-control`: each variant names the
/// offending value and, where there is one, its index.
///
/// Poor conditioning in a frame is not an error (the law falls back to the SVD
/// and says so in [`crate::ControlOutput::solve`]), and neither is a loss of
/// features (that is [`crate::StopOutcome::TooFewFeatures`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// An error of the geometry layer (intrinsics, window, projection, SVD).
    #[error(transparent)]
    Geom(#[from] GeomError),
    /// The task sequence is empty.
    #[error("the task sequence is empty: at least one task is needed")]
    NoTasks,
    /// A task has no feature at all.
    #[error("task {task} has no feature")]
    EmptyTask {
        /// Index of the task in the sequence.
        task: usize,
    },
    /// A task's `s_star` or `z_star` does not have the number of features of
    /// the first task (every task of a sequence servoes the same features).
    #[error("task {task}: {what} has {got} entries, expected {expected}")]
    TaskSizeMismatch {
        /// Index of the task in the sequence.
        task: usize,
        /// `"s_star"` or `"z_star"`.
        what: &'static str,
        /// The number of features of the sequence.
        expected: usize,
        /// The number given.
        got: usize,
    },
    /// A per-frame input does not have one entry per feature.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument (`"s"`, `"z"`, `"measured"`).
        what: &'static str,
        /// The number of features of the task.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A NaN or infinite number where a finite one is required.
    #[error("non-finite value in {what} at index {index}: {value}")]
    NonFinite {
        /// What the value is (`"s"`, `"z"`, `"s_star"`, `"e_v_c"`, `"t"`).
        what: &'static str,
        /// Index of the feature (or component).
        index: usize,
        /// The value itself.
        value: f64,
    },
    /// A depth at or below [`vs_geom::MIN_DEPTH`].
    #[error("{what}[{index}] = {z} m is at or behind the camera plane (must exceed {min} m)")]
    DepthTooSmall {
        /// `"z"` (per-frame estimate) or `"z_star"` (a task).
        what: &'static str,
        /// Index of the feature.
        index: usize,
        /// The depth given, metres.
        z: f64,
        /// [`vs_geom::MIN_DEPTH`], metres.
        min: f64,
    },
    /// A configuration value out of its domain.
    #[error("invalid parameter {what} = {value}: {reason}")]
    InvalidParameter {
        /// The field, as written in the configuration (`"gain.at_zero"`, ...).
        what: &'static str,
        /// Its value.
        value: f64,
        /// The domain it must lie in.
        reason: &'static str,
    },
    /// The sequence has fewer features than `min_points`: with it, every frame
    /// would end with [`crate::StopOutcome::TooFewFeatures`].
    #[error("the tasks have {features} features, fewer than min_points = {min_points}")]
    TooFewTaskFeatures {
        /// Features of each task.
        features: usize,
        /// The configured minimum.
        min_points: usize,
    },
    /// The time went backwards within a task (`t` below the task's start).
    #[error("time {t} s is before the start of the current task at {start} s")]
    TimeBackwards {
        /// The time given, seconds.
        t: f64,
        /// The time of the task's first frame, seconds.
        start: f64,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = core::result::Result<T, ControlError>;

/// `Err(NonFinite)` for the first non-finite value of `values`.
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(ControlError::NonFinite {
            what,
            index,
            value: values[index],
        }),
    }
}
