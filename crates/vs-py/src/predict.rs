//! vs-predict for Python: the estimator (model and data in one object), its
//! measurements and the report of a correction.

use crate::arrays::{Dim, bool_1d, f64_2d, points3, pose, pose_out, twist};
use crate::errors::{IntoPy, value_error};
use crate::geom::PyCamera;
use crate::limits::{Int, MAX_FEATURES, MAX_NORMALIZED, finite_result};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use vs_geom::{ImagePoint, Pixel, Pose};
use vs_predict::{
    Correction, CorrectionReport, Estimator, EstimatorData, FallbackReason, FilterConfig,
    Measurements, Motion, PoseCorrectionThresholds, Scheme,
};

/// The named schemes `Estimator` accepts (vs-predict's `Scheme::NAMED`): the
/// paper's four first, then the Euler integrator, the recovery and the robust
/// corrections. Each name is lossless: `Scheme::from_name(name)` gives back
/// that scheme exactly.
#[pyfunction]
pub fn scheme_names() -> Vec<&'static str> {
    // the named schemes of vs-predict, the paper's four first, each with its
    // lossless name (`Scheme::from_name(name) == Some(scheme)`)
    Scheme::NAMED.iter().map(|(name, _)| *name).collect()
}

/// Writes (N, 2) coordinates and an optional (N,) visibility mask into `meas`
/// (pixels converted with `camera` when it is given).
fn fill_measurements(
    meas: &mut Measurements,
    s: &Bound<'_, PyAny>,
    visible: Option<&Bound<'_, PyAny>>,
    camera: Option<&PyCamera>,
) -> PyResult<()> {
    let n = meas.len();
    let name = if camera.is_some() { "uv" } else { "s" };
    let a = f64_2d(s, name, Dim::Is(n), Dim::Is(2))?;
    let v = a.as_array();
    let mask = visible
        .map(|m| bool_1d(m, "visible", Dim::Is(n)))
        .transpose()?;
    let mask = mask.as_ref().map(|m| m.as_array());
    for i in 0..n {
        let shown = mask.as_ref().is_none_or(|m| m[i]);
        if !shown {
            meas.hide(i);
            continue;
        }
        let (a0, a1) = (v[(i, 0)], v[(i, 1)]);
        if !(a0.is_finite() && a1.is_finite()) {
            return Err(value_error(format!(
                "{name}[{i}] = ({a0}, {a1}): a visible feature must be finite"
            )));
        }
        let p = match camera {
            Some(c) => c.inner.to_normalized(&Pixel::new(a0, a1)),
            None => ImagePoint::new(a0, a1),
        };
        // checked after the conversion: a pixel far outside the image, or a
        // tiny focal length, gives a huge normalized coordinate
        if !(p.x.abs() <= MAX_NORMALIZED && p.y.abs() <= MAX_NORMALIZED) {
            return Err(value_error(format!(
                "{name}[{i}] = ({a0}, {a1}): the normalized coordinates ({}, {}) exceed {MAX_NORMALIZED:e} in magnitude",
                p.x, p.y
            )));
        }
        meas.set(i, p);
    }
    Ok(())
}

/// One frame's measurements of the N features, with their visibility.
///
/// Args:
///     n: number of features (all hidden at first), 1 to 1024.
#[pyclass(module = "vservo", name = "Measurements")]
#[derive(Clone, Debug)]
pub struct PyMeasurements {
    pub(crate) inner: Measurements,
}

#[pymethods]
impl PyMeasurements {
    #[new]
    fn new(n: Int) -> PyResult<Self> {
        let n = n.size("n", MAX_FEATURES)?;
        Ok(Self {
            inner: Measurements::new(n),
        })
    }

    /// Sets the features from normalized coordinates `s` (N, 2); `visible`
    /// (N,) bool hides the features where it is False (default: all visible).
    #[pyo3(signature = (s, visible=None))]
    fn set(&mut self, s: &Bound<'_, PyAny>, visible: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        fill_measurements(&mut self.inner, s, visible, None)
    }

    /// Sets the features from pixel coordinates `uv` (N, 2) converted with
    /// `camera`; `visible` as in `set`.
    #[pyo3(signature = (uv, camera, visible=None))]
    fn set_pixels(
        &mut self,
        uv: &Bound<'_, PyAny>,
        camera: &PyCamera,
        visible: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        fill_measurements(&mut self.inner, uv, visible, Some(camera))
    }

    /// Hides feature `i`.
    fn hide(&mut self, i: Int) -> PyResult<()> {
        let n = self.inner.len();
        let i: usize = i
            .get("i", 0, (n - 1) as u64)
            .map_err(|_| value_error(format!("i = {i}: feature index out of range (N = {n})")))?;
        self.inner.hide(i);
        Ok(())
    }

    /// Hides every feature.
    fn hide_all(&mut self) {
        self.inner.hide_all();
    }

    /// Number of visible features.
    #[getter]
    fn n_visible(&self) -> usize {
        self.inner.n_visible()
    }

    /// (N, 2) normalized coordinates (meaningful where visible).
    #[getter]
    fn s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.inner.len();
        let out = PyArray2::<f64>::zeros(py, [n, 2], false);
        {
            let mut w = out.readwrite();
            let mut o = w.as_array_mut();
            for i in 0..n {
                o[(i, 0)] = self.inner.x()[i];
                o[(i, 1)] = self.inner.y()[i];
            }
        }
        out
    }

    /// (N,) visibility flags.
    #[getter]
    fn visible<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, self.inner.visible())
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }
}

/// What one `Estimator.correct` did.
#[pyclass(module = "vservo", frozen, name = "CorrectionReport")]
#[derive(Clone, Copy, Debug)]
pub struct PyCorrectionReport {
    inner: CorrectionReport,
}

#[pymethods]
impl PyCorrectionReport {
    /// Features measured this frame (M).
    #[getter]
    fn measured(&self) -> usize {
        self.inner.measured
    }
    /// Whether (10)(11) corrected the pose model this frame.
    #[getter]
    fn pose_corrected(&self) -> bool {
        self.inner.pose_corrected
    }
    /// Why the pose was not corrected (a sentence), or None.
    #[getter]
    fn fallback(&self) -> Option<String> {
        self.inner.fallback.map(|f| f.to_string())
    }
    /// The kind of fallback: "too_few_points", "ill_conditioned",
    /// "step_behind_camera", "no_descent", or None.
    #[getter]
    fn fallback_kind(&self) -> Option<&'static str> {
        self.inner.fallback.map(|f| match f {
            FallbackReason::TooFewPoints { .. } => "too_few_points",
            FallbackReason::IllConditioned { .. } => "ill_conditioned",
            FallbackReason::StepBehindCamera { .. } => "step_behind_camera",
            FallbackReason::NoDescent { .. } => "no_descent",
        })
    }
    /// Gauss-Newton updates applied.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }
    /// RMS of `s - f_s(x_m)` over the measured coordinates after correction.
    #[getter]
    fn residual(&self) -> f64 {
        self.inner.residual
    }
    /// RMS of `s - s_m` over the measured coordinates before correction.
    #[getter]
    fn innovation(&self) -> f64 {
        self.inner.innovation
    }
    fn __repr__(&self) -> String {
        format!(
            "CorrectionReport(measured={}, pose_corrected={}, iterations={}, residual={:e}, innovation={:e})",
            self.inner.measured,
            self.inner.pose_corrected,
            self.inner.iterations,
            self.inner.residual,
            self.inner.innovation
        )
    }
}

/// The scheme of a name used in scenario files and summaries
/// (`"pose_pred_pose_corr"`, ...), with the Gauss-Newton iterations and
/// tolerance of a pose correction.
fn scheme_of(name: &str, iterations: Option<usize>, tolerance: Option<f64>) -> PyResult<Scheme> {
    let mut scheme: Scheme = name.parse().py_err()?;
    if iterations.is_some() || tolerance.is_some() {
        match scheme.correction {
            Correction::ImagePose {
                robust, recovery, ..
            } => {
                scheme.correction = Correction::ImagePose {
                    iterations: iterations.unwrap_or(1),
                    tolerance: tolerance.unwrap_or(0.0),
                    robust,
                    recovery,
                };
            }
            Correction::Image | Correction::Filter => {
                return Err(value_error(format!(
                    "scheme {name:?}: iterations and tolerance belong to a pose correction (*_pose_corr)"
                )));
            }
        }
    }
    Ok(scheme)
}

/// The feature estimator: prediction while features are missing, correction
/// when they are measured (the model and its data, sized once).
///
/// Args:
///     o_points: (N, 3) target points in the object frame, metres.
///     scheme: a name of vservo.SCHEMES: "pose_pred_filter_corr" (the
///         default, the pose filter), the paper's four
///         "image_pred_image_corr", "image_pred_pose_corr",
///         "pose_pred_image_corr", "pose_pred_pose_corr", the Euler, recovery
///         and robust variants.
///     c_m_o_model: the initial model x_m(t0) of the target pose in the
///         camera, 4 x 4 or 6-vector.
///     iterations, tolerance: Gauss-Newton updates per correction (10) and
///         their stop tolerance, for the *_pose_corr schemes.
///     min_points, min_pivot_ratio: when the measured subset may correct the
///         pose (default 3 points, pivot ratio 1e-8).
///     filter: for the default scheme "pose_pred_filter_corr" (the pose
///         filter: every measured point updates a pose with a covariance),
///         a dict of its parameters: pixel_sigma (normalized), velocity_sigma
///         (m/s), angular_sigma (rad/s), period (s), prior_translation (m),
///         prior_rotation (rad), gate, robust ("tukey", "huber", "none"),
///         known_below, lost_after.
#[pyclass(module = "vservo", name = "Estimator")]
#[derive(Clone, Debug)]
pub struct PyEstimator {
    pub(crate) est: Estimator,
    pub(crate) data: EstimatorData,
    scratch: Measurements,
    /// The initial model given to the constructor (pickling).
    initial: Pose,
}

#[pymethods]
impl PyEstimator {
    #[new]
    #[pyo3(signature = (o_points, scheme="pose_pred_filter_corr", c_m_o_model=None, *, iterations=None, tolerance=None, min_points=Int::new(3), min_pivot_ratio=vs_geom::FAST_PATH_MIN_PIVOT_RATIO, filter=None))]
    #[pyo3(
        text_signature = "(o_points, scheme='pose_pred_filter_corr', c_m_o_model=None, *, iterations=None, tolerance=None, min_points=3, min_pivot_ratio=1e-08, filter=None)"
    )]
    #[allow(clippy::too_many_arguments)] // the Python constructor's keywords
    fn new(
        o_points: &Bound<'_, PyAny>,
        scheme: &str,
        c_m_o_model: Option<&Bound<'_, PyAny>>,
        iterations: Option<Int>,
        tolerance: Option<f64>,
        min_points: Int,
        min_pivot_ratio: f64,
        filter: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let pts = points3(o_points, "o_points")?;
        // the library bounds the iterations (MAX_CORRECTION_ITERATIONS) and
        // the points (at most N); here only their conversion
        let iterations = iterations.map(|i| i.count("iterations")).transpose()?;
        let min_points = min_points.count("min_points")?;
        let scheme = scheme_of(scheme, iterations, tolerance)?;
        let est = Estimator::new(pts, scheme)
            .and_then(|e| {
                e.with_thresholds(PoseCorrectionThresholds {
                    min_points,
                    min_pivot_ratio,
                    ..PoseCorrectionThresholds::default()
                })
            })
            .py_err()?;
        let est = match filter {
            Some(d) => est.with_filter(filter_config(d)?).py_err()?,
            None => est,
        };
        let model = match c_m_o_model {
            Some(m) => pose(m, "c_m_o_model")?,
            None => {
                return Err(value_error(
                    "c_m_o_model: the initial model of the target pose is required (4 x 4 or 6-vector)",
                ));
            }
        };
        let data = EstimatorData::new(&est, &model).py_err()?;
        let n = est.n_features();
        Ok(Self {
            est,
            data,
            scratch: Measurements::new(n),
            initial: model,
        })
    }

    /// Pickling: the constructor's arguments (the target, the scheme by its
    /// lossless name, the initial model and the thresholds): the unpickled
    /// estimator starts at its initial model. `copy.copy` and
    /// `copy.deepcopy` copy the state too (the models, flags and last
    /// report), so that a run can be branched.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.borrow();
        let pts: Vec<[f64; 3]> = me.est.o_points().iter().map(|p| [p.x, p.y, p.z]).collect();
        let args = (pts, me.est.scheme().name(), pose_out(py, &me.initial));
        let kw = PyDict::new(py);
        let th = me.est.thresholds();
        kw.set_item("min_points", th.min_points)?;
        kw.set_item("min_pivot_ratio", th.min_pivot_ratio)?;
        if let Some(f) = me.est.filter() {
            kw.set_item("filter", filter_dict(py, f.config())?)?;
        }
        let construct = py.import("vservo._pickle")?.getattr("construct")?;
        let inner = PyTuple::new(
            py,
            [
                slf.get_type().into_any(),
                args.into_pyobject(py)?.into_any(),
                kw.into_any(),
            ],
        )?;
        PyTuple::new(py, [construct, inner.into_any()])
    }

    /// A copy with the same state.
    fn __copy__(&self) -> Self {
        self.clone_state()
    }

    /// A copy with the same state (nothing in it refers to Python objects).
    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone_state()
    }

    /// Starts again from the model `c_m_o_model` (4 x 4 or 6-vector).
    fn reset(&mut self, c_m_o_model: &Bound<'_, PyAny>) -> PyResult<()> {
        let m = pose(c_m_o_model, "c_m_o_model")?;
        self.data.reset(&self.est, &m).py_err()
    }

    /// Corrects the models with this frame's measurements: (9), or (10)(11)
    /// for the *_pose_corr schemes.
    ///
    /// Args:
    ///     measurements: a `Measurements`, or an (N, 2) float64 array of
    ///         normalized coordinates (pixels when `camera` is given).
    ///     visible: (N,) bool mask for an array (default all visible).
    ///     camera: the intrinsics converting pixel measurements.
    ///
    /// Returns:
    ///     CorrectionReport.
    #[pyo3(signature = (measurements, visible=None, camera=None))]
    fn correct(
        &mut self,
        measurements: &Bound<'_, PyAny>,
        visible: Option<&Bound<'_, PyAny>>,
        camera: Option<PyRef<'_, PyCamera>>,
    ) -> PyResult<PyCorrectionReport> {
        let report = if let Ok(m) = measurements.cast::<PyMeasurements>() {
            if visible.is_some() || camera.is_some() {
                return Err(value_error(
                    "visible and camera apply to an array of measurements, not to a Measurements",
                ));
            }
            let m = m.borrow();
            self.est.correct(&mut self.data, &m.inner).py_err()?
        } else {
            fill_measurements(&mut self.scratch, measurements, visible, camera.as_deref())?;
            self.est.correct(&mut self.data, &self.scratch).py_err()?
        };
        // the measurements are bounded (MAX_NORMALIZED), so this does not
        // fire on them; it keeps a non-finite number from ever reaching
        // Python silently
        finite_result("correct", &[report.residual, report.innovation])?;
        Ok(PyCorrectionReport { inner: report })
    }

    /// The features the control law uses: the measurement where measured this
    /// frame, the prediction elsewhere.
    ///
    /// Returns:
    ///     (s, z, measured): (N, 2) normalized coordinates, (N,) depths Z_m,
    ///     (N,) bool flags.
    fn estimate<'py>(&self, py: Python<'py>) -> crate::arrays::Features<'py> {
        let f = self.data.estimate();
        let n = f.len();
        let s = PyArray2::<f64>::zeros(py, [n, 2], false);
        {
            let mut w = s.readwrite();
            let mut o = w.as_array_mut();
            for i in 0..n {
                o[(i, 0)] = f.x()[i];
                o[(i, 1)] = f.y()[i];
            }
        }
        (
            s,
            PyArray1::from_slice(py, f.z()),
            PyArray1::from_slice(py, f.measured()),
        )
    }

    /// Predicts the features at the next frame from the camera motion over
    /// the frame: the twist `c_v` (camera frame, (6,)) held for `tau` seconds,
    /// or the displacement `c0Mc1` (4 x 4, e.g. from the encoders:
    /// `bMc(q0)^-1 bMc(q1)`); (4)(5) or (8) by scheme.
    #[pyo3(signature = (c_v=None, tau=None, *, displacement=None))]
    fn predict(
        &mut self,
        c_v: Option<&Bound<'_, PyAny>>,
        tau: Option<f64>,
        displacement: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let motion = match (c_v, tau, displacement) {
            (Some(v), Some(tau), None) => Motion::Twist {
                c_v: twist(v, "c_v")?,
                tau,
            },
            (None, None, Some(d)) => Motion::Displacement {
                c0_m_c1: pose(d, "displacement")?,
            },
            _ => {
                return Err(value_error(
                    "predict: give either c_v and tau, or displacement (and nothing else)",
                ));
            }
        };
        self.est.predict(&mut self.data, &motion).py_err()
    }

    /// The pose model cMo_m (4 x 4) for schemes that keep one, else None.
    #[getter]
    fn c_m_o_model<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.data.c_m_o_model().map(|p| pose_out(py, &p))
    }

    /// Number of features flagged measured.
    #[getter]
    fn n_measured(&self) -> usize {
        self.data.estimate().n_measured()
    }

    /// Number of features N.
    #[getter]
    fn n_features(&self) -> usize {
        self.est.n_features()
    }

    /// The scheme's name.
    #[getter]
    fn scheme(&self) -> String {
        self.est.scheme().name()
    }

    /// The report of the last correction, or None.
    #[getter]
    fn last_correction(&self) -> Option<PyCorrectionReport> {
        self.data
            .last_correction()
            .map(|r| PyCorrectionReport { inner: *r })
    }

    /// With the filter scheme: the covariance (6, 6) of the pose error
    /// (rho, phi), object frame (cMo_true = cMo_est exp(xi^)); else None.
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        let Some(f) = self.data.filter() else {
            return Ok(None);
        };
        let p = f.covariance();
        let rows: Vec<Vec<f64>> = (0..6)
            .map(|i| (0..6).map(|j| p[(i, j)]).collect())
            .collect();
        Ok(Some(PyArray2::from_vec2(py, &rows)?))
    }

    /// With the filter scheme: how many of the 6 directions of the pose the
    /// measurements have fixed (the whitened covariance's eigenvalues below
    /// known_below of the prior's); else None.
    #[getter]
    fn known_directions(&self) -> Option<usize> {
        match (self.est.filter(), self.data.filter()) {
            (Some(f), Some(d)) => Some(d.known_directions(f)),
            _ => None,
        }
    }

    /// With the filter scheme: the normalized estimation error squared of a
    /// true pose c_m_o_true (4 x 4 or 6-vector), xi^T P^-1 xi (chi-square
    /// with 6 dof for a consistent filter).
    fn nees(&self, c_m_o_true: &Bound<'_, PyAny>) -> PyResult<f64> {
        let truth = pose(c_m_o_true, "c_m_o_true")?;
        let d = self
            .data
            .filter()
            .ok_or_else(|| value_error("nees: the scheme has no filter (pose_pred_filter_corr)"))?;
        d.nees(&truth)
            .ok_or_else(|| value_error("nees: the covariance cannot be factored"))
    }

    /// With the filter scheme: what the last update did, a dict of
    /// measured, accepted, gated, outliers, behind, iterations, nis and
    /// start ("prediction", "candidate", "reinitialised"); else None.
    #[getter]
    fn filter_report<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(d) = self.data.filter() else {
            return Ok(None);
        };
        let r = d.report();
        let out = PyDict::new(py);
        out.set_item("measured", r.measured)?;
        out.set_item("accepted", r.accepted)?;
        out.set_item("gated", r.gated)?;
        out.set_item("outliers", r.outliers)?;
        out.set_item("behind", r.behind)?;
        out.set_item("iterations", r.iterations)?;
        out.set_item("nis", r.nis)?;
        out.set_item(
            "start",
            match r.start {
                vs_predict::UpdateStart::Prediction => "prediction",
                vs_predict::UpdateStart::Candidate => "candidate",
                vs_predict::UpdateStart::Reinitialised => "reinitialised",
            },
        )?;
        Ok(Some(out))
    }

    fn __repr__(&self) -> String {
        format!(
            "Estimator(n_features={}, scheme={:?})",
            self.est.n_features(),
            self.est.scheme().name()
        )
    }
}

impl PyEstimator {
    fn clone_state(&self) -> Self {
        Self {
            est: self.est.clone(),
            data: self.data.clone(),
            scratch: self.scratch.clone(),
            initial: self.initial,
        }
    }
}

/// The keys of the filter's parameters in Python (vs-predict's
/// `FilterConfig` fields, with the pixel noise in normalized units).
const FILTER_KEYS: [&str; 10] = [
    "pixel_sigma",
    "velocity_sigma",
    "angular_sigma",
    "period",
    "prior_translation",
    "prior_rotation",
    "gate",
    "robust",
    "known_below",
    "lost_after",
];

/// `FilterConfig` from a dict of [`FILTER_KEYS`] (the others at their
/// defaults); an unknown key or a bad value is a `ValueError` naming it
/// (the values are checked by `FilterConfig::validate` when the estimator
/// takes them).
fn filter_config(d: &Bound<'_, PyDict>) -> PyResult<FilterConfig> {
    let mut c = FilterConfig::default();
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| value_error("filter: keys must be strings"))?;
        let num = || -> PyResult<f64> {
            v.extract::<f64>()
                .map_err(|_| value_error(format!("filter[{key:?}]: a number is expected")))
        };
        match key.as_str() {
            "pixel_sigma" => c.pixel_sigma = num()?,
            "velocity_sigma" => c.velocity_sigma_v = num()?,
            "angular_sigma" => c.velocity_sigma_w = num()?,
            "period" => c.period = num()?,
            "prior_translation" => c.prior_sigma_t = num()?,
            "prior_rotation" => c.prior_sigma_r = num()?,
            "gate" => c.gate = num()?,
            "known_below" => c.known_below = num()?,
            "lost_after" => {
                c.lost_after = v.extract::<Int>()?.count("filter['lost_after']")?;
            }
            "robust" => {
                c.robust = match v.extract::<Option<String>>()?.as_deref() {
                    None | Some("none") => None,
                    Some("tukey") => Some(vs_geom::MEstimator::Tukey),
                    Some("huber") => Some(vs_geom::MEstimator::Huber),
                    Some(other) => {
                        return Err(value_error(format!(
                            "filter['robust'] = {other:?}: \"tukey\", \"huber\" or \"none\""
                        )));
                    }
                };
            }
            _ => {
                return Err(value_error(format!(
                    "filter: unknown key {key:?} (known: {})",
                    FILTER_KEYS.join(", ")
                )));
            }
        }
    }
    Ok(c)
}

/// The dict of [`filter_config`] for `c` (pickling).
fn filter_dict<'py>(py: Python<'py>, c: &FilterConfig) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("pixel_sigma", c.pixel_sigma)?;
    d.set_item("velocity_sigma", c.velocity_sigma_v)?;
    d.set_item("angular_sigma", c.velocity_sigma_w)?;
    d.set_item("period", c.period)?;
    d.set_item("prior_translation", c.prior_sigma_t)?;
    d.set_item("prior_rotation", c.prior_sigma_r)?;
    d.set_item("gate", c.gate)?;
    d.set_item(
        "robust",
        match c.robust {
            None => "none",
            Some(vs_geom::MEstimator::Tukey) => "tukey",
            Some(vs_geom::MEstimator::Huber) => "huber",
        },
    )?;
    d.set_item("known_below", c.known_below)?;
    d.set_item("lost_after", c.lost_after)?;
    Ok(d)
}
