//! The bounds of the Python API and its integer arguments.
//!
//! Every integer argument is an [`Int`]: any Python `int` (or object with
//! `__index__`, such as `numpy.int64`) is taken as it is, and the conversion
//! to the Rust type happens in [`Int::get`] against the argument's bound, so
//! that a negative, huge or non-integer value is an `InvalidValueError`
//! naming the argument and its range, not pyo3's `OverflowError` or
//! `TypeError`, and a size is checked before anything is allocated. The
//! bounds are stated in docs/python.md.

use crate::errors::value_error;
use pyo3::prelude::*;
use pyo3::types::PyInt;
use pyo3::{Borrowed, PyErr};

/// Features of a measurement set, a tracker, a task or a target (N). The
/// tracker's assignment costs `O(N^2 (N + max_detections))` a frame: at 1024
/// features and 4096 detections about 5e9 operations, seconds rather than a
/// hang; the simulator's scenarios allow 256 points.
pub const MAX_FEATURES: usize = 1024;

/// Detections a detector keeps and a tracker assigns per image (the
/// simulator's detector keeps 64).
pub const MAX_DETECTIONS: usize = 4096;

/// Width or height of a camera or of a detector's image, pixels (the
/// simulator's `MAX_IMAGE_SIDE`).
pub const MAX_IMAGE_SIDE: u32 = 65_536;

/// Pixels of a detector's image (`width * height`), 2^26: 64 MiB of grey
/// levels, an 8192 x 8192 image (a 20 megapixel camera fits). 100000 x 100000
/// reserved 10 GB.
pub const MAX_IMAGE_PIXELS: u64 = 1 << 26;

/// Largest magnitude of a normalized image coordinate `x = X / Z` given to
/// the estimator or the law: 1e6 is 89.99994 degrees off the optical axis.
/// Below it the interaction matrix (entries up to `x^2`, 1e12) and the
/// squared errors (1e12 per feature) stay far from overflow; 1e300 made the
/// residual and the error norm `inf`.
pub const MAX_NORMALIZED: f64 = 1e6;

/// Largest magnitude of a depth or of a target point's coordinate, metres
/// (the simulator's `MAX_DISTANCE_M` is 1e3; 1e6 leaves room for other
/// units of length while `Z^2` stays far from overflow).
pub const MAX_DISTANCE: f64 = 1e6;

/// Focal lengths `px`, `py` of a `Camera`, pixels: at least 1e-3 (below it
/// one pixel is over 1000 normalized units, 89.94 degrees) and at most 1e6
/// (the simulator's `MAX_FOCAL_PX`).
pub const FOCAL_RANGE: (f64, f64) = (1e-3, 1e6);

/// Largest magnitude of a principal point coordinate and of a pixel
/// coordinate converted by a `Camera`, pixels (the simulator's `MAX_PIXELS`
/// is 1e5; 1e9 is far outside any sensor).
pub const MAX_PIXELS: f64 = 1e9;

/// A Python integer argument, converted and bounded by [`Int::get`].
#[derive(Clone, Debug)]
pub struct Int(Value);

#[derive(Clone, Debug)]
enum Value {
    /// An integer within `i64`.
    Small(i64),
    /// An integer outside `i64`: its decimal digits, shortened.
    Huge(String),
    /// Not an integer: its type's name.
    NotInt(String),
}

impl Int {
    /// The integer `v` (a default value in a signature).
    pub const fn new(v: i64) -> Self {
        Self(Value::Small(v))
    }

    /// The value as `T`, when it lies in `min..=max`; otherwise an
    /// `InvalidValueError` naming `name` and the range.
    pub fn get<T>(&self, name: &str, min: u64, max: u64) -> PyResult<T>
    where
        T: TryFrom<u64>,
    {
        let range = || format!("an integer in {min}..={max}");
        match &self.0 {
            &Value::Small(v) => match u64::try_from(v) {
                Ok(u) if (min..=max).contains(&u) => T::try_from(u)
                    .map_err(|_| value_error(format!("{name} = {v}: expected {}", range()))),
                _ => Err(value_error(format!("{name} = {v}: expected {}", range()))),
            },
            Value::Huge(digits) => Err(value_error(format!(
                "{name} = {digits}: expected {}",
                range()
            ))),
            Value::NotInt(type_name) => Err(value_error(format!(
                "{name}: expected {}, got {type_name}",
                range()
            ))),
        }
    }

    /// A size in `1..=max`.
    pub fn size(&self, name: &str, max: usize) -> PyResult<usize> {
        self.get(name, 1, max as u64)
    }

    /// A count in `0..=usize::MAX`.
    pub fn count(&self, name: &str) -> PyResult<usize> {
        self.get(name, 0, usize::MAX as u64)
    }
}

impl core::fmt::Display for Int {
    /// The value as the caller wrote it (digits, or the type of a
    /// non-integer).
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match &self.0 {
            Value::Small(v) => write!(f, "{v}"),
            Value::Huge(digits) => f.write_str(digits),
            Value::NotInt(type_name) => write!(f, "a {type_name}"),
        }
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Int {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        // bool is an int subclass in Python; a flag given for a size is a
        // mistake, not 0 or 1
        let type_name = || {
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "object".to_string())
        };
        if obj.is_instance_of::<pyo3::types::PyBool>() {
            return Ok(Self(Value::NotInt(type_name())));
        }
        if let Ok(v) = obj.extract::<i64>() {
            return Ok(Self(Value::Small(v)));
        }
        // an int beyond i64 (2**64), or an object with __index__ giving one
        let index = if obj.is_instance_of::<PyInt>() {
            Some(obj.to_owned())
        } else {
            obj.py()
                .import("operator")
                .and_then(|op| op.call_method1("index", (obj,)))
                .ok()
        };
        Ok(Self(match index {
            Some(i) => {
                let digits = i
                    .str()
                    .map(|s| s.to_string())
                    .unwrap_or_else(|_| "an integer of thousands of digits".to_string());
                // a 10^5-digit integer is not echoed whole
                let shown = if digits.len() > 40 {
                    format!("{}... ({} digits)", &digits[..20], digits.len())
                } else {
                    digits
                };
                Value::Huge(shown)
            }
            None => Value::NotInt(type_name()),
        }))
    }
}

/// `InvalidValueError` unless every value is finite: the check of a result
/// before it is returned (`what` names it).
pub fn finite_result(what: &str, values: &[f64]) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(value_error(format!(
            "{what}: the result is not finite (component {i} = {}); the inputs are too large",
            values[i]
        ))),
    }
}

/// `InvalidValueError` unless `|v| <= max` (NaN refused too).
pub fn bounded(what: &str, v: f64, max: f64) -> PyResult<()> {
    if v.abs() <= max {
        Ok(())
    } else {
        Err(value_error(format!(
            "{what} = {v}: must be finite with magnitude at most {max:e}"
        )))
    }
}
