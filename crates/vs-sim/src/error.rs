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

    /// The TOML error `e` of the file `path`. toml's message quotes the
    /// offending line whole, and the key or value it names: a 900 KB line, key
    /// or string value made a 2.7 MB message. Up to `MAX_PARSE_MESSAGE` (2048)
    /// bytes it is kept as it is; above, it is its first line (the line and
    /// column) and toml's own message shortened, without the quoted line.
    pub fn toml(path: &Path, e: &toml::de::Error) -> Self {
        let full = e.to_string();
        let full = full.trim_end();
        let message = if full.len() <= MAX_PARSE_MESSAGE {
            full.to_string()
        } else {
            let at = full
                .lines()
                .next()
                .filter(|l| l.len() <= 100)
                .unwrap_or("TOML parse error");
            format!("{at}: {}", shorten(e.message(), MAX_PARSE_MESSAGE / 4))
        };
        Self::Parse {
            path: path.to_path_buf(),
            message,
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

/// The longest parse message kept whole, bytes: a screenful (toml's message
/// for an ordinary line is about 200 bytes).
pub(crate) const MAX_PARSE_MESSAGE: usize = 2048;

/// `text` cut after `max` bytes (on a character boundary), with the count of
/// the bytes left out.
pub(crate) fn shorten(text: &str, max: usize) -> String {
    if text.len() <= max {
        return text.to_string();
    }
    let mut end = max;
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}... ({} more bytes)", &text[..end], text.len() - end)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A parse error on a very long line, key or value is shortened; an
    /// ordinary one is kept whole, with its quoted line.
    #[test]
    fn toml_messages_are_bounded() {
        #[derive(Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct T {
            a: Option<String>,
        }
        let long = "\u{e9}".repeat(300_000);
        for text in [
            format!("a = \"{long}\" x"),
            format!("k{long} = 1"),
            format!("a = 1{long}"),
        ] {
            let e = toml::from_str::<T>(&text)
                .err()
                .map(|e| SimError::toml(Path::new("f.toml"), &e));
            let msg = e.map(|e| e.to_string()).unwrap_or_default();
            assert!(
                msg.starts_with("f.toml: TOML parse error at line 1"),
                "{}",
                msg.chars().take(80).collect::<String>()
            );
            assert!(msg.len() < MAX_PARSE_MESSAGE, "{} bytes", msg.len());
        }
        let e = toml::from_str::<T>("b = 1")
            .err()
            .map(|e| SimError::toml(Path::new("f.toml"), &e));
        let msg = e.map(|e| e.to_string()).unwrap_or_default();
        assert!(
            msg.contains("b = 1") && msg.contains("unknown field `b`"),
            "{msg}"
        );
    }
}
