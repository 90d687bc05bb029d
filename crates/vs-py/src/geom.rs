//! vs-geom for Python: the pinhole camera, the projection of target points and
//! the SE(3) exponential and logarithm.

use crate::arrays::{Dim, f64_2d, points3, pose, pose_out, twist, twist_out};
use crate::errors::{IntoPy, value_error};
use crate::limits::{
    FOCAL_RANGE, Int, MAX_IMAGE_SIDE, MAX_NORMALIZED, MAX_PIXELS, bounded, finite_result,
};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use vs_geom::{CameraIntrinsics, ImagePoint, Pixel, Twist};

/// `Camera(px, py, u0, v0, width, height)`'s arguments, for pickling.
type CameraArgs = (f64, f64, f64, f64, u32, u32);

/// Pinhole intrinsics: `u = u0 + px x`, `v = v0 + py y` (pixels), with the
/// image size.
///
/// Args:
///     px, py: focal length over pixel width / height (pixels, 1e-3 to 1e6).
///     u0, v0: principal point (pixels, magnitude at most 1e9).
///     width, height: image size (pixels, 1 to 65536).
#[pyclass(module = "vservo", frozen, name = "Camera")]
#[derive(Clone, Debug)]
pub struct PyCamera {
    pub(crate) inner: CameraIntrinsics,
}

#[pymethods]
impl PyCamera {
    #[new]
    #[pyo3(signature = (px=800.0, py=800.0, u0=320.0, v0=240.0, width=Int::new(640), height=Int::new(480)))]
    #[pyo3(text_signature = "(px=800.0, py=800.0, u0=320.0, v0=240.0, width=640, height=480)")]
    fn new(px: f64, py: f64, u0: f64, v0: f64, width: Int, height: Int) -> PyResult<Self> {
        let side = u64::from(MAX_IMAGE_SIDE);
        let width: u32 = width.get("width", 1, side)?;
        let height: u32 = height.get("height", 1, side)?;
        let (lo, hi) = FOCAL_RANGE;
        for (what, f) in [("px", px), ("py", py)] {
            if !(lo..=hi).contains(&f) {
                return Err(value_error(format!(
                    "{what} = {f}: the focal length must lie in {lo:e}..={hi:e} pixels"
                )));
            }
        }
        bounded("u0", u0, MAX_PIXELS)?;
        bounded("v0", v0, MAX_PIXELS)?;
        Ok(Self {
            inner: CameraIntrinsics::new(px, py, u0, v0, width, height).py_err()?,
        })
    }

    /// Focal length over pixel width, pixels.
    #[getter]
    fn px(&self) -> f64 {
        self.inner.px
    }
    /// Focal length over pixel height, pixels.
    #[getter]
    fn py(&self) -> f64 {
        self.inner.py
    }
    /// Principal point column, pixels.
    #[getter]
    fn u0(&self) -> f64 {
        self.inner.u0
    }
    /// Principal point row, pixels.
    #[getter]
    fn v0(&self) -> f64 {
        self.inner.v0
    }
    /// Image width, pixels.
    #[getter]
    fn width(&self) -> u32 {
        self.inner.width
    }
    /// Image height, pixels.
    #[getter]
    fn height(&self) -> u32 {
        self.inner.height
    }

    /// The intrinsic matrix `K = [[px, 0, u0], [0, py, v0], [0, 0, 1]]`
    /// (3 x 3): pixels `(u, v, 1)^T = K (x, y, 1)^T`.
    #[getter(K)]
    fn k_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let c = &self.inner;
        let out = PyArray2::<f64>::zeros(py, [3, 3], false);
        {
            // fresh array, no other reference: the write cannot conflict
            let mut w = out.readwrite();
            let mut k = w.as_array_mut();
            k[(0, 0)] = c.px;
            k[(0, 2)] = c.u0;
            k[(1, 1)] = c.py;
            k[(1, 2)] = c.v0;
            k[(2, 2)] = 1.0;
        }
        out
    }

    /// The field of view `(horizontal, vertical)`, radians: the angle
    /// between the rays through the image's opposite edges,
    /// `atan(u0 / px) + atan((width - u0) / px)` and the same in v (with a
    /// principal point off the image the edges' angles are signed).
    #[getter]
    fn fov(&self) -> (f64, f64) {
        let c = &self.inner;
        let w = f64::from(c.width);
        let h = f64::from(c.height);
        (
            (c.u0 / c.px).atan() + ((w - c.u0) / c.px).atan(),
            (c.v0 / c.py).atan() + ((h - c.v0) / c.py).atan(),
        )
    }

    /// Normalized coordinates (N, 2) to pixels (N, 2).
    ///
    /// Raises:
    ///     InvalidValueError: a coordinate non-finite or above 1e6 in
    ///         magnitude.
    fn to_pixels<'py>(
        &self,
        py: Python<'py>,
        s: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = f64_2d(s, "s", Dim::Any("N"), Dim::Is(2))?;
        let v = a.as_array();
        let out = PyArray2::<f64>::zeros(py, [v.nrows(), 2], false);
        {
            let mut w = out.readwrite();
            let mut o = w.as_array_mut();
            for i in 0..v.nrows() {
                bounded(&format!("s[{i}, 0]"), v[(i, 0)], MAX_NORMALIZED)?;
                bounded(&format!("s[{i}, 1]"), v[(i, 1)], MAX_NORMALIZED)?;
                let p = self.inner.to_pixel(&ImagePoint::new(v[(i, 0)], v[(i, 1)]));
                o[(i, 0)] = p.u;
                o[(i, 1)] = p.v;
            }
        }
        Ok(out)
    }

    /// Pixels (N, 2) to normalized coordinates (N, 2).
    ///
    /// Raises:
    ///     InvalidValueError: a coordinate non-finite or above 1e9 in
    ///         magnitude.
    fn to_normalized<'py>(
        &self,
        py: Python<'py>,
        uv: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = f64_2d(uv, "uv", Dim::Any("N"), Dim::Is(2))?;
        let v = a.as_array();
        let out = PyArray2::<f64>::zeros(py, [v.nrows(), 2], false);
        {
            let mut w = out.readwrite();
            let mut o = w.as_array_mut();
            for i in 0..v.nrows() {
                bounded(&format!("uv[{i}, 0]"), v[(i, 0)], MAX_PIXELS)?;
                bounded(&format!("uv[{i}, 1]"), v[(i, 1)], MAX_PIXELS)?;
                let s = self.inner.to_normalized(&Pixel::new(v[(i, 0)], v[(i, 1)]));
                o[(i, 0)] = s.x;
                o[(i, 1)] = s.y;
            }
        }
        Ok(out)
    }

    /// Pickling and copying: the constructor's arguments.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> (Bound<'py, PyAny>, CameraArgs) {
        let c = &slf.get().inner;
        (
            slf.get_type().into_any(),
            (c.px, c.py, c.u0, c.v0, c.width, c.height),
        )
    }

    fn __repr__(&self) -> String {
        let c = &self.inner;
        format!(
            "Camera(px={}, py={}, u0={}, v0={}, width={}, height={})",
            c.px, c.py, c.u0, c.v0, c.width, c.height
        )
    }
}

/// Projects target points: `s_i = (X_i/Z_i, Y_i/Z_i)` and `Z_i` of
/// `cP_i = cMo oP_i`.
///
/// Args:
///     c_m_o: the target pose in the camera, 4 x 4 or 6-vector.
///     o_points: (N, 3) points in the target frame, metres.
///
/// Returns:
///     (s, z): (N, 2) normalized coordinates and (N,) depths.
///
/// Raises:
///     InvalidValueError: a point at or behind the camera, or non-finite input.
#[pyfunction]
pub fn project<'py>(
    py: Python<'py>,
    c_m_o: &Bound<'py, PyAny>,
    o_points: &Bound<'py, PyAny>,
) -> PyResult<crate::arrays::Projected<'py>> {
    let m = pose(c_m_o, "c_m_o")?;
    let pts = points3(o_points, "o_points")?;
    let n = pts.len();
    let mut s = vec![ImagePoint::default(); n];
    let mut z = vec![0.0; n];
    vs_geom::project_points(&m, &pts, &mut s, &mut z).py_err()?;
    for (i, p) in s.iter().enumerate() {
        finite_result(&format!("project: point {i}"), &[p.x, p.y, z[i]])?;
    }
    let s_out = PyArray2::<f64>::zeros(py, [n, 2], false);
    {
        let mut w = s_out.readwrite();
        let mut o = w.as_array_mut();
        for (i, p) in s.iter().enumerate() {
            o[(i, 0)] = p.x;
            o[(i, 1)] = p.y;
        }
    }
    Ok((s_out, PyArray1::from_vec(py, z)))
}

/// The SE(3) exponential: the displacement `exp(dt v^)` (4 x 4) of a constant
/// twist `v = (vx, vy, vz, wx, wy, wz)` held for `dt` seconds, expressed in the
/// moving frame: `aMb(t + dt) = aMb(t) exp(dt v^)`.
///
/// Raises:
///     InvalidValueError: a non-finite twist or dt, or a displacement that
///         is not finite (a twist or dt so large that `dt v` overflows).
#[pyfunction]
#[pyo3(signature = (v, dt=1.0))]
pub fn twist_exp<'py>(
    py: Python<'py>,
    v: &Bound<'py, PyAny>,
    dt: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let t = twist(v, "v")?;
    if !dt.is_finite() {
        return Err(value_error(format!("dt = {dt}: must be finite")));
    }
    let d = t.exp(dt);
    let h = d.to_homogeneous();
    finite_result("twist_exp", h.as_slice())?;
    Ok(pose_out(py, &d))
}

/// The SE(3) logarithm: the twist `v` (6,) with `exp(v^) = aMb` (the inverse
/// of [`twist_exp`] at `dt = 1`).
#[pyfunction]
pub fn twist_log<'py>(
    py: Python<'py>,
    a_m_b: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let p = pose(a_m_b, "a_m_b")?;
    let v = Twist::log(&p);
    finite_result("twist_log", v.to_vector6().as_slice())?;
    Ok(twist_out(py, &v))
}

/// A pose (4 x 4 or 6-vector) as the 6-vector `(t, theta u)`.
#[pyfunction]
pub fn pose_vector<'py>(
    py: Python<'py>,
    a_m_b: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let p = pose(a_m_b, "a_m_b")?;
    Ok(PyArray1::from_slice(py, p.to_vector6().as_slice()))
}

/// A pose (4 x 4 or 6-vector) as its 4 x 4 homogeneous matrix (checked: a
/// rotation block that is not orthonormal is refused).
#[pyfunction]
pub fn pose_matrix<'py>(
    py: Python<'py>,
    a_m_b: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = pose(a_m_b, "a_m_b")?;
    Ok(pose_out(py, &p))
}
