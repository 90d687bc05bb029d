//! vs-robot for Python: serial chains from a bundled robot or a URDF file,
//! their kinematics, and the eye-in-hand / eye-to-hand rigs.

use crate::arrays::{Dim, copy_1d, f64_1d, pose, pose_out, twist, twist_out};
use crate::errors::{IntoPy, require_file, value_error};
use crate::limits::finite_result;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use std::path::PathBuf;
use vs_robot::{BundledRobot, Chain, ChainData, EyeInHand, EyeToHand, JacobianFrame, RigData};

/// The bundled robots: name, URDF text (compiled in, so an installed package
/// needs no data files), base and tip links.
const BUNDLED: [(&str, BundledRobot, &str); 4] = [
    (
        "ur5",
        BundledRobot::Ur5,
        include_str!("../../vs-robot/robots/ur5_robot.urdf"),
    ),
    (
        "panda",
        BundledRobot::Panda,
        include_str!("../../vs-robot/robots/panda.urdf"),
    ),
    (
        "iiwa14",
        BundledRobot::Iiwa14,
        include_str!("../../vs-robot/robots/iiwa14_no_collision.urdf"),
    ),
    (
        "jaco2",
        BundledRobot::Jaco2,
        include_str!("../../vs-robot/robots/kinova.urdf"),
    ),
];

fn bundled(name: &str) -> PyResult<(BundledRobot, &'static str)> {
    let lower = name.to_ascii_lowercase();
    BUNDLED
        .iter()
        .find(|(n, _, _)| *n == lower)
        .map(|(_, r, text)| (*r, *text))
        .ok_or_else(|| {
            let names: Vec<&str> = BUNDLED.iter().map(|(n, _, _)| *n).collect();
            value_error(format!(
                "robot {name:?}: not a bundled robot (one of {}); give urdf= for a file",
                names.join(", ")
            ))
        })
}

/// The URDF text of a bundled robot ("ur5", "panda", "iiwa14", "jaco2").
#[pyfunction]
pub fn bundled_urdf(name: &str) -> PyResult<&'static str> {
    Ok(bundled(name)?.1)
}

/// The names of the bundled robots.
#[pyfunction]
pub fn bundled_robots() -> Vec<&'static str> {
    BUNDLED.iter().map(|(n, _, _)| *n).collect()
}

/// Where a chain came from, for its repr: a bundled robot's name or the
/// URDF file given.
#[derive(Clone, Debug)]
enum Source {
    Bundled(&'static str),
    File(PathBuf),
}

fn load_chain(
    robot: Option<&str>,
    urdf: Option<PathBuf>,
    base: Option<&str>,
    tip: Option<&str>,
) -> PyResult<(Chain, Source)> {
    match (robot, urdf) {
        (Some(name), None) => {
            let (r, text) = bundled(name)?;
            let chain = Chain::from_urdf_str(
                text,
                base.unwrap_or(r.base_link()),
                tip.unwrap_or(r.tip_link()),
            )
            .py_err()?;
            let lower = name.to_ascii_lowercase();
            let known = BUNDLED
                .iter()
                .find(|(n, _, _)| *n == lower)
                .map_or("?", |(n, _, _)| *n);
            Ok((chain, Source::Bundled(known)))
        }
        (None, Some(path)) => {
            require_file(&path, "URDF file")?;
            let (Some(base), Some(tip)) = (base, tip) else {
                return Err(value_error(format!(
                    "urdf {}: base and tip links are required with a URDF file",
                    path.display()
                )));
            };
            let chain = Chain::from_urdf_file(&path, base, tip).py_err()?;
            Ok((chain, Source::File(path)))
        }
        _ => Err(value_error(
            "give either robot (a bundled name) or urdf (a file path)",
        )),
    }
}

/// `(q,)` float64 of the chain's dof.
fn joints(obj: &Bound<'_, PyAny>, name: &str, dof: usize, out: &mut [f64]) -> PyResult<()> {
    let a = f64_1d(obj, name, Dim::Is(dof))?;
    copy_1d(&a, out);
    Ok(())
}

fn matrix_out<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let out = PyArray2::<f64>::zeros(py, [m.nrows(), m.ncols()], false);
    {
        let mut w = out.readwrite();
        let mut o = w.as_array_mut();
        for r in 0..m.nrows() {
            for c in 0..m.ncols() {
                o[(r, c)] = m[(r, c)];
            }
        }
    }
    out
}

/// A serial chain (a robot arm from base to tip) with its kinematics.
///
/// Args:
///     robot: a bundled robot ("ur5", "panda", "iiwa14", "jaco2"), or
///     urdf: the path of a URDF file (then base and tip are required).
///     base, tip: the links (default: the bundled robot's).
#[pyclass(module = "vservo", name = "Robot")]
#[derive(Clone, Debug)]
pub struct PyRobot {
    chain: Chain,
    source: Source,
    data: ChainData,
    q: Vec<f64>,
}

#[pymethods]
impl PyRobot {
    #[new]
    #[pyo3(signature = (robot=None, *, urdf=None, base=None, tip=None))]
    fn new(
        robot: Option<&str>,
        urdf: Option<PathBuf>,
        base: Option<&str>,
        tip: Option<&str>,
    ) -> PyResult<Self> {
        let (chain, source) = load_chain(robot, urdf, base, tip)?;
        let data = ChainData::new(&chain);
        let q = vec![0.0; chain.dof()];
        Ok(Self {
            chain,
            source,
            data,
            q,
        })
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The joints' names, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.chain.joint_names().to_vec()
    }

    /// The base and tip links.
    #[getter]
    fn links(&self) -> (String, String) {
        (
            self.chain.base_link().to_string(),
            self.chain.tip_link().to_string(),
        )
    }

    /// Position limits (dof, 2): lower, upper (NaN where unlimited).
    #[getter]
    fn position_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let lim = self.chain.position_limits();
        let out = PyArray2::<f64>::zeros(py, [lim.len(), 2], false);
        {
            let mut w = out.readwrite();
            let mut o = w.as_array_mut();
            for (i, l) in lim.iter().enumerate() {
                let (a, b) = l.unwrap_or((f64::NAN, f64::NAN));
                o[(i, 0)] = a;
                o[(i, 1)] = b;
            }
        }
        out
    }

    /// Velocity limits (dof,), rad/s or m/s.
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.chain.velocity_limits())
    }

    /// Forward kinematics: `bMe(q)`, the tip in the base (4 x 4).
    fn fk<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        joints(q, "q", self.chain.dof(), &mut self.q)?;
        let p = self
            .chain
            .forward_kinematics(&mut self.data, &self.q)
            .py_err()?;
        Ok(pose_out(py, &p))
    }

    /// The frames of the joints at `q` (dof, 4, 4), base coordinates.
    fn joint_frames<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Vec<Bound<'py, PyArray2<f64>>>> {
        joints(q, "q", self.chain.dof(), &mut self.q)?;
        self.chain
            .forward_kinematics(&mut self.data, &self.q)
            .py_err()?;
        Ok(self
            .data
            .joint_frames()
            .iter()
            .map(|p| pose_out(py, p))
            .collect())
    }

    /// The geometric Jacobian (6, dof), linear rows first, in the tip frame
    /// (`frame="tip"`, eJe) or in base-aligned axes at the tip (`"base"`).
    #[pyo3(signature = (q, frame="tip"))]
    fn jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let frame = match frame {
            "tip" => JacobianFrame::Tip,
            "base" => JacobianFrame::Base,
            other => {
                return Err(value_error(format!(
                    "frame = {other:?}: expected \"tip\" or \"base\""
                )));
            }
        };
        joints(q, "q", self.chain.dof(), &mut self.q)?;
        self.chain
            .jacobian(&mut self.data, &self.q, frame)
            .py_err()?;
        Ok(matrix_out(py, self.data.jacobian()))
    }

    fn __repr__(&self) -> String {
        let source = match &self.source {
            Source::Bundled(name) => format!("'{name}'"),
            Source::File(path) => format!("urdf={:?}", path.display().to_string()),
        };
        format!(
            "Robot({source}, base={:?}, tip={:?}, dof={})",
            self.chain.base_link(),
            self.chain.tip_link(),
            self.chain.dof()
        )
    }
}

/// A camera on the tip of a robot at `eMc`: the law's camera twist (14)
/// becomes joint velocities `q_dot = eJe^+ eVc c_v` (damped least squares,
/// velocity limits).
///
/// Args:
///     robot: a Robot (copied), or a bundled robot's name.
///     e_m_c: the camera in the effector frame (4 x 4 or 6-vector).
#[pyclass(module = "vservo", name = "EyeInHand")]
#[derive(Clone, Debug)]
pub struct PyEyeInHand {
    rig: EyeInHand,
    data: RigData,
    q: Vec<f64>,
    q_dot: Vec<f64>,
}

fn robot_arg(robot: &Bound<'_, PyAny>) -> PyResult<Chain> {
    if let Ok(r) = robot.cast::<PyRobot>() {
        return Ok(r.borrow().chain.clone());
    }
    if let Ok(name) = robot.extract::<String>() {
        return Ok(load_chain(Some(&name), None, None, None)?.0);
    }
    Err(value_error("robot: a Robot or a bundled robot's name"))
}

#[pymethods]
impl PyEyeInHand {
    #[new]
    fn new(robot: &Bound<'_, PyAny>, e_m_c: &Bound<'_, PyAny>) -> PyResult<Self> {
        let chain = robot_arg(robot)?;
        let e_m_c = pose(e_m_c, "e_m_c")?;
        let rig = EyeInHand::new(chain, e_m_c);
        let data = RigData::new(&rig.chain);
        let n = rig.chain.dof();
        Ok(Self {
            rig,
            data,
            q: vec![0.0; n],
            q_dot: vec![0.0; n],
        })
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.rig.chain.dof()
    }

    /// `eMc` (4 x 4).
    #[getter]
    fn e_m_c<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        pose_out(py, &self.rig.e_m_c)
    }

    /// `bMc(q) = bMe(q) eMc`, the camera in the base (4 x 4).
    fn b_m_c<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        joints(q, "q", self.rig.chain.dof(), &mut self.q)?;
        let p = self.rig.b_m_c(&mut self.data, &self.q).py_err()?;
        Ok(pose_out(py, &p))
    }

    /// `q_dot = eJe^+ eVc c_v` for the camera twist `c_v` (6,) at `q`.
    fn joint_velocity<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        c_v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        joints(q, "q", self.rig.chain.dof(), &mut self.q)?;
        let v = twist(c_v, "c_v")?;
        self.rig
            .joint_velocity(&mut self.data, &self.q, &v, &mut self.q_dot)
            .py_err()?;
        finite_result("joint_velocity", &self.q_dot)?;
        Ok(PyArray1::from_slice(py, &self.q_dot))
    }

    /// The camera twist (16) that `q_dot` applied at `q` produces (6,).
    fn camera_twist<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        q_dot: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.rig.chain.dof();
        joints(q, "q", n, &mut self.q)?;
        joints(q_dot, "q_dot", n, &mut self.q_dot)?;
        let v = self
            .rig
            .camera_twist(&mut self.data, &self.q, &self.q_dot)
            .py_err()?;
        finite_result("camera_twist", v.to_vector6().as_slice())?;
        Ok(twist_out(py, &v))
    }
}

/// A static camera at `bMc` watching a target carried by the effector at
/// `eMo`: the law's effector twist (15) becomes joint velocities
/// `q_dot = eJe^+ e_v`.
///
/// Args:
///     robot: a Robot (copied), or a bundled robot's name.
///     b_m_c: the camera in the base frame (4 x 4 or 6-vector).
///     e_m_o: the target in the effector frame (4 x 4 or 6-vector).
#[pyclass(module = "vservo", name = "EyeToHand")]
#[derive(Clone, Debug)]
pub struct PyEyeToHand {
    rig: EyeToHand,
    data: RigData,
    q: Vec<f64>,
    q_dot: Vec<f64>,
}

#[pymethods]
impl PyEyeToHand {
    #[new]
    fn new(
        robot: &Bound<'_, PyAny>,
        b_m_c: &Bound<'_, PyAny>,
        e_m_o: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let chain = robot_arg(robot)?;
        let rig = EyeToHand::new(chain, pose(b_m_c, "b_m_c")?, pose(e_m_o, "e_m_o")?);
        let data = RigData::new(&rig.chain);
        let n = rig.chain.dof();
        Ok(Self {
            rig,
            data,
            q: vec![0.0; n],
            q_dot: vec![0.0; n],
        })
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.rig.chain.dof()
    }

    /// `cMo(q) = bMc^-1 bMe(q) eMo`, the target seen by the camera (4 x 4).
    fn c_m_o<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        joints(q, "q", self.rig.chain.dof(), &mut self.q)?;
        let p = self.rig.c_m_o(&mut self.data, &self.q).py_err()?;
        Ok(pose_out(py, &p))
    }

    /// `eMc(q)`, the camera seen from the effector (4 x 4): the `e_m_c` of
    /// `Ibvs.control` for the law (15).
    fn e_m_c<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        joints(q, "q", self.rig.chain.dof(), &mut self.q)?;
        let p = self.rig.c_m_e(&mut self.data, &self.q).py_err()?;
        Ok(pose_out(py, &p.inverse()))
    }

    /// `q_dot = eJe^+ e_v` for the effector twist `e_v` (6,) at `q`.
    fn joint_velocity<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        e_v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        joints(q, "q", self.rig.chain.dof(), &mut self.q)?;
        let v = twist(e_v, "e_v")?;
        self.rig
            .joint_velocity(&mut self.data, &self.q, &v, &mut self.q_dot)
            .py_err()?;
        finite_result("joint_velocity", &self.q_dot)?;
        Ok(PyArray1::from_slice(py, &self.q_dot))
    }

    /// The equivalent camera twist (16) of `q_dot` applied at `q` (6,).
    fn camera_twist<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        q_dot: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.rig.chain.dof();
        joints(q, "q", n, &mut self.q)?;
        joints(q_dot, "q_dot", n, &mut self.q_dot)?;
        let v = self
            .rig
            .camera_twist(&mut self.data, &self.q, &self.q_dot)
            .py_err()?;
        finite_result("camera_twist", v.to_vector6().as_slice())?;
        Ok(twist_out(py, &v))
    }
}
