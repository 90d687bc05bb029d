//! The error type of `vs-geom`, and the length check of arrays that must
//! describe the same N points.

/// `Err(GeomError::DimensionMismatch)` naming the first slice whose length is
/// not `n`, as `check_lengths!(n, [("name", len), ...])`. The lengths are
/// compared in line; the table of names is built only on the cold error path
/// (on the per-frame path this is a handful of compares and no stores).
macro_rules! check_lengths {
    ($n:expr, [$(($what:expr, $len:expr $(,)?)),+ $(,)?] $(,)?) => {{
        let n: usize = $n;
        if true $(&& $len == n)+ {
            Ok(())
        } else {
            Err($crate::error::length_mismatch(n, &[$(($what, $len)),+]))
        }
    }};
}

/// Everything that can go wrong in `vs-geom`: each variant names the offending
/// value and, where there is one, its index.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GeomError {
    /// A NaN or infinite number was given where a finite one is required.
    #[error("non-finite value in {what} at index {index}: {value}")]
    NonFinite {
        /// What the value is (for example `"twist"`, `"object point"`).
        what: &'static str,
        /// Index of the offending component or point.
        index: usize,
        /// The value itself.
        value: f64,
    },
    /// A point lies at or behind the camera plane (`Z <= MIN_DEPTH`).
    #[error("point {index} is at or behind the camera plane: Z = {z} m (must exceed {min} m)")]
    PointBehindCamera {
        /// Index of the point in the target.
        index: usize,
        /// Its depth in the camera frame, metres.
        z: f64,
        /// The minimum depth accepted, metres ([`crate::MIN_DEPTH`]).
        min: f64,
    },
    /// Two sizes that must agree do not.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which buffer or argument.
        what: &'static str,
        /// The size required.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// A camera parameter out of its domain (focal lengths must be positive,
    /// sizes non-zero, every value finite).
    #[error("invalid camera intrinsics: {what} = {value}")]
    InvalidIntrinsics {
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// A field-of-view window whose minimum is not below its maximum.
    #[error("invalid image window: {what} (min {min}, max {max})")]
    InvalidWindow {
        /// Which axis (`"u"` or `"v"`).
        what: &'static str,
        /// The lower bound given.
        min: f64,
        /// The upper bound given.
        max: f64,
    },
    /// No feature at all where at least one is needed.
    #[error("empty feature set")]
    EmptyFeatureSet,
    /// The SVD did not converge (faer reported no convergence).
    #[error("the singular value decomposition did not converge")]
    SvdNoConvergence,
    /// Fewer points than a solver needs.
    #[error("{what}: {got} points given, at least {required} needed")]
    TooFewPoints {
        /// Which solver.
        what: &'static str,
        /// The number of points given.
        got: usize,
        /// The minimum it needs.
        required: usize,
    },
    /// A point configuration that does not determine the solution (for example
    /// collinear object points for a pose).
    #[error("degenerate configuration: {what}")]
    Degenerate {
        /// What is degenerate.
        what: &'static str,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = core::result::Result<T, GeomError>;

/// Returns `Err(NonFinite)` for the first non-finite value of `values`.
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(GeomError::NonFinite {
            what,
            index,
            value: values[index],
        }),
    }
}

/// The error of `check_lengths!`: the first slice whose length is not `n`.
#[cold]
pub(crate) fn length_mismatch(n: usize, lengths: &[(&'static str, usize)]) -> GeomError {
    let (what, got) = lengths
        .iter()
        .copied()
        .find(|&(_, got)| got != n)
        .unwrap_or(("slices", n));
    GeomError::DimensionMismatch {
        what,
        expected: n,
        got,
    }
}
