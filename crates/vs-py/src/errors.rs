//! Rust errors as Python exceptions.
//!
//! The classes live in `vservo/_errors.py` so that they can inherit from two
//! bases (`vservo.Error` and the builtin that names the kind of failure):
//!
//! | class | bases | raised for |
//! |---|---|---|
//! | `Error` | `Exception` | the base of every error of the package |
//! | `InvalidValueError` | `Error`, `ValueError` | a value outside its domain (a crate's error) |
//! | `ShapeError` | `InvalidValueError` | an array of the wrong shape or dtype |
//! | `NotFoundError` | `Error`, `FileNotFoundError` | a file that does not exist |
//!
//! The message is the Rust error's `Display`, followed by its sources.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyType;
use std::error::Error as StdError;
use std::path::Path;

/// The exception classes of `vservo._errors`.
#[derive(Clone, Copy, Debug)]
pub enum Kind {
    /// `InvalidValueError`.
    Value,
    /// `ShapeError`.
    Shape,
    /// `NotFoundError`.
    NotFound,
}

impl Kind {
    fn class_name(self) -> &'static str {
        match self {
            Kind::Value => "InvalidValueError",
            Kind::Shape => "ShapeError",
            Kind::NotFound => "NotFoundError",
        }
    }
}

/// An exception of class `kind` carrying `message` (a `RuntimeError` when the
/// classes cannot be imported, which only a broken installation does).
pub fn raise(kind: Kind, message: impl Into<String>) -> PyErr {
    let message = message.into();
    Python::attach(|py| {
        let class = py
            .import("vservo._errors")
            .and_then(|m| m.getattr(kind.class_name()))
            .and_then(|c| c.cast_into::<PyType>().map_err(PyErr::from));
        match class {
            Ok(c) => PyErr::from_type(c, message),
            Err(_) => PyRuntimeError::new_err(message),
        }
    })
}

/// `InvalidValueError(message)`.
pub fn value_error(message: impl Into<String>) -> PyErr {
    raise(Kind::Value, message)
}

/// `ShapeError(message)`.
pub fn shape_error(message: impl Into<String>) -> PyErr {
    raise(Kind::Shape, message)
}

/// The error's message with its chain of sources.
fn chain(e: &dyn StdError) -> String {
    let mut s = e.to_string();
    let mut source = e.source();
    while let Some(inner) = source {
        let text = inner.to_string();
        if !s.contains(&text) {
            s.push_str(": ");
            s.push_str(&text);
        }
        source = inner.source();
    }
    s
}

/// A crate error as `InvalidValueError`.
pub fn to_py<E: StdError>(e: E) -> PyErr {
    value_error(chain(&e))
}

/// A `vs-sim` error: a missing file is `NotFoundError`, the rest
/// `InvalidValueError`.
pub fn sim_to_py(e: vs_sim::SimError) -> PyErr {
    if let vs_sim::SimError::Io { source, .. } = &e
        && source.kind() == std::io::ErrorKind::NotFound
    {
        return raise(Kind::NotFound, chain(&e));
    }
    value_error(chain(&e))
}

/// `NotFoundError` unless `path` is an existing file.
pub fn require_file(path: &Path, what: &str) -> PyResult<()> {
    if path.is_file() {
        Ok(())
    } else {
        Err(raise(
            Kind::NotFound,
            format!("{what} {}: no such file", path.display()),
        ))
    }
}

/// `Result<T, E>` to `PyResult<T>` with [`to_py`].
pub trait IntoPy<T> {
    /// The conversion.
    fn py_err(self) -> PyResult<T>;
}

impl<T, E: StdError> IntoPy<T> for Result<T, E> {
    fn py_err(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}
