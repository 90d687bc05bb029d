//! numpy arrays in and out, with their shape and dtype checked.
//!
//! Inputs are numpy arrays of the documented dtype (float64, bool, uint8);
//! lists and tuples are converted by `numpy.asarray` with that dtype. An array
//! of another dtype is refused, not cast: a float32 image coordinate or an
//! integer joint vector is a mistake the caller should see. Every refusal is a
//! `ShapeError` naming the argument, the expected dtype and shape, and what it
//! got.

use crate::errors::{IntoPy, shape_error};
use crate::limits::{MAX_DISTANCE, MAX_FEATURES, bounded};
use nalgebra::{Matrix4, Point3};
use numpy::{
    PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArrayDyn, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};
use vs_geom::{Pose, Twist};

/// `(s, z)`: (N, 2) normalized coordinates and (N,) depths.
pub type Projected<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// `(s, z, measured)`: (N, 2) coordinates, (N,) depths, (N,) flags.
pub type Features<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
);

/// A dimension of an expected shape: fixed, or any length.
#[derive(Clone, Copy, Debug)]
pub enum Dim {
    /// Exactly this length.
    Is(usize),
    /// Any length (`N` in messages).
    Any(&'static str),
}

impl Dim {
    fn matches(self, n: usize) -> bool {
        match self {
            Dim::Is(m) => m == n,
            Dim::Any(_) => true,
        }
    }

    fn show(self) -> String {
        match self {
            Dim::Is(m) => m.to_string(),
            Dim::Any(name) => name.to_string(),
        }
    }
}

fn show_shape(dims: &[Dim]) -> String {
    match dims {
        [d] => format!("({},)", d.show()),
        _ => format!(
            "({})",
            dims.iter().map(|d| d.show()).collect::<Vec<_>>().join(", ")
        ),
    }
}

/// What `obj` is, for a message: `"int64 array of shape (4, 2)"`, `"str"`.
pub fn describe(obj: &Bound<'_, PyAny>) -> String {
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let shape = a.shape().iter().map(|d| d.to_string()).collect::<Vec<_>>();
        let shape = if shape.len() == 1 {
            format!("({},)", shape[0])
        } else {
            format!("({})", shape.join(", "))
        };
        let dt = a
            .dtype()
            .str()
            .map(|s| s.to_string())
            .unwrap_or_else(|_| "?".to_string());
        format!("{dt} array of shape {shape}")
    } else {
        obj.get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "object".to_string())
    }
}

fn wrong(name: &str, dt: &str, dims: &[Dim], obj: &Bound<'_, PyAny>) -> PyErr {
    shape_error(format!(
        "{name}: expected a {dt} array of shape {}, got {}",
        show_shape(dims),
        describe(obj)
    ))
}

/// `obj` itself when it is an ndarray, else `numpy.asarray(obj, dtype)` for a
/// list or tuple; anything else is refused.
fn as_ndarray<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    dt: &str,
    dims: &[Dim],
) -> PyResult<Bound<'py, PyAny>> {
    if obj.cast::<PyUntypedArray>().is_ok() {
        return Ok(obj.clone());
    }
    if obj.cast::<PyList>().is_ok() || obj.cast::<PyTuple>().is_ok() {
        let np = obj.py().import("numpy")?;
        return np
            .call_method1("asarray", (obj, dt))
            .map_err(|_| wrong(name, dt, dims, obj));
    }
    Err(wrong(name, dt, dims, obj))
}

fn check_dims(
    name: &str,
    dt: &str,
    dims: &[Dim],
    shape: &[usize],
    obj: &Bound<'_, PyAny>,
) -> PyResult<()> {
    if shape.len() != dims.len() || !dims.iter().zip(shape).all(|(d, &n)| d.matches(n)) {
        return Err(wrong(name, dt, dims, obj));
    }
    Ok(())
}

/// A float64 array of shape `(rows, cols)`.
pub fn f64_2d<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    rows: Dim,
    cols: Dim,
) -> PyResult<PyReadonlyArray2<'py, f64>> {
    let dims = [rows, cols];
    let arr = as_ndarray(obj, name, "float64", &dims)?;
    let typed = arr
        .cast::<PyArray2<f64>>()
        .map_err(|_| wrong(name, "float64", &dims, obj))?;
    check_dims(name, "float64", &dims, typed.shape(), obj)?;
    Ok(typed.readonly())
}

/// A float64 array of shape `(len,)`.
pub fn f64_1d<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    len: Dim,
) -> PyResult<PyReadonlyArray1<'py, f64>> {
    let dims = [len];
    let arr = as_ndarray(obj, name, "float64", &dims)?;
    let typed = arr
        .cast::<PyArray1<f64>>()
        .map_err(|_| wrong(name, "float64", &dims, obj))?;
    check_dims(name, "float64", &dims, typed.shape(), obj)?;
    Ok(typed.readonly())
}

/// A bool array of shape `(len,)`.
pub fn bool_1d<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    len: Dim,
) -> PyResult<PyReadonlyArray1<'py, bool>> {
    let dims = [len];
    let arr = as_ndarray(obj, name, "bool", &dims)?;
    let typed = arr
        .cast::<PyArray1<bool>>()
        .map_err(|_| wrong(name, "bool", &dims, obj))?;
    check_dims(name, "bool", &dims, typed.shape(), obj)?;
    Ok(typed.readonly())
}

/// A uint8 image, `(H, W)` grey or `(H, W, 3)` RGB.
pub fn image<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<PyReadonlyArrayDyn<'py, u8>> {
    let msg = || {
        shape_error(format!(
            "{name}: expected a uint8 array of shape (H, W) or (H, W, 3), got {}",
            describe(obj)
        ))
    };
    let typed = obj.cast::<PyArrayDyn<u8>>().map_err(|_| msg())?;
    let shape = typed.shape();
    let ok = match shape {
        [h, w] => *h > 0 && *w > 0,
        [h, w, 3] => *h > 0 && *w > 0,
        _ => false,
    };
    if !ok {
        return Err(msg());
    }
    Ok(typed.readonly())
}

/// The slice of a 1-D readonly array (copied into `out` when not contiguous).
pub fn copy_1d<T: numpy::Element + Copy>(a: &PyReadonlyArray1<'_, T>, out: &mut [T]) {
    if let Ok(s) = a.as_slice() {
        out.copy_from_slice(s);
    } else {
        for (o, v) in out.iter_mut().zip(a.as_array().iter()) {
            *o = *v;
        }
    }
}

/// A fixed-length float64 vector.
pub fn f64_fixed<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    let a = f64_1d(obj, name, Dim::Is(N))?;
    let mut out = [0.0; N];
    copy_1d(&a, &mut out);
    Ok(out)
}

/// (N, 3) float64 target points, `1 <= N <=` [`MAX_FEATURES`], each
/// coordinate finite and at most [`MAX_DISTANCE`] in magnitude.
pub fn points3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Point3<f64>>> {
    let a = f64_2d(obj, name, Dim::Any("N"), Dim::Is(3))?;
    let v = a.as_array();
    feature_count(name, v.nrows())?;
    (0..v.nrows())
        .map(|i| {
            for j in 0..3 {
                bounded(&format!("{name}[{i}, {j}]"), v[(i, j)], MAX_DISTANCE)?;
            }
            Ok(Point3::new(v[(i, 0)], v[(i, 1)], v[(i, 2)]))
        })
        .collect()
}

/// `InvalidValueError` unless `1 <= n <=` [`MAX_FEATURES`].
pub fn feature_count(name: &str, n: usize) -> PyResult<()> {
    if (1..=MAX_FEATURES).contains(&n) {
        Ok(())
    } else {
        Err(crate::errors::value_error(format!(
            "{name}: {n} features (1 to {MAX_FEATURES})"
        )))
    }
}

/// A twist `(vx, vy, vz, wx, wy, wz)` (m/s, rad/s).
pub fn twist(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Twist> {
    let v: [f64; 6] = f64_fixed(obj, name)?;
    let t = Twist::new([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
    t.check_finite().py_err()?;
    Ok(t)
}

/// A pose given as a 4 x 4 homogeneous matrix or a 6-vector
/// `(tx, ty, tz, theta_ux, theta_uy, theta_uz)`, its translation at most
/// [`MAX_DISTANCE`] in magnitude.
pub fn pose(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Pose> {
    let is_6 = match obj.cast::<PyUntypedArray>() {
        Ok(a) => a.ndim() == 1,
        Err(_) => obj.len().is_ok_and(|n| n == 6),
    };
    let p = if is_6 {
        let v: [f64; 6] = f64_fixed(obj, name).map_err(|_| pose_shape_error(name, obj))?;
        Pose::from_vector6(&v).py_err()?
    } else {
        let a =
            f64_2d(obj, name, Dim::Is(4), Dim::Is(4)).map_err(|_| pose_shape_error(name, obj))?;
        let v = a.as_array();
        let m = Matrix4::from_fn(|r, c| v[(r, c)]);
        Pose::from_homogeneous(&m).py_err()?
    };
    let t = p.translation();
    for (i, c) in t.iter().enumerate() {
        bounded(&format!("{name}: translation[{i}]"), *c, MAX_DISTANCE)?;
    }
    Ok(p)
}

fn pose_shape_error(name: &str, obj: &Bound<'_, PyAny>) -> PyErr {
    shape_error(format!(
        "{name}: expected a float64 array of shape (4, 4) (homogeneous) or (6,) (t, theta u), got {}",
        describe(obj)
    ))
}

/// A pose as a 4 x 4 homogeneous matrix.
pub fn pose_out<'py>(py: Python<'py>, p: &Pose) -> Bound<'py, PyArray2<f64>> {
    let m = p.to_homogeneous();
    let out = PyArray2::<f64>::zeros(py, [4, 4], false);
    {
        // fresh array, no other reference: the write cannot conflict
        let mut w = out.readwrite();
        let mut v = w.as_array_mut();
        for r in 0..4 {
            for c in 0..4 {
                v[(r, c)] = m[(r, c)];
            }
        }
    }
    out
}

/// A twist as a float64 array of shape (6,).
pub fn twist_out<'py>(py: Python<'py>, t: &Twist) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, t.to_vector6().as_slice())
}
