//! The error type of `vs-vision`.

use std::path::PathBuf;

/// Everything that can go wrong when rendering, detecting or associating:
/// each variant names the value, index or file at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VisionError {
    /// A configuration value is out of its domain.
    #[error("invalid {what}: {value}")]
    InvalidParameter {
        /// Which parameter (and its domain).
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// A dot of the target is not usable (non-finite centre or normal, zero
    /// normal, radius not finite and positive).
    #[error("dot {index}: {reason}")]
    InvalidDot {
        /// Index of the dot.
        index: usize,
        /// Why.
        reason: &'static str,
    },
    /// A clutter blob or a sheet has a non-finite or out-of-domain value.
    #[error("{what} {index}: {reason}")]
    InvalidShape {
        /// `blob` or `sheet`.
        what: &'static str,
        /// Index in the slice given.
        index: usize,
        /// Why.
        reason: &'static str,
    },
    /// A slice does not have the length the object was built for.
    #[error("{what}: expected length {expected}, got {got}")]
    LengthMismatch {
        /// What was passed.
        what: &'static str,
        /// Length expected.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// An image does not have the size the detector was built for.
    #[error("image is {got_width} x {got_height}, expected {width} x {height}")]
    ImageSize {
        /// Expected width, pixels.
        width: u32,
        /// Expected height, pixels.
        height: u32,
        /// Given width.
        got_width: u32,
        /// Given height.
        got_height: u32,
    },
    /// The image holds more above-threshold runs than the detector's
    /// capacity (raise `max_runs`, or the threshold).
    #[error("more than {max} above-threshold runs in the image (row {row})")]
    TooManyRuns {
        /// The capacity.
        max: usize,
        /// Row at which the capacity was exceeded.
        row: u32,
    },
    /// More blobs passed the area filter than the detector's capacity.
    #[error("{found} blobs pass the area filter, capacity is {max}")]
    TooManyDetections {
        /// Blobs found so far.
        found: usize,
        /// The capacity.
        max: usize,
    },
    /// More detections than the tracker was built for.
    #[error("{got} detections, the tracker was built for at most {max}")]
    TooManyCandidates {
        /// Detections given.
        got: usize,
        /// The capacity.
        max: usize,
    },
    /// Geometry error (bad pose).
    #[error("geometry: {0}")]
    Geom(#[from] vs_geom::GeomError),
    /// Writing an image failed.
    #[error("{path}: cannot write image: {reason}")]
    Image {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// `Result` with [`VisionError`].
pub type Result<T> = core::result::Result<T, VisionError>;
