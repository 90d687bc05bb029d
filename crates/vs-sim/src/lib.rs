//! # vs-sim
//!
//! Simulations of image-based visual servoing with missing features: the
//! paper's experiments (section IV) end to end, and the user's own scenarios.
//!
//! A scenario file (TOML, `docs/scenarios.md`) describes the rig (a free-flying
//! camera, an eye-in-hand or an eye-to-hand arm from a URDF), the target and its
//! initial true and model poses, the tasks, what hides the features (a reduced
//! field of view, image-space occluders, sheets in the world, random drop-outs),
//! noise and calibration errors, the prediction/correction scheme and the control
//! law. [`Simulation`] runs it, owning the truth: the estimator only sees
//! measurements and the velocity reported as applied. Outputs are a per-frame
//! [`RunLog`] (CSV), a [`RunSummary`] (JSON) and figures like the paper's.
//!
//! The `vs-sim` binary (`cargo run --release -p vs-sim`, or `cargo install
//! --path crates/vs-sim`) runs the bundled paper suite; `vs-sim run FILE|NAME...`,
//! `vs-sim list`, `vs-sim show NAME`, `vs-sim check FILE|NAME...`,
//! `vs-sim campaign FILE|NAME`. The bundled scenarios, campaigns and robots
//! are compiled into it ([`bundled`]).
//!
//! # Public API
//!
//! The crate root holds what a program that runs scenarios needs; the
//! modules that build the loop (the sensor, the world, the predictive
//! controller's adapter, the frame sinks, the input bounds) are private.
//!
//! - Input: [`Scenario`] (`Scenario::from_file`, `Scenario::from_str_at`) and
//!   its parts ([`TargetSpec`], [`TaskSpec`], [`RigSpec`], [`VisibilitySpec`]
//!   with [`OccluderSpec`], [`SheetSpec`] and [`SheetFrame`], [`NoiseSpec`],
//!   [`CalibrationSpec`] with [`PoseError`], [`ControlSpec`] with
//!   [`ControlLaw`], [`StopSpec`], [`MeasurementSpec`] with
//!   [`MeasurementMode`] and [`TrackerKind`], [`OutputSpec`]).
//! - Running: [`Simulation`] (the model: the scenario built) and
//!   [`SimulationData`] (one run's state): [`Simulation::step`] simulates one
//!   video frame, for a caller that drives the loop itself;
//!   [`Simulation::run`] and [`Simulation::run_with`] step to the stop rule,
//!   handing the frames to a [`FrameSink`]; [`Simulation::finish`] gives the
//!   [`RunOutput`].
//! - Results: [`RunOutput`] with the per-frame [`RunLog`] ([`FrameRecord`],
//!   [`Overlay`] of [`OverlayKind`], [`Horizon`]), the [`RunSummary`] and its
//!   [`RunOutcome`], the rendered path's [`VisionSummary`] ([`TrackerMetrics`],
//!   [`FeatureReacquisition`]) and the predictive controller's
//!   [`MpcRunStats`]; every error is a [`SimError`].
//! - Outputs: [`write_run`] (a run's directory), [`comparison_table`] and
//!   [`write_index`] (the suite's table and HTML index), [`figures`] (the
//!   paper's figures).
//! - [`campaign`]: comparison campaigns over randomized episodes;
//!   [`bundled`]: the scenarios and campaigns compiled in; [`cli`]: the
//!   `vs-sim` program.
//!
//! # Example
//!
//! ```
//! use std::path::Path;
//! use vs_sim::{Scenario, Simulation};
//! # fn main() -> Result<(), vs_sim::SimError> {
//! let text = r#"
//!     [target]
//!     points = [[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]]
//!     c_m_o = [-0.072, -0.035, 1.21, -0.35, 0.34, 0.050]
//!     model_c_m_o = [0.0, 0.0, 2.0, 0.0, 0.0, 0.79]
//!     [[task]]
//!     desired_c_m_o = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]
//!     [scheme]
//!     prediction = { pose = "exact" }
//!     correction = { image_pose = {} }
//!     [stop]
//!     eps = 1e-4
//! "#;
//! let scenario = Scenario::from_str_at(text, Path::new("reference.toml"))?;
//! let out = Simulation::new(&scenario, Path::new("reference.toml"))?.run(false)?;
//! assert!(out.summary.converged && out.summary.final_pose_error_m < 1e-3);
//! # Ok(()) }
//! ```

// The crate's rooms, in the order of a run's life: the input, the loop, the
// record, the outputs, the campaigns and the program. Each imports only from
// the rooms before it (and `error`).
pub mod campaign;
pub mod cli;
mod error;
pub mod figures;
mod record;
mod report;
mod scenario;
mod sim;

pub use error::SimError;
pub use record::log::{
    FilterFrame, FrameRecord, Horizon, Overlay, OverlayKind, RunLog, RunSummary,
};
pub use record::outcome::RunOutcome;
pub use record::sink::FrameSink;
pub use record::vision_summary::{FeatureReacquisition, TrackerMetrics, VisionSummary};
pub use report::run_dir::write_run;
pub use report::suite::{comparison_table, write_index};
pub use scenario::bundled;
pub use scenario::{
    CalibrationSpec, ControlLaw, ControlSpec, FilterRobust, FilterSpec, MeasurementMode,
    MeasurementSpec, NoiseSpec, OccluderSpec, OutputSpec, PoseError, RigSpec, Scenario, SheetFrame,
    SheetSpec, StopSpec, TargetSpec, TaskSpec, TrackerKind, VisibilitySpec,
};
pub use sim::predictive::MpcRunStats;
pub use sim::{RunOutput, Simulation, SimulationData};
