//! The error type of `vs-robot`.

use std::path::PathBuf;
use vs_geom::GeomError;

/// Everything that can go wrong in `vs-robot`. Each variant names what is at
/// fault: the file (or `"<string>"` for XML given in memory), the link, the
/// joint, or the offending value and its index.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RobotError {
    /// The URDF file could not be read (missing, unreadable, not UTF-8).
    #[error("cannot read URDF file {}: {reason}", path.display())]
    Io {
        /// The path given.
        path: PathBuf,
        /// The operating system's message.
        reason: String,
    },
    /// The XML is malformed, or is not a URDF that urdf-rs can read.
    #[error("malformed URDF in {source_name}: {reason}")]
    Parse {
        /// The file (or `"<string>"`).
        source_name: String,
        /// urdf-rs's message.
        reason: String,
    },
    /// The URDF is refused before parsing: larger than [`crate::MAX_URDF_BYTES`]
    /// or nested deeper than [`crate::MAX_URDF_DEPTH`] elements (the parser
    /// recurses once per level, so a deep file would overflow the stack).
    #[error("URDF {source_name} refused before parsing: {reason}")]
    TooLarge {
        /// The file (or `"<string>"`).
        source_name: String,
        /// Which bound is exceeded, with the value and the bound.
        reason: String,
    },
    /// A link named as base or tip is not declared in the URDF.
    #[error("unknown link '{link}' in {source_name} (declared links: {known})")]
    UnknownLink {
        /// The file (or `"<string>"`).
        source_name: String,
        /// The link asked for.
        link: String,
        /// The links the file declares, comma-separated (at most 20, then `...`).
        known: String,
    },
    /// The two links are in different trees of the file: no joint path joins them.
    #[error("no kinematic path from link '{base}' to link '{tip}' in {source_name}")]
    NoPath {
        /// The file (or `"<string>"`).
        source_name: String,
        /// The base link asked for.
        base: String,
        /// The tip link asked for.
        tip: String,
    },
    /// A joint on the base-to-tip path has a type this crate does not model
    /// (floating, planar, spherical) or is a `mimic` joint.
    #[error("unsupported joint '{joint}' ({kind}) on the path in {source_name}")]
    UnsupportedJoint {
        /// The file (or `"<string>"`).
        source_name: String,
        /// The joint's name.
        joint: String,
        /// Its type, or `"mimic"`.
        kind: String,
    },
    /// A joint on the path carries an unusable value: a non-finite origin, a
    /// zero or non-finite axis on a moving joint.
    #[error("invalid joint '{joint}' in {source_name}: {reason}")]
    InvalidJoint {
        /// The file (or `"<string>"`).
        source_name: String,
        /// The joint's name.
        joint: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The links and joints do not form a tree: a joint names an undeclared
    /// link, a link has two parent joints, or the parent relation has a cycle.
    #[error("not a kinematic tree in {source_name}: {reason}")]
    MalformedTree {
        /// The file (or `"<string>"`).
        source_name: String,
        /// What is wrong.
        reason: String,
    },
    /// Two sizes that must agree do not (a `q` of the wrong length, a workspace
    /// built for another chain, an output slice of the wrong length).
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument or buffer.
        what: &'static str,
        /// The size required.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// A NaN or infinite joint value.
    #[error("non-finite {what} at index {index} (joint '{joint}'): {value}")]
    NonFiniteJoint {
        /// What the value is (`"joint position q"`, `"joint velocity q_dot"`).
        what: &'static str,
        /// The joint index in the chain.
        index: usize,
        /// The joint's name.
        joint: String,
        /// The value itself.
        value: f64,
    },
    /// A parameter out of its domain (a negative damping, a negative or
    /// non-finite perturbation size).
    #[error("invalid parameter {what}: {value}")]
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The Jacobian is singular and damping is disabled, so no joint velocity
    /// realises the twist.
    #[error(
        "singular Jacobian (smallest singular value {min_singular_value}) with damping disabled"
    )]
    Singular {
        /// The smallest singular value of the Jacobian.
        min_singular_value: f64,
    },
    /// An error from `vs-geom` (a non-finite twist, for example).
    #[error(transparent)]
    Geom(#[from] GeomError),
}

/// Shorthand for results of this crate.
pub type Result<T> = core::result::Result<T, RobotError>;
