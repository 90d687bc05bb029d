//! vs-mpc for Python: the visibility-constrained predictive controller
//! (Allibert, Courtial and Chaumette, T-RO 2010) on the pose model (8), for a
//! free-flying camera (the arm's joint constraints are the simulator's).

use crate::arrays::{Dim, f64_2d, points3, pose, twist};
use crate::errors::{IntoPy, value_error};
use crate::geom::PyCamera;
use crate::limits::{MAX_NORMALIZED, bounded, finite_result};
use crate::source::to_toml;
use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use vs_geom::{CameraIntrinsics, ImagePoint, ImageWindow, Twist};
use vs_mpc::{JointLimits, Mpc, MpcConfig, MpcData, MpcInput, MpcOutcome, MpcOutput};

/// What `Mpc.control` decided: the twist and whether the MPC solved.
#[pyclass(module = "vservo", frozen, name = "MpcOutput")]
#[derive(Clone, Debug)]
pub struct PyMpcOutput {
    inner: MpcOutput,
}

#[pymethods]
impl PyMpcOutput {
    /// The camera twist to apply (6,), never NaN.
    #[getter]
    fn twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.c_v.to_vector6().as_slice())
    }
    /// True when the MPC solved (else the fallback twist was applied).
    #[getter]
    fn solved(&self) -> bool {
        matches!(self.inner.outcome, MpcOutcome::Solved(_))
    }
    /// Why the fallback was applied (None when solved).
    #[getter]
    fn fallback_reason(&self) -> Option<String> {
        match &self.inner.outcome {
            MpcOutcome::Fallback(e) => Some(e.to_string()),
            MpcOutcome::Solved(_) => None,
        }
    }
    /// The cost at the solution (None for the fallback).
    #[getter]
    fn cost(&self) -> Option<f64> {
        match &self.inner.outcome {
            MpcOutcome::Solved(s) => Some(s.cost),
            MpcOutcome::Fallback(_) => None,
        }
    }
    /// SQP iterations made (0 for the fallback).
    #[getter]
    fn sqp_iterations(&self) -> usize {
        match &self.inner.outcome {
            MpcOutcome::Solved(s) => s.sqp_iterations,
            MpcOutcome::Fallback(_) => 0,
        }
    }
    /// Largest excursion of a planned feature beyond the margin-narrowed
    /// window, pixels (None for the fallback).
    #[getter]
    fn max_violation_px(&self) -> Option<f64> {
        match &self.inner.outcome {
            MpcOutcome::Solved(s) => Some(s.max_violation_px),
            MpcOutcome::Fallback(_) => None,
        }
    }
    fn __repr__(&self) -> String {
        let v = self.inner.c_v.to_vector6();
        format!(
            "MpcOutput(solved={}, twist=[{:.4}, {:.4}, {:.4}, {:.4}, {:.4}, {:.4}])",
            if self.solved() { "True" } else { "False" },
            v[0],
            v[1],
            v[2],
            v[3],
            v[4],
            v[5]
        )
    }
}

/// The visibility-constrained predictive controller of vs-mpc
/// (docs/vs-mpc.md): plans the camera twists over a horizon of `np` frames
/// with the pose model (8) so that every predicted feature stays in the
/// window (with a margin) and the velocities within their bounds.
///
/// Args:
///     o_points: (N, 3) target points, metres.
///     camera: the Camera (default `Camera()`).
///     window: `(u_min, v_min, u_max, v_max)` pixels the features must stay
///         in (default the whole image).
///     period: the frame period tau, s (a horizon step).
///     config: the MpcConfig keys as a dict (`np`, `nc`, `v_max`,
///         `margin_px`, ...; docs/vs-mpc.md); unknown keys are refused.
#[pyclass(module = "vservo", name = "Mpc")]
#[derive(Debug)]
pub struct PyMpc {
    mpc: Mpc,
    data: MpcData,
    /// The target points, for pickling.
    o_points: Vec<[f64; 3]>,
}

fn window_of(obj: Option<&Bound<'_, PyAny>>, cam: &CameraIntrinsics) -> PyResult<ImageWindow> {
    let Some(obj) = obj else {
        return Ok(cam.full_window());
    };
    let v: [f64; 4] = crate::arrays::f64_fixed(obj, "window")?;
    let w = ImageWindow {
        u_min: v[0],
        v_min: v[1],
        u_max: v[2],
        v_max: v[3],
    };
    w.validate().py_err()?;
    Ok(w)
}

#[pymethods]
impl PyMpc {
    #[new]
    #[pyo3(signature = (o_points, *, camera=None, window=None, period=0.04, config=None))]
    fn new(
        o_points: &Bound<'_, PyAny>,
        camera: Option<&PyCamera>,
        window: Option<&Bound<'_, PyAny>>,
        period: f64,
        config: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let pts = points3(o_points, "o_points")?;
        let pts_copy = pts.clone();
        let cam = camera.map(|c| c.inner).unwrap_or_default();
        let window = window_of(window, &cam)?;
        let config: MpcConfig = match config {
            Some(d) => {
                // a key set to None takes its default (the optional terms off)
                let given = PyDict::new(d.py());
                for (k, v) in d.iter() {
                    if !v.is_none() {
                        given.set_item(k, v)?;
                    }
                }
                to_toml(given.as_any(), "config")?
                    .try_into()
                    .map_err(|e: toml::de::Error| value_error(format!("config: {}", e.message())))?
            }
            None => MpcConfig::default(),
        };
        let mpc = Mpc::new(config, pts, cam, window, period, JointLimits::default()).py_err()?;
        let data = MpcData::new(&mpc).py_err()?;
        let o_points = pts_copy.iter().map(|p| [p.x, p.y, p.z]).collect();
        Ok(Self {
            mpc,
            data,
            o_points,
        })
    }

    /// One frame: the twist planned from the estimator's pose model.
    ///
    /// Args:
    ///     c_m_o_model: the pose model cMo_m (4 x 4 or 6-vector), the start of
    ///         the prediction (`Estimator.c_m_o_model`).
    ///     s_star: (N, 2) desired features, normalized.
    ///     s_current: (N, 2) the features the law would use (measured or
    ///         predicted): the prediction is offset to reproduce them.
    ///     fallback: the twist applied when the MPC fails (default zero;
    ///         typically `Ibvs.control(...).twist`), saturated to the bounds.
    ///
    /// Returns:
    ///     MpcOutput.
    #[pyo3(signature = (c_m_o_model, s_star, *, s_current=None, fallback=None))]
    fn control(
        &mut self,
        c_m_o_model: &Bound<'_, PyAny>,
        s_star: &Bound<'_, PyAny>,
        s_current: Option<&Bound<'_, PyAny>>,
        fallback: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyMpcOutput> {
        let n = self.mpc.n_features();
        let c_m_o = pose(c_m_o_model, "c_m_o_model")?;
        let s_star = features(s_star, "s_star", n)?;
        let current = s_current.map(|s| features(s, "s_current", n)).transpose()?;
        let fallback = match fallback {
            Some(f) => twist(f, "fallback")?,
            None => Twist::zero(),
        };
        let input = MpcInput {
            c_m_o,
            s_star: &s_star,
            s_current: current.as_deref(),
            joints: None,
        };
        let out = self.mpc.control(&mut self.data, &input, &fallback);
        finite_result("Mpc.control", out.c_v.to_vector6().as_slice())?;
        Ok(PyMpcOutput { inner: out })
    }

    /// The features the last solution plans, (np + 1, N, 2), step 0 the
    /// current frame (normalized).
    fn planned_features<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let (np, n) = (self.data.horizon_len(), self.mpc.n_features());
        let out = PyArray3::<f64>::zeros(py, [np + 1, n, 2], false);
        {
            // fresh array, no other reference: the write cannot conflict
            let mut w = out.readwrite();
            let mut a = w.as_array_mut();
            for k in 0..=np {
                for i in 0..n {
                    if let Some(p) = self.data.predicted_feature(k, i) {
                        a[[k, i, 0]] = p.x;
                        a[[k, i, 1]] = p.y;
                    }
                }
            }
        }
        out
    }

    /// Forgets the warm start (a new run).
    fn reset(&mut self) {
        self.data.reset();
    }

    /// The configuration, as a dict of the MpcConfig keys.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = crate::sim::to_json(self.mpc.config())?;
        crate::sim::json_to_py(py, &text)
    }
    /// Number of features N.
    #[getter]
    fn n_features(&self) -> usize {
        self.mpc.n_features()
    }
    /// The frame period, s.
    #[getter]
    fn period(&self) -> f64 {
        self.mpc.tau()
    }
    /// The window `(u_min, v_min, u_max, v_max)`, pixels.
    #[getter]
    fn window(&self) -> (f64, f64, f64, f64) {
        let w = self.mpc.window();
        (w.u_min, w.v_min, w.u_max, w.v_max)
    }
    fn __repr__(&self) -> String {
        let c = self.mpc.config();
        format!(
            "Mpc(n_features={}, np={}, nc={}, period={})",
            self.mpc.n_features(),
            c.np,
            c.nc,
            self.mpc.tau()
        )
    }
    /// Pickling: the constructor's arguments (the warm start is not kept).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.borrow();
        let pts = me.o_points.clone();
        let kw = PyDict::new(py);
        kw.set_item(
            "camera",
            PyCamera {
                inner: *me.mpc.camera(),
            },
        )?;
        kw.set_item("window", me.window())?;
        kw.set_item("period", me.mpc.tau())?;
        kw.set_item("config", me.config(py)?)?;
        let args = (pts,);
        let rebuild = py.import("vservo._pickle")?.getattr("construct")?;
        PyTuple::new(
            py,
            [
                rebuild,
                PyTuple::new(
                    py,
                    [
                        slf.get_type().into_any(),
                        args.into_pyobject(py)?.into_any(),
                        kw.into_any(),
                    ],
                )?
                .into_any(),
            ],
        )
    }
}

/// (N, 2) normalized features, bounded.
fn features(obj: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<ImagePoint>> {
    let a = f64_2d(obj, name, Dim::Is(n), Dim::Is(2))?;
    let v = a.as_array();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        bounded(&format!("{name}[{i}, 0]"), v[(i, 0)], MAX_NORMALIZED)?;
        bounded(&format!("{name}[{i}, 1]"), v[(i, 1)], MAX_NORMALIZED)?;
        out.push(ImagePoint::new(v[(i, 0)], v[(i, 1)]));
    }
    Ok(out)
}
