//! The pieces a ViSP or Corke user calls directly: the interaction matrix of
//! points (Corke's `visjac_p`, ViSP's `vpFeatureBuilder` + `interaction()`),
//! velocity twist matrices (`vpVelocityTwistMatrix`) and the pose from points
//! with every candidate (`vpPose`).

use crate::arrays::{Dim, f64_1d, f64_2d, points3, pose, pose_out};
use crate::errors::{IntoPy, value_error};
use crate::geom::PyCamera;
use crate::limits::{
    MAX_DISTANCE, MAX_FEATURES, MAX_NORMALIZED, MAX_PIXELS, bounded, finite_result,
};
use numpy::{PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use vs_geom::{ImagePoint, Pixel, VelocityTwistMatrix, point_interaction};

/// Depths `Z` of one point or of each: a number for all, or an (N,) array.
fn depths(obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    let z = if let Ok(z) = obj.extract::<f64>() {
        vec![z; n]
    } else {
        let a = f64_1d(obj, "depths", Dim::Is(n))?;
        a.as_slice()?.to_vec()
    };
    for (i, v) in z.iter().enumerate() {
        // in front of the camera: `1/Z` of (3) is finite and the point seen
        if !(*v > 0.0 && *v <= MAX_DISTANCE) {
            return Err(value_error(format!(
                "depths[{i}] = {v}: a depth must be > 0 (in front of the camera) and at most {MAX_DISTANCE:e} m"
            )));
        }
    }
    Ok(z)
}

/// The interaction matrix of N point features, (3) of the paper stacked:
/// rows `2i, 2i+1` are `L(s_i, Z_i) = [-1/Z, 0, x/Z, x y, -(1 + x^2), y ;
/// 0, -1/Z, y/Z, 1 + y^2, -x y, -x]`, so that `s_dot = L c_v` for the camera
/// twist `c_v = (v, w)` (Corke's `visjac_p` in normalized coordinates).
///
/// Args:
///     points_xy: (N, 2) normalized coordinates `(x, y)` (1 to 1024 points;
///         pixels with `camera=`).
///     depths: the points' depths Z (m, > 0): a number for all or (N,).
///     camera: when given, `points_xy` are pixels, converted to normalized
///         coordinates (the matrix stays the normalized one).
///
/// Returns:
///     (2N, 6) float64 array.
///
/// Raises:
///     ShapeError, InvalidValueError: a coordinate above 1e6 (1e9 px) in
///         magnitude or not finite, a depth not in (0, 1e6].
#[pyfunction]
#[pyo3(signature = (points_xy, depths, *, camera=None))]
pub fn interaction_matrix<'py>(
    py: Python<'py>,
    points_xy: &Bound<'py, PyAny>,
    depths: &Bound<'py, PyAny>,
    camera: Option<&PyCamera>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let s = normalized_points(points_xy, "points_xy", camera, 1)?;
    let z = self::depths(depths, s.len())?;
    let out = PyArray2::<f64>::zeros(py, [2 * s.len(), 6], false);
    {
        // fresh array, no other reference: the write cannot conflict
        let mut w = out.readwrite();
        let mut a = w.as_array_mut();
        for (i, (p, z)) in s.iter().zip(&z).enumerate() {
            let l = point_interaction(p, *z);
            finite_result("interaction_matrix", l.as_slice())?;
            for r in 0..2 {
                for c in 0..6 {
                    a[[2 * i + r, c]] = l[(r, c)];
                }
            }
        }
    }
    Ok(out)
}

/// (N, 2) points as normalized image points, at least `min` and at most
/// 1024 of them, bounded (pixels converted with `camera`).
fn normalized_points(
    obj: &Bound<'_, PyAny>,
    name: &str,
    camera: Option<&PyCamera>,
    min: usize,
) -> PyResult<Vec<ImagePoint>> {
    let a = f64_2d(obj, name, Dim::Any("N"), Dim::Is(2))?;
    let v = a.as_array();
    let n = v.nrows();
    if n < min || n > MAX_FEATURES {
        return Err(value_error(format!(
            "{name}: {n} points (expected {min} to {MAX_FEATURES})"
        )));
    }
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let (a0, a1) = (v[(i, 0)], v[(i, 1)]);
        let max = if camera.is_some() {
            MAX_PIXELS
        } else {
            MAX_NORMALIZED
        };
        bounded(&format!("{name}[{i}, 0]"), a0, max)?;
        bounded(&format!("{name}[{i}, 1]"), a1, max)?;
        let s = match camera {
            Some(c) => c.inner.to_normalized(&Pixel::new(a0, a1)),
            None => ImagePoint::new(a0, a1),
        };
        bounded(&format!("{name}[{i}] (normalized)"), s.x, MAX_NORMALIZED)?;
        bounded(&format!("{name}[{i}] (normalized)"), s.y, MAX_NORMALIZED)?;
        out.push(s);
    }
    Ok(out)
}

/// The velocity twist matrix `aVb` (6 x 6) of a pose `aMb`:
/// `[aRb, [a t_b]x aRb; 0, aRb]`, which maps a twist expressed in frame b
/// to the same motion expressed in frame a, `a_v = aVb b_v` (ViSP's
/// `vpVelocityTwistMatrix(aMb)`).
///
/// Args:
///     a_m_b: 4 x 4 or 6-vector pose.
#[pyfunction]
pub fn velocity_twist_matrix<'py>(
    py: Python<'py>,
    a_m_b: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = pose(a_m_b, "a_m_b")?;
    let m = VelocityTwistMatrix::from_pose(&p).to_matrix();
    finite_result("velocity_twist_matrix", m.as_slice())?;
    let out = PyArray2::<f64>::zeros(py, [6, 6], false);
    {
        // fresh array, no other reference: the write cannot conflict
        let mut w = out.readwrite();
        let mut a = w.as_array_mut();
        for r in 0..6 {
            for c in 0..6 {
                a[[r, c]] = m[(r, c)];
            }
        }
    }
    Ok(out)
}

/// The pose of a target from its points' images (PnP), every candidate:
/// P3P (Grunert) for 3 points (up to 4 poses, all exact), the two IPPE
/// poses of a planar target of 4 or more points (the two sides of the
/// planar ambiguity), P3P on triples for other targets; each candidate
/// refined by Levenberg-Marquardt on all points.
///
/// Args:
///     o_points: (N, 3) target points, metres (3 to 1024, not collinear).
///     s: (N, 2) their images, normalized (pixels with `camera=`).
///     camera: when given, `s` is in pixels.
///
/// Returns:
///     list of (c_m_o, rms): the candidate poses (4 x 4), least residual
///     first, with their RMS reprojection residual per coordinate
///     (normalized units).
///
/// Raises:
///     ShapeError, InvalidValueError: fewer than 3 points, collinear or
///         coinciding points, no pose with every point in front.
#[pyfunction]
#[pyo3(signature = (o_points, s, *, camera=None))]
pub fn solve_pnp<'py>(
    py: Python<'py>,
    o_points: &Bound<'py, PyAny>,
    s: &Bound<'py, PyAny>,
    camera: Option<&PyCamera>,
) -> PyResult<Vec<(Bound<'py, PyArray2<f64>>, f64)>> {
    let pts = points3(o_points, "o_points")?;
    let s = normalized_points(s, "s", camera, 1)?;
    if s.len() != pts.len() {
        return Err(crate::errors::shape_error(format!(
            "s: {} points for {} o_points",
            s.len(),
            pts.len()
        )));
    }
    let x: Vec<f64> = s.iter().map(|p| p.x).collect();
    let y: Vec<f64> = s.iter().map(|p| p.y).collect();
    let sol = py.detach(|| vs_geom::solve_pnp(&pts, &x, &y)).py_err()?;
    let mut out = Vec::new();
    for c in sol.as_slice() {
        finite_result("solve_pnp", c.c_m_o.to_homogeneous().as_slice())?;
        finite_result("solve_pnp: rms", &[c.rms])?;
        out.push((pose_out(py, &c.c_m_o), c.rms));
    }
    Ok(out)
}
