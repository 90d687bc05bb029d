//! One simulated run: the loop of DESIGN section 5 with the truth owned here.
//! [`Simulation`] is the model (the scenario built), [`SimulationData`] one
//! run's state; [`Simulation::step`] is one frame, [`Simulation::run`] steps
//! to the stop rule.
//!
//! Per frame `k` (time `t = k tau`):
//! 1. the sensor projects the true target and fills the measurements;
//! 2. `Estimator::correct` with them; the estimate gives, per feature, the value
//!    the law uses (measured or predicted), `Z_m` and the flag;
//! 3. the control law gives the camera twist (14) or the effector twist (15);
//! 4. the world applies it for `tau` (free camera, or the arm's joints);
//! 5. `Estimator::predict` with the camera motion reported as applied (the
//!    free camera's twist, or the arm's displacement `c0Mc1` from its
//!    encoders).

mod build;
mod confirm;
mod data;
mod finish;
pub mod predictive;
pub mod sensor;
pub mod world;

pub use data::SimulationData;

use crate::error::SimError;
use crate::record::log::{FilterFrame, FrameRecord, RunLog, RunSummary};
use crate::record::sink::FrameSink;
use crate::scenario::{ControlLaw, MeasurementMode, Scenario};
use crate::sim::build::{build_world, invalid};
use crate::sim::data::Ended;
use crate::sim::predictive::{MpcFrame, MpcRunStats, Predictive};
use crate::sim::sensor::analytic::AnalyticSensor;
use crate::sim::sensor::rendered::RenderedSensor;
use crate::sim::sensor::{FrameTruth, Observation, Sensor};
use crate::sim::world::{Command, World};
use nalgebra::Point3;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use vs_control::{ControlOutput, Ibvs, Mount, Status, StopOutcome, Task};
use vs_geom::{CameraIntrinsics, Pose, Twist};
use vs_predict::{CorrectionReport, Estimator, EstimatorData, Motion, Prediction};

/// Tells simulations apart, so that a run's data is only ever stepped by
/// the simulation that made it.
static NEXT_ID: AtomicU64 = AtomicU64::new(0);

/// A scenario made ready to run: everything built, nothing run yet (the
/// model; each run's state is a [`SimulationData`]).
#[derive(Debug)]
pub struct Simulation {
    /// Run name.
    pub name: String,
    id: u64,
    scenario: Scenario,
    o_points: Vec<Point3<f64>>,
    sensor: AnalyticSensor,
    estimator: Estimator,
    ibvs: Ibvs,
    desired: Vec<Pose>,
    c_m_o_model0: Pose,
    world: World,
    /// The rendered measurement path, when the scenario asks for it.
    rendered: Option<RenderedSensor>,
    /// The predictive controller, when `[control] law = "mpc"`.
    predictive: Option<Predictive>,
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// Per-frame log (empty frames when not recorded).
    pub log: RunLog,
    /// Summary.
    pub summary: RunSummary,
    /// The rendered frame with detections and predictions, when the scenario
    /// asks for it (`[measurement] write_sample_image`).
    pub sample_image: Option<vs_vision::RgbImage>,
    /// What the predictive controller did, when it drove the run.
    pub mpc: Option<MpcRunStats>,
}

impl Simulation {
    /// Builds the world, the sensor, the estimator and the law from a
    /// validated scenario. `path` names the scenario in errors and anchors
    /// relative URDF paths.
    pub fn new(scenario: &Scenario, path: &Path) -> Result<Self, SimError> {
        let name = scenario.run_name(path);
        let seed = scenario.noise.seed;
        let o_points = scenario.target.o_points();
        let c_m_o0 = Pose::from_vector6(&scenario.target.c_m_o)
            .map_err(|e| invalid(path, "target.c_m_o", e))?;
        let c_m_o_model0 = Pose::from_vector6(&scenario.target.model_c_m_o)
            .map_err(|e| invalid(path, "target.model_c_m_o", e))?;
        let cam = scenario.camera;
        let cal = &scenario.calibration;
        let cam_model = CameraIntrinsics {
            px: cam.px * (1.0 + cal.focal_relative),
            py: cam.py * (1.0 + cal.focal_relative),
            u0: cam.u0 + cal.principal_point_px,
            v0: cam.v0 + cal.principal_point_px,
            ..cam
        };
        let window = scenario
            .window()
            .map_err(|e| invalid(path, "visibility.window", e))?;
        let sensor = AnalyticSensor::new(
            cam,
            cam_model,
            window,
            &scenario.visibility.occluders,
            &scenario.visibility.sheets,
            scenario.visibility.dropout,
            scenario.noise.pixel_sigma,
        );
        let mut estimator = Estimator::new(o_points.clone(), scenario.scheme)
            .map_err(|e| invalid(path, "scheme", e))?;
        if estimator.filter().is_some() {
            estimator = estimator
                .with_filter(scenario.filter_config())
                .map_err(|e| invalid(path, "filter", e))?;
        }

        let mut desired = Vec::with_capacity(scenario.tasks.len());
        let mut tasks = Vec::with_capacity(scenario.tasks.len());
        for (i, t) in scenario.tasks.iter().enumerate() {
            let d = Pose::from_vector6(&t.desired_c_m_o)
                .map_err(|e| invalid(path, &format!("task[{i}].desired_c_m_o"), e))?;
            tasks.push(
                Task::from_pose(&d, &o_points)
                    .map_err(|e| invalid(path, &format!("task[{i}].desired_c_m_o"), e))?,
            );
            desired.push(d);
        }
        let mut config = scenario.control.ibvs;
        config.camera = cam_model;
        if config.weight_window.is_none() {
            config.weight_window = Some(sensor.window);
        }
        let ibvs = Ibvs::new(config, tasks, scenario.stop.rule())
            .map_err(|e| invalid(path, "control", e))?;
        let world = build_world(scenario, path, &c_m_o0, seed)?;
        let predictive = match scenario.control.law {
            ControlLaw::Ibvs => None,
            ControlLaw::Mpc => {
                if !matches!(scenario.scheme.prediction, Prediction::Pose(_)) {
                    return Err(invalid(
                        path,
                        "control.law",
                        "mpc plans on the pose model: the scheme must predict the pose",
                    ));
                }
                Some(Predictive::new(
                    scenario.mpc.unwrap_or_default(),
                    o_points.clone(),
                    cam_model,
                    sensor.window,
                    scenario.period,
                    &world,
                    path,
                )?)
            }
        };
        let rendered = match scenario.measurement.mode {
            MeasurementMode::Analytic => None,
            MeasurementMode::Rendered => {
                Some(RenderedSensor::new(scenario, &sensor, &o_points, path)?)
            }
        };
        Ok(Self {
            name,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            scenario: scenario.clone(),
            o_points,
            sensor,
            estimator,
            ibvs,
            desired,
            c_m_o_model0,
            world,
            rendered,
            predictive,
        })
    }

    /// Checks what only the first frame would otherwise find: the estimator
    /// accepts the initial model (every model point in front of the camera).
    /// The command line calls it for every file before it writes anything,
    /// so that `check` refuses what `run` would.
    ///
    /// # Errors
    ///
    /// [`SimError::Invalid`] naming the file and `target.model_c_m_o`.
    pub fn check_start(&self, path: &Path) -> Result<(), SimError> {
        EstimatorData::new(&self.estimator, &self.c_m_o_model0)
            .map(|_| ())
            .map_err(|e| invalid(path, "target.model_c_m_o", e))
    }

    /// The arm's joints, base to tip (empty without an arm).
    pub fn joint_names(&self) -> &[String] {
        self.world.joint_names()
    }

    /// The true camera intrinsics (the log's pixels).
    pub fn camera(&self) -> CameraIntrinsics {
        self.sensor.camera
    }

    /// The scenario this simulation was built from.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Runs to the stop rule. With `record`, every frame is kept in the
    /// returned log (memory grows with the run); without, only the summary is
    /// kept (the fast path of benches). [`Self::run_with`] streams the frames
    /// instead.
    ///
    /// # Errors
    ///
    /// As [`Self::run_with`].
    pub fn run(&self, record: bool) -> Result<RunOutput, SimError> {
        if record {
            let mut frames: Vec<FrameRecord> = Vec::new();
            let mut out = self.run_with(&mut frames)?;
            out.log.frames = frames;
            Ok(out)
        } else {
            self.run_with(&mut crate::record::sink::Discard)
        }
    }

    /// Runs to the stop rule, handing each frame to `sink` as soon as it is
    /// simulated (the returned log has no frames): [`Self::step`] until it
    /// returns `None`, then [`Self::finish`]. The frames counted in the
    /// summary are the frames handed to the sink: a frame that fails (in the
    /// correction, the law or the world step) ends the run and is neither.
    ///
    /// # Errors
    ///
    /// The estimator refusing the initial model, or the sink's error (a
    /// write error naming the file). Failures inside the loop end the run
    /// with [`crate::record::outcome::RunOutcome::Failed`], not an error.
    pub fn run_with(&self, sink: &mut dyn FrameSink) -> Result<RunOutput, SimError> {
        let mut data = SimulationData::new(self)?;
        while let Some(frame) = self.step(&mut data)? {
            sink.frame(frame)?;
        }
        self.finish(data)
    }

    /// Simulates one video frame `k` (time `t = k tau`) of the run `data`
    /// holds, the loop of the module's docs: the sensor observes the true
    /// target (the analytic or the rendered sensor), `Estimator::correct` (9)-(11), the
    /// law (14) (eye-to-hand (15)) or the predictive controller, the rig's
    /// joints, the world's motion over `tau`, and `Estimator::predict` (4)(5)
    /// or (8) with the motion reported as applied.
    ///
    /// Returns the frame as logged, or `None` once the run has ended: the
    /// frame that meets the stop rule or leaves a joint limit is returned and
    /// ends the run; a frame that fails (the correction, the law or the world
    /// step refusing) ends it without being returned. After `None`,
    /// [`Self::finish`] gives the run's outputs. A frame allocates nothing
    /// once the run's buffers are warm (but for the predictive controller's
    /// plans asked for in `[output] mpc_horizons` and the outline of a sheet
    /// on the frame it is first seen).
    ///
    /// ```
    /// use std::path::Path;
    /// use vs_sim::{Scenario, Simulation, SimulationData};
    /// # fn main() -> Result<(), vs_sim::SimError> {
    /// let (scenario, path) = vs_sim::bundled::load_scenario("free-a-reference")?;
    /// let sim = Simulation::new(&scenario, &path)?;
    /// let mut data = SimulationData::new(&sim)?;
    /// let mut frames = 0;
    /// while let Some(frame) = sim.step(&mut data)? {
    ///     // a control loop or a notebook reads the frame here
    ///     assert_eq!(frame.k, frames);
    ///     frames += 1;
    /// }
    /// let out = sim.finish(data)?;
    /// assert!(out.summary.converged && out.summary.frames == frames);
    /// # Ok(()) }
    /// ```
    ///
    /// # Errors
    ///
    /// [`SimError::ForeignData`] when `data` was made for another simulation.
    pub fn step<'d>(
        &self,
        data: &'d mut SimulationData,
    ) -> Result<Option<&'d FrameRecord>, SimError> {
        self.check_data(data)?;
        if data.ended.is_some() {
            return Ok(None);
        }
        match self.frame(data) {
            Ok(()) => Ok(Some(&data.rec)),
            Err(message) => {
                data.ended = Some(Ended::Failed(message));
                Ok(None)
            }
        }
    }

    /// One frame: observe -> correct -> control -> world -> predict. An
    /// error (the sensor, the correction, the law or the world step
    /// refusing) ends the run before the frame is logged; an end after it
    /// (the stop rule, a joint limit, the prediction refusing) is set in
    /// `data.ended` and the frame is logged.
    fn frame(&self, data: &mut SimulationData) -> Result<(), String> {
        let k = data.k;
        let t = k as f64 * self.scenario.period;
        let c_m_o = data.world.c_m_o();
        let w_m_c = data.world.w_m_c();
        self.observe(data, t, &c_m_o, &w_m_c)?;
        let report = self
            .estimator
            .correct(&mut data.edata, &data.meas)
            .map_err(|e| e.to_string())?;
        let SimulationData {
            edata,
            analytic,
            rendered,
            ..
        } = data;
        sensor(rendered, analytic).after_correction(
            edata.estimate(),
            edata.c_m_o_model(),
            &self.o_points,
        );
        let out = self.control(data, t)?;
        let finished = match out.status {
            Status::Finished(o) => Some(o),
            _ => None,
        };
        // the default rule's wait for unmeasured features ran out: the run
        // ends on this frame, the camera held as on the law's stop
        let unconfirmed = match finished {
            None => self.unconfirmed(data, &out),
            Some(_) => None,
        };
        let stopping = finished.is_some() || unconfirmed.is_some();
        let applied = self.move_world(data, &out, stopping, t)?;
        let frame = FrameOutcome {
            t,
            c_m_o: &c_m_o,
            out: &out,
            report: &report,
            applied: &applied,
            finished: stopping,
        };
        self.record(data, &frame);
        // the joints are checked every frame, after they moved: a joint
        // outside its range ends the run there (not clamped: a clamp would
        // move the camera other than the law asked, silently)
        if let Some(v) = data.world.limit_violation() {
            data.ended = Some(Ended::JointLimit(v));
            return Ok(());
        }
        data.stats.last_depth_error = data
            .rec
            .z_model
            .iter()
            .zip(data.rec.z_true.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if let Some(u) = unconfirmed {
            data.ended = Some(u);
            return Ok(());
        }
        if let Some(o) = finished {
            if o == StopOutcome::Converged {
                data.stats.tasks_completed += 1;
            }
            data.ended = Some(Ended::Stop(o));
            return Ok(());
        }
        self.predict(data, applied);
        Ok(())
    }

    /// The sensor of the frame (the rendered one when the scenario asks for
    /// it) observes the true target; the sheets it first sees hiding a
    /// feature join the image-plane figure's overlays.
    fn observe(
        &self,
        data: &mut SimulationData,
        t: f64,
        c_m_o: &Pose,
        w_m_c: &Pose,
    ) -> Result<(), String> {
        let SimulationData {
            rng,
            edata,
            meas,
            rec,
            analytic,
            rendered,
            overlays,
            sheet_seen,
            k,
            ..
        } = data;
        // occluders and sheets for the image-plane figure: each sheet where
        // the camera saw it on the first frame it hid
        for (j, seen) in sheet_seen.iter_mut().enumerate() {
            if !*seen && let Some(o) = self.sensor.sheet_overlay(j, t, c_m_o, w_m_c) {
                overlays.push(o);
                *seen = true;
            }
        }
        let truth = FrameTruth {
            k: *k,
            t,
            c_m_o,
            w_m_c,
            o_points: &self.o_points,
        };
        let mut observation = Observation {
            s_true: &mut rec.s_true,
            z_true: &mut rec.z_true,
            meas,
        };
        sensor(rendered, analytic).observe(&truth, edata.estimate(), rng, &mut observation)
    }

    /// The law (14) (eye-to-hand (15)) on the corrected estimate, which the
    /// record copies once ([`FrameRecord::fill_estimate`]).
    fn control(&self, data: &mut SimulationData, t: f64) -> Result<ControlOutput, String> {
        let e_v_c;
        let mount = if matches!(data.world, World::EyeToHand { .. }) {
            e_v_c = data.world.e_v_c_model();
            Mount::EyeToHand { e_v_c: &e_v_c }
        } else {
            Mount::EyeInHand
        };
        let out = self
            .ibvs
            .control(&mut data.cdata, data.edata.estimate(), t, mount);
        data.rec.fill_estimate(data.edata.estimate());
        let out = out.map_err(|e| e.to_string())?;
        if let Status::TaskSwitched { .. } = out.status {
            data.stats.tasks_completed += 1;
        }
        Ok(out)
    }

    /// [`confirm::Confirmation`]'s verdict on frame `data.k` (its estimate in
    /// `data.rec`): the end of a run whose predictions met the stop rule and
    /// whose unmeasured features did not come back within the wait, with the
    /// unmeasured features counted, and those predicted inside the window.
    fn unconfirmed(&self, data: &mut SimulationData, out: &ControlOutput) -> Option<Ended> {
        let rec = &data.rec;
        let frame = data
            .confirm
            .update(&self.scenario.stop, data.k, out, &rec.measured)?;
        let (mut unmeasured, mut in_view) = (0, 0);
        for (s, &m) in rec.s.iter().zip(&rec.measured) {
            if !m {
                unmeasured += 1;
                // where the servo believes it is (its intrinsics model)
                if s.is_finite() && self.sensor.window.contains(&self.sensor.camera_model, s) {
                    in_view += 1;
                }
            }
        }
        Some(Ended::Unconfirmed {
            unmeasured,
            in_view,
            frame,
        })
    }

    /// The world's motion over `tau` under the law's twist or the predictive
    /// controller's plan (none once the law has finished); the joints at the
    /// start of the frame go to the record first.
    fn move_world(
        &self,
        data: &mut SimulationData,
        out: &ControlOutput,
        finished: bool,
        t: f64,
    ) -> Result<Motion, String> {
        let tau = self.scenario.period;
        // no allocation after the first frame: the buffer keeps its capacity
        data.rec.q.clear();
        data.rec.q.extend_from_slice(data.world.q());
        if finished {
            return Ok(Motion::Twist {
                c_v: Twist::zero(),
                tau,
            });
        }
        let SimulationData {
            world,
            edata,
            pdata,
            rec,
            horizons,
            k,
            ..
        } = data;
        let cmd = match (&self.predictive, pdata.as_mut()) {
            (Some(p), Some(d)) => {
                let s_star = self
                    .ibvs
                    .task(out.task_index)
                    .map_or(&[][..], |t| t.s_star.as_slice());
                let frame = MpcFrame {
                    c_m_o_model: edata.c_m_o_model(),
                    s_star,
                    s_current: &rec.s,
                    task: out.task_index,
                    ibvs_twist: &out.twist,
                };
                let cmd = p.command(d, world, &frame);
                if self.scenario.output.mpc_horizons.contains(k) && d.planned_now() {
                    horizons.push(p.horizon_log(d, *k, t, self.o_points.len()));
                }
                cmd
            }
            _ if matches!(world, World::EyeToHand { .. }) => Command::Effector(out.twist),
            _ => Command::Camera(out.twist),
        };
        world.step(&cmd, tau).map_err(|e| e.to_string())
    }

    /// The frame's statistics and the rest of its record (the truth and the
    /// estimate are in it already).
    fn record(&self, data: &mut SimulationData, frame: &FrameOutcome<'_>) {
        let FrameOutcome {
            t,
            c_m_o,
            out,
            report,
            applied,
            finished,
        } = *frame;
        data.rec.filter = match (self.estimator.filter(), data.edata.filter()) {
            (Some(f), Some(d)) => {
                let p = d.covariance();
                let ff = FilterFrame {
                    sigma_t: (p[(0, 0)] + p[(1, 1)] + p[(2, 2)]).sqrt(),
                    sigma_r: (p[(3, 3)] + p[(4, 4)] + p[(5, 5)]).sqrt(),
                    known: d.known_directions(f),
                    nees: d.nees(c_m_o).unwrap_or(f64::INFINITY),
                };
                data.stats.filter.frame(data.k, &ff, report.reinitialised);
                Some(ff)
            }
            _ => None,
        };
        let SimulationData {
            world,
            rec,
            logged,
            stats,
            k,
            ..
        } = data;
        stats.last_error = out.error_norm;
        stats.last_task = out.task_index;
        stats.frame(
            &self.sensor.camera,
            &rec.s,
            &rec.measured,
            &rec.s_true,
            report.pose_corrected,
        );
        rec.k = *k;
        rec.t = t;
        rec.c_v = held_twist(applied, self.scenario.period);
        rec.c_m_o = vec6(c_m_o);
        rec.err_norm = out.error_norm;
        rec.task = out.task_index;
        rec.pose_corrected = report.pose_corrected;
        rec.q_dot.clear();
        if finished {
            rec.q_dot.resize(rec.q.len(), 0.0);
        } else {
            rec.q_dot.extend_from_slice(world.q_dot());
        }
        *logged += 1;
    }

    /// `Estimator::predict` (4)(5) or (8) with the motion reported as
    /// applied (with the scenario's velocity noise); a refusal ends the run
    /// after this frame, which is logged.
    fn predict(&self, data: &mut SimulationData, applied: Motion) {
        let tau = self.scenario.period;
        let velocity_sigma = self.scenario.noise.velocity_sigma;
        let reported = if velocity_sigma > 0.0 {
            let c_v = noisy(&held_twist(&applied, tau), velocity_sigma, &mut data.rng);
            Motion::Twist { c_v, tau }
        } else {
            applied
        };
        if let Err(e) = self.estimator.predict(&mut data.edata, &reported) {
            // the frame was simulated and is logged; the next one cannot be
            data.ended = Some(Ended::Failed(e.to_string()));
            return;
        }
        data.k += 1;
    }

    fn check_data(&self, data: &SimulationData) -> Result<(), SimError> {
        if data.id == self.id {
            Ok(())
        } else {
            Err(SimError::ForeignData {
                simulation: self.name.clone(),
            })
        }
    }
}

/// The frame's sensor: the rendered one when the scenario asks for it.
fn sensor<'a>(
    rendered: &'a mut Option<RenderedSensor>,
    analytic: &'a mut AnalyticSensor,
) -> &'a mut dyn Sensor {
    match rendered.as_mut() {
        Some(r) => r,
        None => analytic,
    }
}

fn vec6(p: &Pose) -> [f64; 6] {
    let v = p.to_vector6();
    [v[0], v[1], v[2], v[3], v[4], v[5]]
}

/// The constant twist over `tau` that explains a motion: the twist itself, or
/// `log(c0Mc1) / tau` for a displacement (for the log and the velocity noise).
/// What one frame produced, for its record: the time, the true pose, the
/// law's output, the correction's report, the motion applied and whether the
/// run ends with this frame.
#[derive(Clone, Copy)]
struct FrameOutcome<'a> {
    t: f64,
    c_m_o: &'a Pose,
    out: &'a ControlOutput,
    report: &'a CorrectionReport,
    applied: &'a Motion,
    finished: bool,
}

fn held_twist(motion: &Motion, tau: f64) -> Twist {
    match motion {
        Motion::Twist { c_v, .. } => *c_v,
        Motion::Displacement { c0_m_c1 } => Twist::log(c0_m_c1).scaled(1.0 / tau),
    }
}

fn noisy(v: &Twist, sigma: f64, rng: &mut ChaCha8Rng) -> Twist {
    let mut x = v.to_vector6();
    for i in 0..6 {
        let d: f64 = StandardNormal.sample(rng);
        x[i] += sigma * d;
    }
    Twist::from_vector6(&x)
}
