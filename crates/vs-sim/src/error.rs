//! The error type of `vs-sim`.

use std::path::{Path, PathBuf};

/// Everything that can go wrong in a simulation: each variant names the file,
/// key or value at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A file or directory could not be read or written.
    #[error("{path}: cannot {op}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What failed: `"read"`, `"write"`.
        op: &'static str,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A scenario file is not valid TOML or does not match the format
    /// (unknown key, wrong type, missing key): the message names the line and key.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// toml's message (with line, column and key).
        message: String,
    },
    /// A scenario value is out of its domain.
    #[error("{path}: invalid value for `{key}`: {reason}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The key at fault (dotted path).
        key: String,
        /// Why it is invalid.
        reason: String,
    },
    /// Writing an output failed.
    #[error("{path}: cannot write: {reason}")]
    Output {
        /// The output file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Geometry error during the run.
    #[error("geometry: {0}")]
    Geom(#[from] vs_geom::GeomError),
    /// Estimator error during the run.
    #[error("estimator: {0}")]
    Predict(#[from] vs_predict::PredictError),
    /// Robot error during the run.
    #[error("robot: {0}")]
    Robot(#[from] vs_robot::RobotError),
    /// Control error during the run.
    #[error("control: {0}")]
    Control(#[from] vs_control::ControlError),
    /// A signal (SIGINT, SIGTERM) stopped the command while it wrote; its
    /// temporary outputs were removed (the CLI's signal handler, docs/limits.md).
    #[error("interrupted by a signal: the outputs being written were removed")]
    Interrupted,
    /// A run's state handed to a simulation other than the one that made it
    /// (`Simulation::step`, `Simulation::finish`).
    #[error("simulation `{simulation}`: the run's data was made by another simulation")]
    ForeignData {
        /// The simulation it was handed to.
        simulation: String,
    },
}

impl SimError {
    /// A read of `path` failed.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            op: "read",
            source,
        }
    }

    /// A write (creation, rename or removal) of `path` failed.
    pub fn write_io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            op: "write",
            source,
        }
    }
}
