//! # vs-py
//!
//! The Python bindings of vservo (PyO3, numpy): the extension module
//! `vservo._vservo`, re-exported by the Python package `vservo`
//! (`python/vservo/__init__.py`). Build and install with
//! `pip install ./crates/vs-py` (maturin); see `docs/python.md`.
//!
//! The Python API mirrors the per-frame step of the Rust crates with Python
//! conventions: an `Estimator` (`predict.rs`) holds the estimator's model and
//! data (`correct`, `estimate`, `predict`), `Ibvs` (`control.rs`) the law and its
//! data (`control`), the rigs map twists to joint velocities, the detector and
//! tracker of `vs-vision` work on numpy images, and `run_scenario` /
//! `run_campaign` drive `vs-sim` with the GIL released. Arrays are checked
//! for shape and dtype (`arrays.rs`); every Rust error becomes a Python
//! exception (`errors.rs`).

mod arrays;
mod control;
mod errors;
mod geom;
mod limits;
mod mpc;
mod predict;
mod robot;
mod sim;
mod simulation;
mod source;
mod toolbox;
mod vision;

use pyo3::prelude::*;

/// The native module `vservo._vservo`.
#[pymodule]
fn _vservo(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<geom::PyCamera>()?;
    m.add_function(wrap_pyfunction!(geom::project, m)?)?;
    m.add_function(wrap_pyfunction!(geom::twist_exp, m)?)?;
    m.add_function(wrap_pyfunction!(geom::twist_log, m)?)?;
    m.add_function(wrap_pyfunction!(geom::pose_vector, m)?)?;
    m.add_function(wrap_pyfunction!(geom::pose_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(predict::scheme_names, m)?)?;
    m.add_class::<predict::PyMeasurements>()?;
    m.add_class::<predict::PyCorrectionReport>()?;
    m.add_class::<predict::PyEstimator>()?;
    m.add_class::<control::PyTask>()?;
    m.add_class::<control::PyStopRule>()?;
    m.add_class::<control::PyControlOutput>()?;
    m.add_class::<control::PyIbvs>()?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<robot::PyEyeInHand>()?;
    m.add_class::<robot::PyEyeToHand>()?;
    m.add_function(wrap_pyfunction!(robot::bundled_urdf, m)?)?;
    m.add_function(wrap_pyfunction!(robot::bundled_robots, m)?)?;
    m.add_class::<vision::PyDetector>()?;
    m.add_class::<vision::PyTracker>()?;
    m.add_function(wrap_pyfunction!(sim::run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(sim::check_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(sim::run_campaign, m)?)?;
    m.add_function(wrap_pyfunction!(sim::merge_campaign, m)?)?;
    m.add_function(wrap_pyfunction!(sim::bundled_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(sim::bundled_campaigns, m)?)?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_class::<simulation::PyFrame>()?;
    m.add_function(wrap_pyfunction!(toolbox::interaction_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(toolbox::velocity_twist_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(toolbox::solve_pnp, m)?)?;
    m.add_class::<mpc::PyMpc>()?;
    m.add_class::<mpc::PyMpcOutput>()?;
    Ok(())
}
