//! `vservo.Simulation`: a scenario built once and stepped frame by frame from
//! Python (vs-sim's `Simulation::step` on its `SimulationData`), with the
//! frames kept as a history of numpy arrays.

use crate::arrays::pose_out;
use crate::errors::{sim_to_py, value_error};
use crate::geom::PyCamera;
use crate::sim::{frames_dict, json_to_py, to_json};
use crate::source::{Source, collect_overrides, scenario_source};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use vs_control::Task;
use vs_geom::{ImagePoint, Pose, point_interaction};
use vs_sim::{FrameRecord, RunOutput, Simulation, SimulationData};

/// One frame of a simulated run, as `Simulation.step()` returns it: the
/// features the law used (measured or predicted), the truth, the twist
/// applied and the joints.
#[pyclass(module = "vservo", frozen, name = "Frame")]
#[derive(Clone, Debug)]
pub struct PyFrame {
    rec: FrameRecord,
    model: Option<Pose>,
}

fn points<'py>(py: Python<'py>, s: &[ImagePoint]) -> Bound<'py, PyArray2<f64>> {
    let out = PyArray2::<f64>::zeros(py, [s.len(), 2], false);
    {
        // fresh array, no other reference: the write cannot conflict
        let mut w = out.readwrite();
        let mut a = w.as_array_mut();
        for (i, p) in s.iter().enumerate() {
            a[[i, 0]] = p.x;
            a[[i, 1]] = p.y;
        }
    }
    out
}

#[pymethods]
impl PyFrame {
    /// Frame index, from 0.
    #[getter]
    fn k(&self) -> usize {
        self.rec.k
    }
    /// Time, s.
    #[getter]
    fn t(&self) -> f64 {
        self.rec.t
    }
    /// (N, 2): per feature the value the law used, normalized coordinates.
    #[getter]
    fn s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points(py, &self.rec.s)
    }
    /// (N,): True where the feature was measured this frame (else predicted).
    #[getter]
    fn measured<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, &self.rec.measured)
    }
    /// (N, 2): the true projections (also of features not seen).
    #[getter]
    fn s_true<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points(py, &self.rec.s_true)
    }
    /// (N,): the true depths, m.
    #[getter]
    fn z_true<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.rec.z_true)
    }
    /// (N,): the model depths `Z_m` the law used, m.
    #[getter]
    fn z_model<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.rec.z_model)
    }
    /// (6,): the camera twist applied this frame, camera frame.
    #[getter]
    fn twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.rec.c_v.to_vector6().as_slice())
    }
    /// (4, 4): the true pose `cMo` at the start of the frame.
    #[getter]
    fn c_m_o<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = Pose::from_vector6(&self.rec.c_m_o).map_err(crate::errors::to_py)?;
        Ok(pose_out(py, &p))
    }
    /// (4, 4): the estimator's pose model at the start of the frame (before
    /// its correction), None for a scheme without one (image prediction).
    #[getter]
    fn c_m_o_model<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.model.as_ref().map(|p| pose_out(py, p))
    }
    /// `||s - s*||` over the features the law used.
    #[getter]
    fn error_norm(&self) -> f64 {
        self.rec.err_norm
    }
    /// Index of the task being servoed.
    #[getter]
    fn task(&self) -> usize {
        self.rec.task
    }
    /// True when the pose model was corrected by (10)(11) this frame.
    #[getter]
    fn pose_corrected(&self) -> bool {
        self.rec.pose_corrected
    }
    /// (dof,): the joints at the start of the frame (empty without an arm).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.rec.q)
    }
    /// (dof,): the joint velocities applied during the frame.
    #[getter]
    fn q_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.rec.q_dot)
    }
    fn __repr__(&self) -> String {
        let seen = self.rec.measured.iter().filter(|m| **m).count();
        format!(
            "Frame(k={}, t={}, measured={seen}/{}, error_norm={:.3e})",
            self.rec.k,
            self.rec.t,
            self.rec.measured.len(),
            self.rec.err_norm
        )
    }
}

/// A scenario built and ready to run, stepped from Python.
///
/// Args:
///     source: a scenario file, or the name of a bundled scenario
///         (`bundled_scenarios()`).
///     overrides: a dict of dotted keys, `{"control.gain": 0.5,
///         "visibility.window": [-0.1, 0.1, -0.1, 0.1]}`; a numeric part
///         indexes an array (`"task.0.desired_c_m_o"`).
///     **kwargs: more overrides: `period=0.02`, `control={"gain": 0.5}` (a
///         dict sets the keys it holds), `control__gain=0.5` (`__` is a dot).
///
/// The overridden scenario is validated as the command line validates a
/// file: a bad key or value is an `InvalidValueError` naming it.
#[pyclass(module = "vservo", name = "Simulation")]
pub struct PySimulation {
    sim: Simulation,
    text: String,
    /// The path naming the scenario (anchors relative URDF paths).
    path: PathBuf,
    data: Option<SimulationData>,
    out: Option<RunOutput>,
    frames: Vec<FrameRecord>,
    models: Vec<Option<Pose>>,
    s_star: Vec<Vec<ImagePoint>>,
}

impl PySimulation {
    fn build(source: &Source, overrides: &[(String, toml::Value)]) -> PyResult<Self> {
        let (scn, text) = source.scenario(overrides)?;
        let sim = Simulation::new(&scn, &source.path).map_err(sim_to_py)?;
        sim.check_start(&source.path).map_err(sim_to_py)?;
        let o_points = scn.target.o_points();
        let mut s_star = Vec::with_capacity(scn.tasks.len());
        for t in &scn.tasks {
            // validated by Simulation::new, which built the same tasks
            let d = Pose::from_vector6(&t.desired_c_m_o).map_err(crate::errors::to_py)?;
            s_star.push(
                Task::from_pose(&d, &o_points)
                    .map_err(crate::errors::to_py)?
                    .s_star,
            );
        }
        let data = SimulationData::new(&sim).map_err(sim_to_py)?;
        Ok(Self {
            sim,
            text,
            path: source.path.clone(),
            data: Some(data),
            out: None,
            frames: Vec::new(),
            models: Vec::new(),
            s_star,
        })
    }

    /// Steps once: the frame (kept in the history), or None when the run
    /// has ended (then finished).
    fn advance(&mut self) -> PyResult<Option<usize>> {
        let Some(data) = self.data.as_mut() else {
            return Ok(None);
        };
        let model = data.estimator_data().c_m_o_model();
        match self.sim.step(data).map_err(sim_to_py)? {
            Some(rec) => {
                self.frames.push(rec.clone());
                self.models.push(model);
                Ok(Some(self.frames.len() - 1))
            }
            None => {
                self.end()?;
                Ok(None)
            }
        }
    }

    fn end(&mut self) -> PyResult<()> {
        if let Some(data) = self.data.take() {
            self.out = Some(self.sim.finish(data).map_err(sim_to_py)?);
        }
        Ok(())
    }

    fn summary_obj<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        match &self.out {
            Some(o) => Ok(Some(json_to_py(py, &to_json(&o.summary)?)?)),
            None => Ok(None),
        }
    }
}

/// The condition number of the interaction matrix `L(s, Z_m)` (2N x 6) of
/// the frame's features with their model depths (every feature, measured or
/// predicted), `sigma_max / sigma_min`; infinite when the matrix has a
/// null direction.
fn condition(rec: &FrameRecord) -> f64 {
    let n = rec.s.len();
    let mut l = nalgebra::DMatrix::<f64>::zeros(2 * n, 6);
    for i in 0..n {
        let li = point_interaction(&rec.s[i], rec.z_model[i]);
        l.view_mut((2 * i, 0), (2, 6)).copy_from(&li);
    }
    let sv = l.singular_values();
    let max = sv.max();
    let min = if 2 * n >= 6 { sv.min() } else { 0.0 };
    if min > 0.0 { max / min } else { f64::INFINITY }
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (source, overrides=None, **kwargs))]
    fn new(
        source: PathBuf,
        overrides: Option<&Bound<'_, PyDict>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let src = scenario_source(&source)?;
        Self::build(&src, &collect_overrides(overrides, kwargs)?)
    }

    /// A simulation of a scenario given as TOML text (docs/scenarios.md),
    /// with overrides as for `Simulation(...)`. Relative URDF paths are
    /// taken from the current directory; `name` names the run when the
    /// text has no `name`.
    #[staticmethod]
    #[pyo3(signature = (text, overrides=None, *, name="scenario", **kwargs))]
    fn from_toml(
        text: String,
        overrides: Option<&Bound<'_, PyDict>>,
        name: &str,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        if name.is_empty() || name.contains(['/', '\\']) {
            return Err(value_error(format!(
                "name = {name:?}: a run name, not empty and without a path separator"
            )));
        }
        let src = Source {
            text,
            path: Path::new(&format!("{name}.toml")).to_path_buf(),
        };
        Self::build(&src, &collect_overrides(overrides, kwargs)?)
    }

    /// The simulation of a `__reduce__` state: the scenario's text (the
    /// overrides applied) and the path that names it.
    #[staticmethod]
    fn _from_source(text: String, path: PathBuf) -> PyResult<Self> {
        Self::build(&Source { text, path }, &[])
    }

    /// Pickling and copying: the scenario as it was parsed (the overrides
    /// applied); the copy is a new run, at its first frame.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String, PathBuf))> {
        let me = slf.borrow();
        let rebuild = slf.get_type().getattr("_from_source")?;
        Ok((rebuild, (me.text.clone(), me.path.clone())))
    }

    /// Simulates one frame: observe, correct (9)-(11), control (14)/(15),
    /// move, predict (4)(5)/(8). Returns the frame, or None once the run
    /// has ended (the stop rule, a joint limit or a failure; then `summary`
    /// is set).
    fn step(&mut self) -> PyResult<Option<PyFrame>> {
        Ok(self.advance()?.map(|i| PyFrame {
            rec: self.frames[i].clone(),
            model: self.models[i],
        }))
    }

    /// Steps to the end of the run (the stop rule) and returns the summary
    /// (as `summary.json`). The GIL is released while it runs.
    fn run<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        if let Some(mut data) = self.data.take() {
            let sim = &self.sim;
            let (frames, models) = (&mut self.frames, &mut self.models);
            let result = py.detach(|| -> Result<(), vs_sim::SimError> {
                loop {
                    let model = data.estimator_data().c_m_o_model();
                    match sim.step(&mut data)? {
                        Some(rec) => {
                            frames.push(rec.clone());
                            models.push(model);
                        }
                        None => return Ok(()),
                    }
                }
            });
            self.data = Some(data);
            result.map_err(sim_to_py)?;
            self.end()?;
        }
        self.summary_obj(py)?
            .ok_or_else(|| value_error("the run has no summary"))
    }

    /// Starts the run again from the scenario's initial state (the history
    /// is cleared).
    fn reset(&mut self) -> PyResult<()> {
        self.data = Some(SimulationData::new(&self.sim).map_err(sim_to_py)?);
        self.out = None;
        self.frames.clear();
        self.models.clear();
        Ok(())
    }

    /// True once the run has ended.
    #[getter]
    fn finished(&self) -> bool {
        self.data.is_none()
    }
    /// Frames simulated so far.
    #[getter]
    fn frames(&self) -> usize {
        self.frames.len()
    }
    /// The run's name.
    #[getter]
    fn name(&self) -> &str {
        &self.sim.name
    }
    /// Frame period, s.
    #[getter]
    fn period(&self) -> f64 {
        self.sim.scenario().period
    }
    /// The true camera (the log's pixels).
    #[getter]
    fn camera(&self) -> PyCamera {
        PyCamera {
            inner: self.sim.camera(),
        }
    }
    /// The arm's joints, base to tip (empty without an arm).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.sim.joint_names().to_vec()
    }
    /// The scenario as it was parsed (TOML, with the overrides applied).
    #[getter]
    fn toml(&self) -> &str {
        &self.text
    }
    /// The run's summary (as `summary.json`) once it has ended, else None.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.summary_obj(py)
    }
    /// How the run ended (`"converged"`, `"diverged"`, ...; the summary's
    /// outcome) once it has, else None.
    #[getter]
    fn outcome<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        match self.summary_obj(py)? {
            Some(s) => Ok(Some(s.get_item("outcome")?.get_item("kind")?)),
            None => Ok(None),
        }
    }

    /// The frames so far as numpy arrays (F frames, N features): the keys of
    /// `run_scenario`'s log (`k`, `t`, `s`, `measured`, `s_true`, `z_true`,
    /// `z_model`, `c_v`, `c_m_o`, `q`, `q_dot`, `err_norm`, `task`,
    /// `pose_corrected`, `s_star`, `period`, `camera`, `name`), and
    /// `c_m_o_model` (F, 6) the pose model at the start of each frame (None
    /// without one), `e` (F, N, 2) `s - s*` of the running task, `cond` (F,)
    /// the condition number of `L(s, Z_m)` over every feature (inf when it
    /// is rank-deficient), `window` the reduced field of view `(u_min,
    /// v_min, u_max, v_max)` pixels (None without one), `outcome` (None
    /// while the run goes on).
    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.s_star.first().map_or(0, Vec::len);
        let d = frames_dict(py, &self.frames, n)?;
        let f = self.frames.len();
        let model = if self.models.iter().all(Option::is_some) {
            let m = PyArray2::<f64>::zeros(py, [f, 6], false);
            {
                let mut w = m.readwrite();
                let mut a = w.as_array_mut();
                for (k, p) in self.models.iter().enumerate() {
                    if let Some(p) = p {
                        let v = p.to_vector6();
                        for j in 0..6 {
                            a[[k, j]] = v[j];
                        }
                    }
                }
            }
            m.into_any()
        } else {
            py.None().into_bound(py)
        };
        d.set_item("c_m_o_model", model)?;
        let e = PyArray3::<f64>::zeros(py, [f, n, 2], false);
        {
            let mut w = e.readwrite();
            let mut a = w.as_array_mut();
            for (k, r) in self.frames.iter().enumerate() {
                if let Some(star) = self.s_star.get(r.task) {
                    for i in 0..n.min(r.s.len()).min(star.len()) {
                        a[[k, i, 0]] = r.s[i].x - star[i].x;
                        a[[k, i, 1]] = r.s[i].y - star[i].y;
                    }
                }
            }
        }
        d.set_item("e", e)?;
        let cond: Vec<f64> = self.frames.iter().map(condition).collect();
        d.set_item("cond", PyArray1::from_vec(py, cond))?;
        d.set_item("s_star", crate::sim::stars(py, &self.s_star, n))?;
        d.set_item("period", self.period())?;
        let cam = self.sim.camera();
        d.set_item(
            "camera",
            (cam.px, cam.py, cam.u0, cam.v0, cam.width, cam.height),
        )?;
        d.set_item("name", &self.sim.name)?;
        // validated when the simulation was built
        let window = self
            .sim
            .scenario()
            .window()
            .map_err(crate::errors::to_py)?
            .map(|w| (w.u_min, w.v_min, w.u_max, w.v_max));
        d.set_item("window", window)?;
        d.set_item("outcome", self.outcome(py)?)?;
        Ok(d)
    }

    /// The image-plane trajectories of the features (`vservo.plots.plot_p`).
    #[pyo3(signature = (ax=None, **kwargs))]
    fn plot_p<'py>(
        slf: &Bound<'py, Self>,
        ax: Option<&Bound<'py, PyAny>>,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        plot(slf, "plot_p", ax, kwargs)
    }
    /// The camera twist against time (`vservo.plots.plot_vel`).
    #[pyo3(signature = (ax=None, **kwargs))]
    fn plot_vel<'py>(
        slf: &Bound<'py, Self>,
        ax: Option<&Bound<'py, PyAny>>,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        plot(slf, "plot_vel", ax, kwargs)
    }
    /// The true and estimated pose against time (`vservo.plots.plot_pose`).
    #[pyo3(signature = (ax=None, **kwargs))]
    fn plot_pose<'py>(
        slf: &Bound<'py, Self>,
        ax: Option<&Bound<'py, PyAny>>,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        plot(slf, "plot_pose", ax, kwargs)
    }
    /// The feature error against time (`vservo.plots.plot_error`).
    #[pyo3(signature = (ax=None, **kwargs))]
    fn plot_error<'py>(
        slf: &Bound<'py, Self>,
        ax: Option<&Bound<'py, PyAny>>,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        plot(slf, "plot_error", ax, kwargs)
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation({:?}, frames={}, finished={})",
            self.sim.name,
            self.frames.len(),
            if self.data.is_none() { "True" } else { "False" }
        )
    }
}

/// `vservo.plots.<name>(sim, ax=ax, **kwargs)`.
fn plot<'py>(
    slf: &Bound<'py, PySimulation>,
    name: &str,
    ax: Option<&Bound<'py, PyAny>>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let py = slf.py();
    let kw = match kwargs {
        Some(k) => k.copy()?,
        None => PyDict::new(py),
    };
    kw.set_item("ax", ax)?;
    py.import("vservo.plots")?
        .getattr(name)?
        .call((slf,), Some(&kw))
}
