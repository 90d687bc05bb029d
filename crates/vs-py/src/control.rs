//! vs-control for Python: tasks, the stop rule and the IBVS law (14)/(15).

use crate::arrays::{Dim, bool_1d, copy_1d, f64_1d, f64_2d, feature_count, points3, pose};
use crate::errors::{IntoPy, value_error};
use crate::geom::PyCamera;
use crate::limits::{Int, MAX_DISTANCE, MAX_NORMALIZED, bounded, finite_result};
use crate::predict::PyEstimator;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use vs_control::{
    ControlOutput, Gain, Ibvs, IbvsConfig, IbvsData, InteractionChoice, Inverse, MissingPolicy,
    Mount, Status, StopOutcome, StopRule, Task,
};
use vs_geom::{FeatureState, FeaturesRef, ImagePoint, ImageWindow, VelocityTwistMatrix};

/// `Task(s_star, z_star)`'s arguments, for pickling.
type TaskArgs<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// A servo task: the desired features `s*` (N, 2, normalized) and depths
/// `Z*` (N,), metres.
#[pyclass(module = "vservo", frozen, name = "Task")]
#[derive(Clone, Debug)]
pub struct PyTask {
    inner: Task,
}

#[pymethods]
impl PyTask {
    #[new]
    fn new(s_star: &Bound<'_, PyAny>, z_star: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = f64_2d(s_star, "s_star", Dim::Any("N"), Dim::Is(2))?;
        let n = s.as_array().nrows();
        feature_count("s_star", n)?;
        let z = f64_1d(z_star, "z_star", Dim::Is(n))?;
        let v = s.as_array();
        let mut z_star = vec![0.0; n];
        copy_1d(&z, &mut z_star);
        // the bounds of the law's own inputs (docs/python.md): a task of NaN
        // was taken and refused only by `Ibvs`, one of 1e300 features by an
        // error about a "matrix to invert", and Z* = 1e300 m was accepted
        for i in 0..n {
            bounded(&format!("s_star[{i}, 0]"), v[(i, 0)], MAX_NORMALIZED)?;
            bounded(&format!("s_star[{i}, 1]"), v[(i, 1)], MAX_NORMALIZED)?;
            bounded(&format!("z_star[{i}]"), z_star[i], MAX_DISTANCE)?;
        }
        Ok(Self {
            inner: Task {
                s_star: (0..n)
                    .map(|i| ImagePoint::new(v[(i, 0)], v[(i, 1)]))
                    .collect(),
                z_star,
            },
        })
    }

    /// The task of reaching the desired target pose `c_m_o_star` (4 x 4 or
    /// 6-vector) for the target `o_points` (N, 3): `s*`, `Z*` by projection.
    #[staticmethod]
    fn from_pose(c_m_o_star: &Bound<'_, PyAny>, o_points: &Bound<'_, PyAny>) -> PyResult<Self> {
        let m = pose(c_m_o_star, "c_m_o_star")?;
        let pts = points3(o_points, "o_points")?;
        Ok(Self {
            inner: Task::from_pose(&m, &pts).py_err()?,
        })
    }

    /// (N, 2) desired features.
    #[getter]
    fn s_star<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let rows: Vec<Vec<f64>> = self.inner.s_star.iter().map(|p| vec![p.x, p.y]).collect();
        match PyArray2::from_vec2(py, &rows) {
            Ok(a) => a,
            Err(_) => PyArray2::zeros(py, [0, 2], false),
        }
    }

    /// (N,) desired depths.
    #[getter]
    fn z_star<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.z_star)
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    /// Pickling and copying: the constructor's arguments.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> (Bound<'py, PyAny>, TaskArgs<'py>) {
        let me = slf.get();
        (
            slf.get_type().into_any(),
            (me.s_star(slf.py()), me.z_star(slf.py())),
        )
    }

    fn __repr__(&self) -> String {
        let z = &self.inner.z_star;
        let (lo, hi) = z
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        format!(
            "Task(n_features={}, z_star in [{}, {}] m)",
            self.inner.len(),
            py_float(lo),
            py_float(hi)
        )
    }
}

/// When a task is done and when the run stops: `||e|| < eps` for `frames`
/// frames in a row ends a task (with `require_measured`, only frames whose
/// features are all measured count); `max_iterations` frames or `||e||` above
/// `diverge_above` end the run.
#[pyclass(module = "vservo", frozen, name = "StopRule")]
#[derive(Clone, Copy, Debug)]
pub struct PyStopRule {
    inner: StopRule,
}

#[pymethods]
impl PyStopRule {
    #[new]
    #[pyo3(signature = (eps=1e-5, frames=Int::new(5), max_iterations=Int::new(10_000), diverge_above=10.0, require_measured=false))]
    #[pyo3(
        text_signature = "(eps=1e-05, frames=5, max_iterations=10000, diverge_above=10.0, require_measured=False)"
    )]
    fn new(
        eps: f64,
        frames: Int,
        max_iterations: Int,
        diverge_above: f64,
        require_measured: bool,
    ) -> PyResult<Self> {
        let inner = StopRule {
            eps,
            frames: frames.count("frames")?,
            max_iterations: max_iterations.count("max_iterations")?,
            diverge_above,
            require_measured,
        };
        inner.validate().py_err()?;
        Ok(Self { inner })
    }
    /// Convergence threshold on `||s - s*||`.
    #[getter]
    fn eps(&self) -> f64 {
        self.inner.eps
    }
    /// Consecutive frames below `eps`.
    #[getter]
    fn frames(&self) -> usize {
        self.inner.frames
    }
    /// Frame limit of the whole run.
    #[getter]
    fn max_iterations(&self) -> usize {
        self.inner.max_iterations
    }
    /// Divergence threshold.
    #[getter]
    fn diverge_above(&self) -> f64 {
        self.inner.diverge_above
    }
    /// Whether only frames with every feature measured count towards
    /// convergence.
    #[getter]
    fn require_measured(&self) -> bool {
        self.inner.require_measured
    }

    /// Pickling and copying: the constructor's arguments.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> (Bound<'py, PyAny>, (f64, usize, usize, f64, bool)) {
        let r = &slf.get().inner;
        (
            slf.get_type().into_any(),
            (
                r.eps,
                r.frames,
                r.max_iterations,
                r.diverge_above,
                r.require_measured,
            ),
        )
    }

    fn __repr__(&self) -> String {
        let r = &self.inner;
        format!(
            "StopRule(eps={}, frames={}, max_iterations={}, diverge_above={}, require_measured={})",
            py_float(r.eps),
            r.frames,
            r.max_iterations,
            py_float(r.diverge_above),
            if r.require_measured { "True" } else { "False" }
        )
    }
}

/// A float as Python writes it: `inf`, `nan`, and `1e-05` rather than Rust's
/// `0.00001`.
fn py_float(v: f64) -> String {
    if v.is_nan() {
        "nan".to_string()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.to_string()
    } else if v.abs() > 0.0 && (v.abs() < 1e-4 || v.abs() >= 1e16) {
        format!("{v:e}")
    } else {
        format!("{v:?}")
    }
}

fn outcome_name(o: StopOutcome) -> &'static str {
    match o {
        StopOutcome::Converged => "converged",
        StopOutcome::IterationLimit => "iteration_limit",
        StopOutcome::Diverged => "diverged",
        StopOutcome::TooFewFeatures => "too_few_features",
    }
}

/// The result of one frame of the law.
#[pyclass(module = "vservo", frozen, name = "ControlOutput")]
#[derive(Clone, Debug)]
pub struct PyControlOutput {
    inner: ControlOutput,
    /// `s - s*` of the task served, (2N,), zero where a feature was unused.
    error: Vec<f64>,
}

/// The error vector `e = s - s*` (2N,: `x0, y0, x1, ...`) of the task the
/// law served, with the entries of the features it did not use (weight 0)
/// zero: `||e||` is the output's `error_norm`.
fn error_vector(ibvs: &Ibvs, weights: &[f64], f: &FeaturesRef<'_>, task: usize) -> Vec<f64> {
    let mut e = vec![0.0; 2 * f.len()];
    if let Some(t) = ibvs.task(task) {
        for (i, ss) in t.s_star.iter().enumerate().take(f.len()) {
            if weights.get(i).is_some_and(|w| *w > 0.0) {
                e[2 * i] = f.x()[i] - ss.x;
                e[2 * i + 1] = f.y()[i] - ss.y;
            }
        }
    }
    e
}

#[pymethods]
impl PyControlOutput {
    /// The twist to apply (6,): the camera twist `c_v` (eye-in-hand, (14)) or
    /// the effector twist `e_v` (eye-to-hand, (15)); zero once finished.
    #[getter]
    fn twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.twist.to_vector6().as_slice())
    }
    /// `||s - s*||` over the features the law used.
    #[getter]
    fn error_norm(&self) -> f64 {
        self.inner.error_norm
    }
    /// The error vector `e = s - s*` (2N,: `x0, y0, x1, y1, ...`) of the
    /// task served this frame, zero for the features the law did not use;
    /// `||error|| == error_norm` (ViSP's `vpServo::getError`).
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.error)
    }
    /// "running", "task_switched" or "finished".
    #[getter]
    fn status(&self) -> &'static str {
        match self.inner.status {
            Status::Running => "running",
            Status::TaskSwitched { .. } => "task_switched",
            Status::Finished(_) => "finished",
        }
    }
    /// True once the run stopped.
    #[getter]
    fn finished(&self) -> bool {
        self.inner.status.is_finished()
    }
    /// "converged", "iteration_limit", "diverged", "too_few_features", or
    /// None while running.
    #[getter]
    fn outcome(&self) -> Option<&'static str> {
        match self.inner.status {
            Status::Finished(o) => Some(outcome_name(o)),
            _ => None,
        }
    }
    /// The task served.
    #[getter]
    fn task_index(&self) -> usize {
        self.inner.task_index
    }
    /// The saturation factor applied, in (0, 1].
    #[getter]
    fn saturation(&self) -> f64 {
        self.inner.saturation
    }
    /// Features with a non-zero weight.
    #[getter]
    fn used_features(&self) -> usize {
        self.inner.used_features
    }
    fn __repr__(&self) -> String {
        format!(
            "ControlOutput(status={:?}, outcome={:?}, error_norm={:e}, task_index={})",
            self.status(),
            self.outcome(),
            self.inner.error_norm,
            self.inner.task_index
        )
    }
}

fn parse_gain(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Gain> {
    let Some(obj) = obj else {
        return Ok(Gain::default());
    };
    if let Ok(l) = obj.extract::<f64>() {
        return Ok(Gain::Constant(l));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let get = |k: &str| -> PyResult<f64> {
            match d.get_item(k)? {
                Some(v) => v.extract::<f64>(),
                None => Err(value_error(format!(
                    "gain: the adaptive gain needs at_zero, at_infinity and slope_at_zero (missing {k})"
                ))),
            }
        };
        for key in d.keys() {
            let k: String = key.extract()?;
            if !["at_zero", "at_infinity", "slope_at_zero"].contains(&k.as_str()) {
                return Err(value_error(format!("gain: unknown key {k:?}")));
            }
        }
        return Ok(Gain::Adaptive {
            at_zero: get("at_zero")?,
            at_infinity: get("at_infinity")?,
            slope_at_zero: get("slope_at_zero")?,
        });
    }
    Err(value_error(
        "gain: a number (constant, 1/s) or a dict {at_zero, at_infinity, slope_at_zero}",
    ))
}

fn parse_choice<T: Copy>(what: &str, name: &str, table: &[(&str, T)]) -> PyResult<T> {
    let lower = name.to_ascii_lowercase();
    table
        .iter()
        .find(|(n, _)| *n == lower)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names: Vec<&str> = table.iter().map(|(n, _)| *n).collect();
            value_error(format!(
                "{what} = {name:?}: expected one of {}",
                names.join(", ")
            ))
        })
}

/// The image-based visual servoing law with missing features:
/// `c_v = -lambda Lhat^+ (s - s*)` (14) eye-in-hand, or
/// `e_v = lambda eVc Lhat^+ (s - s*)` (15) eye-to-hand.
///
/// Args:
///     tasks: a Task or a list of Tasks served in sequence.
///     gain: lambda (1/s), or an adaptive gain
///         {"at_zero", "at_infinity", "slope_at_zero"}. Default 0.5.
///     interaction: "desired" (the paper's), "current" or "mean".
///     missing: "predict" (the paper's), "drop" or "weight".
///     rcond: pseudo-inverse threshold (default 1e-6), or
///     mu: damped least squares instead of the pseudo-inverse.
///     v_max, w_max: per-axis saturation, m/s and rad/s (0 disables).
///     continuity_mu: continuity at task starts (1/s), or None.
///     min_points: fewer usable features end the run ("too_few_features").
///     camera, weight_window, weight_border: the image and window
///         (u_min, v_min, u_max, v_max pixels) of the "weight" policy.
///     stop: the StopRule.
#[pyclass(module = "vservo", name = "Ibvs")]
#[derive(Debug)]
pub struct PyIbvs {
    ibvs: Ibvs,
    data: IbvsData,
    buffer: FeatureState,
}

#[pymethods]
impl PyIbvs {
    #[new]
    #[pyo3(signature = (tasks, *, gain=None, interaction="desired", missing="predict", rcond=None, mu=None, v_max=1.0, w_max=core::f64::consts::FRAC_PI_2, continuity_mu=None, min_points=Int::new(3), camera=None, weight_window=None, weight_border=20.0, stop=None))]
    #[pyo3(
        text_signature = "(tasks, *, gain=None, interaction='desired', missing='predict', rcond=None, mu=None, v_max=1.0, w_max=1.5707963267948966, continuity_mu=None, min_points=3, camera=None, weight_window=None, weight_border=20.0, stop=None)"
    )]
    // The Python constructor's keyword arguments: pyo3 maps each keyword to one
    // parameter, so the signature is the Python API (a struct would hide the
    // keywords from Python's help and from its error messages).
    #[allow(clippy::too_many_arguments)]
    fn new(
        tasks: &Bound<'_, PyAny>,
        gain: Option<&Bound<'_, PyAny>>,
        interaction: &str,
        missing: &str,
        rcond: Option<f64>,
        mu: Option<f64>,
        v_max: f64,
        w_max: f64,
        continuity_mu: Option<f64>,
        min_points: Int,
        camera: Option<PyRef<'_, PyCamera>>,
        weight_window: Option<&Bound<'_, PyAny>>,
        weight_border: f64,
        stop: Option<PyRef<'_, PyStopRule>>,
    ) -> PyResult<Self> {
        let tasks: Vec<Task> = if let Ok(t) = tasks.cast::<PyTask>() {
            vec![t.get().inner.clone()]
        } else if let Ok(list) = tasks.extract::<Vec<PyRef<'_, PyTask>>>() {
            list.iter().map(|t| t.inner.clone()).collect()
        } else {
            return Err(value_error("tasks: a Task or a list of Task"));
        };
        let inverse = match (rcond, mu) {
            (Some(_), Some(_)) => {
                return Err(value_error(
                    "rcond and mu: give one (pseudo-inverse or damped least squares)",
                ));
            }
            (None, Some(mu)) => Inverse::Dls { mu },
            (Some(rcond), None) => Inverse::Pinv { rcond },
            (None, None) => Inverse::default(),
        };
        let weight_window = match weight_window {
            Some(w) => {
                let [a, b, c, d] = crate::arrays::f64_fixed::<4>(w, "weight_window")?;
                Some(ImageWindow::new(a, b, c, d).py_err()?)
            }
            None => None,
        };
        let config = IbvsConfig {
            gain: parse_gain(gain)?,
            interaction: parse_choice(
                "interaction",
                interaction,
                &[
                    ("desired", InteractionChoice::Desired),
                    ("current", InteractionChoice::Current),
                    ("mean", InteractionChoice::Mean),
                ],
            )?,
            inverse,
            missing: parse_choice(
                "missing",
                missing,
                &[
                    ("predict", MissingPolicy::Predict),
                    ("drop", MissingPolicy::Drop),
                    ("weight", MissingPolicy::Weight),
                ],
            )?,
            v_max,
            w_max,
            continuity_mu,
            weight_window,
            camera: camera.map(|c| c.inner).unwrap_or_default(),
            weight_border,
            min_points: min_points.count("min_points")?,
        };
        let stop = stop.map(|s| s.inner).unwrap_or_default();
        let ibvs = Ibvs::new(config, tasks, stop).py_err()?;
        let data = IbvsData::new(&ibvs);
        let buffer = FeatureState::new(ibvs.n_features());
        Ok(Self { ibvs, data, buffer })
    }

    /// One frame of the law at time `t` (seconds, non-decreasing).
    ///
    /// Args:
    ///     features: an Estimator (its current estimate, read without a
    ///         copy) or a tuple (s (N, 2), z (N,), measured (N,) bool).
    ///     t: the frame's time, s.
    ///     e_m_c: for eye-to-hand, the static camera seen from the effector
    ///         (4 x 4): the law is (15) and the twist is the effector's.
    ///
    /// Returns:
    ///     ControlOutput.
    #[pyo3(signature = (features, t, *, e_m_c=None))]
    fn control(
        &mut self,
        features: &Bound<'_, PyAny>,
        t: f64,
        e_m_c: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyControlOutput> {
        let e_v_c = match e_m_c {
            Some(m) => Some(VelocityTwistMatrix::from_pose(&pose(m, "e_m_c")?)),
            None => None,
        };
        let mount = match &e_v_c {
            Some(e_v_c) => Mount::EyeToHand { e_v_c },
            None => Mount::EyeInHand,
        };
        let out = if let Ok(est) = features.cast::<PyEstimator>() {
            let est = est.borrow();
            let out = self
                .ibvs
                .control(&mut self.data, est.data.estimate(), t, mount);
            out.map(|o| {
                let e = error_vector(
                    &self.ibvs,
                    self.data.weights(),
                    &est.data.estimate(),
                    o.task_index,
                );
                (o, e)
            })
        } else if let Ok(tuple) = features.cast::<PyTuple>() {
            if tuple.len() != 3 {
                return Err(value_error(
                    "features: an Estimator or a tuple (s, z, measured)",
                ));
            }
            let n = self.ibvs.n_features();
            let s = f64_2d(&tuple.get_item(0)?, "s", Dim::Is(n), Dim::Is(2))?;
            let z = f64_1d(&tuple.get_item(1)?, "z", Dim::Is(n))?;
            let m = bool_1d(&tuple.get_item(2)?, "measured", Dim::Is(n))?;
            let (x, y, zb, mb) = self.buffer.view_mut().into_parts();
            let sv = s.as_array();
            copy_1d(&z, zb);
            copy_1d(&m, mb);
            for i in 0..n {
                x[i] = sv[(i, 0)];
                y[i] = sv[(i, 1)];
                // NaN and inf are the law's to refuse (with its own
                // message); finite values are bounded so that the error
                // and the interaction matrix cannot overflow
                for (what, v, max) in [
                    ("s", x[i], MAX_NORMALIZED),
                    ("s", y[i], MAX_NORMALIZED),
                    ("z", zb[i], MAX_DISTANCE),
                ] {
                    if v.is_finite() {
                        bounded(&format!("{what}[{i}]"), v, max)?;
                    }
                }
            }
            let out = self
                .ibvs
                .control(&mut self.data, self.buffer.view(), t, mount);
            out.map(|o| {
                let e = error_vector(
                    &self.ibvs,
                    self.data.weights(),
                    &self.buffer.view(),
                    o.task_index,
                );
                (o, e)
            })
        } else {
            return Err(value_error(
                "features: an Estimator or a tuple (s, z, measured)",
            ));
        };
        let (out, error) = out.py_err()?;
        finite_result("control: error", &error)?;
        let mut values = [0.0; 8];
        values[..6].copy_from_slice(out.twist.to_vector6().as_slice());
        values[6] = out.error_norm;
        values[7] = out.saturation;
        finite_result("control", &values)?;
        Ok(PyControlOutput { inner: out, error })
    }

    /// Pickling and copying (`copy.copy`, `copy.deepcopy`): the law's
    /// configuration, tasks and stop rule; the copy starts at the first
    /// task's first frame (the per-run state is not copied).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let me = slf.borrow();
        let tasks: Vec<&Task> = (0..me.ibvs.n_tasks())
            .filter_map(|i| me.ibvs.task(i))
            .collect();
        let state = serde_json::json!({
            "config": me.ibvs.config(),
            "tasks": tasks,
            "stop": me.ibvs.stop_rule(),
        });
        let rebuild = slf.get_type().getattr("_from_json")?;
        Ok((rebuild, (state.to_string(),)))
    }

    /// The law of a `__reduce__` state (JSON of the configuration, the tasks
    /// and the stop rule), validated as the constructor validates.
    #[staticmethod]
    fn _from_json(state: &str) -> PyResult<Self> {
        #[derive(serde::Deserialize)]
        struct State {
            config: IbvsConfig,
            tasks: Vec<Task>,
            stop: StopRule,
        }
        let st: State =
            serde_json::from_str(state).map_err(|e| value_error(format!("Ibvs state: {e}")))?;
        let ibvs = Ibvs::new(st.config, st.tasks, st.stop).py_err()?;
        let data = IbvsData::new(&ibvs);
        let buffer = FeatureState::new(ibvs.n_features());
        Ok(Self { ibvs, data, buffer })
    }

    /// Starts the task sequence again (first task, iteration 0).
    fn reset(&mut self) {
        self.data.reset();
    }

    /// Number of features N.
    #[getter]
    fn n_features(&self) -> usize {
        self.ibvs.n_features()
    }

    /// Number of tasks.
    #[getter]
    fn n_tasks(&self) -> usize {
        self.ibvs.n_tasks()
    }

    /// Frames run so far.
    #[getter]
    fn iteration(&self) -> usize {
        self.data.iteration()
    }

    /// The per-feature weights of the last frame (N,).
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.data.weights())
    }

    fn __repr__(&self) -> String {
        let c = self.ibvs.config();
        // the enums' names are the Python keywords, lower-cased
        format!(
            "Ibvs(n_features={}, n_tasks={}, interaction='{}', missing='{}', iteration={})",
            self.ibvs.n_features(),
            self.ibvs.n_tasks(),
            format!("{:?}", c.interaction).to_ascii_lowercase(),
            format!("{:?}", c.missing).to_ascii_lowercase(),
            self.data.iteration()
        )
    }
}
