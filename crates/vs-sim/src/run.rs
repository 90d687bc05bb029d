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

use crate::error::SimError;
use crate::log::{FrameRecord, RunLog, RunSummary};
use crate::outcome::RunOutcome;
use crate::predictive::{MpcRunStats, Predictive, PredictiveData};
use crate::scenario::{ControlLaw, MeasurementMode, RigSpec, Scenario};
use crate::sensor::{AnalyticSensor, FrameTruth, Observation, Sensor};
use crate::sink::FrameSink;
use crate::vision::RenderedSensor;
use crate::world::{Command, World};
use nalgebra::Point3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use vs_control::{Ibvs, IbvsData, Mount, Status, StopOutcome, Task};
use vs_geom::{CameraIntrinsics, ImagePoint, Pose, Twist};
use vs_predict::{Estimator, EstimatorData, Measurements, Motion, Prediction};
use vs_robot::{BundledRobot, Chain, EyeInHand, EyeToHand, RigData, perturb_pose};

/// Seed offsets so that each use of the run's seed draws its own stream.
const SEED_CALIBRATION: u64 = 0x0C41_1B8A;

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

fn invalid(path: &Path, key: &str, reason: impl ToString) -> SimError {
    SimError::Invalid {
        path: path.to_path_buf(),
        key: key.to_string(),
        reason: reason.to_string(),
    }
}

/// Loads a robot's chain: a bundled robot (`ur5`, `panda`, `iiwa14`, `jaco2`,
/// compiled into vs-robot, no file read) or a URDF path relative to the
/// scenario's directory.
fn load_chain(robot: &str, scenario_path: &Path, base: &str, tip: &str) -> vs_robot::Result<Chain> {
    match BundledRobot::from_name(robot) {
        Some(b) => b.chain_between(base, tip),
        None => {
            let file = scenario_path
                .parent()
                .unwrap_or_else(|| Path::new("."))
                .join(robot);
            Chain::from_urdf_file(&file, base, tip)
        }
    }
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
        let estimator = Estimator::new(o_points.clone(), scenario.scheme)
            .map_err(|e| invalid(path, "scheme", e))?;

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
            self.run_with(&mut crate::sink::Discard)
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
    /// with [`RunOutcome::Failed`], not an error.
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
        let SimulationData {
            id: _,
            world,
            rng,
            edata,
            cdata,
            pdata,
            meas,
            s_true,
            z_true,
            s_used,
            z_used,
            measured,
            rec,
            logged,
            stats,
            analytic,
            rendered,
            overlays,
            sheet_seen,
            horizons,
            k,
            ended,
        } = data;
        let k_now = *k;
        let n = self.o_points.len();
        let tau = self.scenario.period;
        let cam = self.sensor.camera;
        let eye_to_hand = matches!(world, World::EyeToHand { .. });
        // the frame's sensor: the rendered one when the scenario asks for it
        let sensor: &mut dyn Sensor = match rendered.as_mut() {
            Some(r) => r,
            None => analytic,
        };
        let t = k_now as f64 * tau;
        let c_m_o = world.c_m_o();
        let w_m_c = world.w_m_c();
        // occluders and sheets for the image-plane figure: each sheet where
        // the camera saw it on the first frame it hid
        for (j, seen) in sheet_seen.iter_mut().enumerate() {
            if !*seen {
                if let Some(o) = self.sensor.sheet_overlay(j, t, &c_m_o, &w_m_c) {
                    overlays.push(o);
                    *seen = true;
                }
            }
        }
        let truth = FrameTruth {
            k: k_now,
            t,
            c_m_o: &c_m_o,
            w_m_c: &w_m_c,
            o_points: &self.o_points,
        };
        let mut observation = Observation {
            s_true,
            z_true,
            meas,
        };
        if let Err(e) = sensor.observe(&truth, edata.estimate(), rng, &mut observation) {
            *ended = Some(Ended::Failed(e));
            return Ok(None);
        }
        let report = match self.estimator.correct(edata, meas) {
            Ok(r) => r,
            Err(e) => {
                *ended = Some(Ended::Failed(e.to_string()));
                return Ok(None);
            }
        };
        sensor.after_correction(edata.estimate(), edata.c_m_o_model(), &self.o_points);
        let e_v_c;
        let mount = if eye_to_hand {
            e_v_c = world.e_v_c_model();
            Mount::EyeToHand { e_v_c: &e_v_c }
        } else {
            Mount::EyeInHand
        };
        let out = self.ibvs.control(cdata, edata.estimate(), t, mount);
        // the log's and the statistics' copy of what the law used
        for (i, f) in edata.estimate().iter().enumerate() {
            s_used[i] = f.s;
            z_used[i] = f.z;
            measured[i] = f.measured;
        }
        let out = match out {
            Ok(o) => o,
            Err(e) => {
                *ended = Some(Ended::Failed(e.to_string()));
                return Ok(None);
            }
        };
        if let Status::TaskSwitched { .. } = out.status {
            stats.tasks_completed += 1;
        }
        let finished = match out.status {
            Status::Finished(o) => Some(o),
            _ => None,
        };
        // the joints at the start of the frame (no allocation after the
        // first frame: the buffer keeps its capacity)
        rec.q.clear();
        rec.q.extend_from_slice(world.q());
        let applied = if finished.is_some() {
            Motion::Twist {
                c_v: Twist::zero(),
                tau,
            }
        } else {
            let cmd = match (&self.predictive, pdata.as_mut()) {
                (Some(p), Some(d)) => {
                    let s_star = self
                        .ibvs
                        .task(out.task_index)
                        .map_or(&[][..], |t| t.s_star.as_slice());
                    let c_m_o_model = edata.c_m_o_model();
                    let frame = crate::predictive::MpcFrame {
                        c_m_o_model,
                        s_star,
                        s_current: s_used,
                        task: out.task_index,
                        ibvs_twist: &out.twist,
                    };
                    let cmd = p.command(d, world, &frame);
                    if self.scenario.output.mpc_horizons.contains(&k_now) && d.planned_now() {
                        horizons.push(crate::log::Horizon {
                            k: k_now,
                            t,
                            steps: (1..=p.horizon())
                                .map(|j| {
                                    (0..n)
                                        .map(|i| {
                                            Predictive::planned_feature(d, j, i)
                                                .unwrap_or(ImagePoint::new(f64::NAN, f64::NAN))
                                        })
                                        .collect()
                                })
                                .collect(),
                        });
                    }
                    cmd
                }
                _ if eye_to_hand => Command::Effector(out.twist),
                _ => Command::Camera(out.twist),
            };
            match world.step(&cmd, tau) {
                Ok(v) => v,
                Err(e) => {
                    *ended = Some(Ended::Failed(e.to_string()));
                    return Ok(None);
                }
            }
        };
        stats.last_error = out.error_norm;
        stats.last_task = out.task_index;
        stats.frame(&cam, s_used, measured, s_true, report.pose_corrected);
        rec.k = k_now;
        rec.t = t;
        rec.s.copy_from_slice(s_used);
        rec.measured.copy_from_slice(measured);
        rec.s_true.copy_from_slice(s_true);
        rec.z_true.copy_from_slice(z_true);
        rec.z_model.copy_from_slice(z_used);
        rec.c_v = held_twist(&applied, tau);
        rec.c_m_o = vec6(&c_m_o);
        rec.err_norm = out.error_norm;
        rec.task = out.task_index;
        rec.pose_corrected = report.pose_corrected;
        rec.q_dot.clear();
        if finished.is_some() {
            rec.q_dot.resize(rec.q.len(), 0.0);
        } else {
            rec.q_dot.extend_from_slice(world.q_dot());
        }
        *logged += 1;
        // the joints are checked every frame, after they moved: a joint
        // outside its range ends the run there (not clamped: a clamp would
        // move the camera other than the law asked, silently)
        if let Some(v) = world.limit_violation() {
            *ended = Some(Ended::JointLimit(v));
            return Ok(Some(rec));
        }
        stats.last_depth_error = z_used
            .iter()
            .zip(z_true.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if let Some(o) = finished {
            if o == StopOutcome::Converged {
                stats.tasks_completed += 1;
            }
            *ended = Some(Ended::Stop(o));
            return Ok(Some(rec));
        }
        let velocity_sigma = self.scenario.noise.velocity_sigma;
        let reported = if velocity_sigma > 0.0 {
            let c_v = noisy(&held_twist(&applied, tau), velocity_sigma, rng);
            Motion::Twist { c_v, tau }
        } else {
            applied
        };
        if let Err(e) = self.estimator.predict(edata, &reported) {
            // the frame was simulated and is logged; the next one cannot be
            *ended = Some(Ended::Failed(e.to_string()));
            return Ok(Some(rec));
        }
        *k += 1;
        Ok(Some(rec))
    }

    /// The outputs of the run `data` holds: its summary (the outcome judged
    /// against the truth), its log's header (without frames: [`Self::run`]
    /// and the caller's [`FrameSink`] keep those), the rendered path's
    /// metrics and sample image, the predictive controller's counters. A run
    /// not yet ended (the caller stopped stepping) is judged where it stands,
    /// with the outcome of a run cut by the iteration limit.
    ///
    /// # Errors
    ///
    /// [`SimError::ForeignData`] when `data` was made for another simulation.
    pub fn finish(&self, data: SimulationData) -> Result<RunOutput, SimError> {
        self.check_data(&data)?;
        let SimulationData {
            world,
            pdata,
            s_true,
            logged,
            stats,
            rendered,
            overlays,
            horizons,
            ended,
            ..
        } = data;
        let tau = self.scenario.period;
        let cam = self.sensor.camera;
        let ended = ended.unwrap_or(Ended::Stop(StopOutcome::IterationLimit));
        let c_m_o = world.c_m_o();
        let task = stats.last_task.min(self.desired.len() - 1);
        let (dt, dr) = c_m_o.distance(&self.desired[task]);
        let s_star = self
            .ibvs
            .task(task)
            .map(|t| t.s_star.clone())
            .unwrap_or_default();
        // a true point at or behind the camera has no projection (NaN): then
        // the error against the truth is absent, not NaN
        let final_true_error = s_true.iter().all(ImagePoint::is_finite).then(|| {
            s_true
                .iter()
                .zip(&s_star)
                .map(|(a, b)| (a.x - b.x).powi(2) + (a.y - b.y).powi(2))
                .sum::<f64>()
                .sqrt()
        });
        let (vision, sample_image) = match rendered {
            Some(r) => {
                let (v, img) = r.finish();
                (Some(v), img)
            }
            None => (None, None),
        };
        let scheme = self.estimator.scheme();
        let outcome = match ended {
            Ended::Stop(StopOutcome::Converged) => {
                // no true error (a point behind the camera) is not on target
                let true_error = final_true_error.unwrap_or(f64::NAN);
                if self.scenario.stop.on_target(true_error, dt, dr) {
                    RunOutcome::Converged
                } else {
                    RunOutcome::ConvergedOffTarget {
                        true_error: final_true_error,
                        pose_error_m: dt,
                        pose_error_rad: dr,
                    }
                }
            }
            Ended::Stop(StopOutcome::IterationLimit) => RunOutcome::IterationLimit,
            Ended::Stop(StopOutcome::Diverged) => RunOutcome::Diverged,
            Ended::Stop(StopOutcome::TooFewFeatures) => RunOutcome::TooFewFeatures,
            Ended::Failed(message) => RunOutcome::Failed { message },
            Ended::JointLimit(v) => RunOutcome::JointLimit {
                joint: world
                    .joint_names()
                    .get(v.joint)
                    .cloned()
                    .unwrap_or_else(|| format!("joint {}", v.joint)),
                position: v.q,
                lower: v.lower,
                upper: v.upper,
            },
        };
        let converged = outcome.is_converged();
        let summary = RunSummary {
            name: self.name.clone(),
            prediction: match scheme.prediction {
                Prediction::Image => "image".to_string(),
                Prediction::Pose(vs_predict::PoseIntegrator::Exact) => "pose_exact".to_string(),
                Prediction::Pose(vs_predict::PoseIntegrator::Euler) => "pose_euler".to_string(),
            },
            correction: if scheme.correction.corrects_pose() {
                "image_pose".to_string()
            } else {
                "image".to_string()
            },
            rig: world.kind().to_string(),
            converged,
            outcome,
            frames: logged,
            final_error: stats.last_error,
            final_true_error,
            final_pose_error_m: dt,
            final_pose_error_rad: dr,
            max_prediction_error_px: stats.max_prediction_error_px,
            prediction_rmse_px: (stats.predicted_features > 0).then(|| {
                (stats.sum_sq_prediction_error_px / stats.predicted_features as f64).sqrt()
            }),
            frames_to_converge: converged.then_some(logged),
            final_depth_error_m: stats.last_depth_error,
            predicted_frames: stats.predicted_frames,
            pose_corrected_frames: stats.pose_corrected_frames,
            tasks_completed: stats.tasks_completed,
            vision,
        };
        let log = RunLog {
            name: self.name.clone(),
            camera: cam,
            window: self.scenario.window().ok().flatten(),
            s_star: (0..self.ibvs.n_tasks())
                .filter_map(|i| self.ibvs.task(i).map(|t| t.s_star.clone()))
                .collect(),
            frames: Vec::new(),
            period: tau,
            joint_names: world.joint_names().to_vec(),
            overlays,
            horizons,
        };
        let mpc = pdata.as_ref().map(Predictive::stats);
        Ok(RunOutput {
            mpc,
            log,
            summary,
            sample_image,
        })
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

/// The state of one run of a [`Simulation`] (its model: the scenario
/// built): the true world, the estimator's, the law's and the predictive
/// controller's data, the sensor's state, the frame being recorded and the
/// running statistics. Made by [`SimulationData::new`], advanced by
/// [`Simulation::step`], read out by [`Simulation::finish`]; sized once,
/// refilled in place every frame.
#[derive(Debug)]
pub struct SimulationData {
    /// The simulation it belongs to.
    id: u64,
    world: World,
    rng: ChaCha8Rng,
    edata: EstimatorData,
    cdata: IbvsData,
    pdata: Option<PredictiveData>,
    meas: Measurements,
    s_true: Vec<ImagePoint>,
    z_true: Vec<f64>,
    s_used: Vec<ImagePoint>,
    z_used: Vec<f64>,
    measured: Vec<bool>,
    /// The frame handed out, sized once and refilled in place.
    rec: FrameRecord,
    logged: usize,
    stats: Stats,
    analytic: AnalyticSensor,
    rendered: Option<RenderedSensor>,
    overlays: Vec<crate::log::Overlay>,
    sheet_seen: Vec<bool>,
    /// The predictive controller's plans asked for by `[output] mpc_horizons`.
    horizons: Vec<crate::log::Horizon>,
    /// The next frame's index.
    k: usize,
    /// Why the run ended, once it has.
    ended: Option<Ended>,
}

impl SimulationData {
    /// A fresh run of `sim`: the world at its initial pose, the estimator at
    /// the initial model, the noise stream at the scenario's seed.
    ///
    /// # Errors
    ///
    /// The estimator refusing the initial model (a model point at or behind
    /// the camera), or the predictive controller's workspace.
    pub fn new(sim: &Simulation) -> Result<Self, SimError> {
        let n = sim.o_points.len();
        Ok(Self {
            id: sim.id,
            world: sim.world.clone(),
            rng: ChaCha8Rng::seed_from_u64(sim.scenario.noise.seed),
            edata: EstimatorData::new(&sim.estimator, &sim.c_m_o_model0)?,
            cdata: IbvsData::new(&sim.ibvs),
            pdata: match &sim.predictive {
                Some(p) => Some(p.data()?),
                None => None,
            },
            meas: Measurements::new(n),
            s_true: vec![ImagePoint::default(); n],
            z_true: vec![0.0; n],
            s_used: vec![ImagePoint::default(); n],
            z_used: vec![0.0; n],
            measured: vec![false; n],
            rec: FrameRecord {
                k: 0,
                t: 0.0,
                s: vec![ImagePoint::default(); n],
                measured: vec![false; n],
                s_true: vec![ImagePoint::default(); n],
                z_true: vec![0.0; n],
                z_model: vec![0.0; n],
                c_v: Twist::zero(),
                c_m_o: [0.0; 6],
                err_norm: 0.0,
                task: 0,
                pose_corrected: false,
                q: Vec::with_capacity(sim.world.q().len()),
                q_dot: Vec::with_capacity(sim.world.q().len()),
            },
            logged: 0,
            stats: Stats::default(),
            analytic: sim.sensor.clone(),
            rendered: sim.rendered.clone(),
            overlays: sim.sensor.occluder_overlays(),
            sheet_seen: vec![false; sim.sensor.n_sheets()],
            horizons: Vec::new(),
            k: 0,
            ended: None,
        })
    }

    /// Whether the run has ended ([`Simulation::step`] returns `None`).
    pub fn is_finished(&self) -> bool {
        self.ended.is_some()
    }

    /// Frames simulated and handed out so far.
    pub fn frames(&self) -> usize {
        self.logged
    }
}

/// Running statistics of a run (kept also when frames are not recorded).
#[derive(Debug, Default)]
struct Stats {
    max_prediction_error_px: Option<f64>,
    sum_sq_prediction_error_px: f64,
    predicted_features: usize,
    predicted_frames: usize,
    pose_corrected_frames: usize,
    last_error: f64,
    last_depth_error: f64,
    last_task: usize,
    tasks_completed: usize,
}

impl Stats {
    fn frame(
        &mut self,
        cam: &CameraIntrinsics,
        s: &[ImagePoint],
        measured: &[bool],
        s_true: &[ImagePoint],
        pose_corrected: bool,
    ) {
        let mut any = false;
        for i in 0..s.len() {
            if measured[i] || !s_true[i].is_finite() {
                any |= !measured[i];
                continue;
            }
            any = true;
            let du = cam.px * (s[i].x - s_true[i].x);
            let dv = cam.py * (s[i].y - s_true[i].y);
            let e = du.hypot(dv);
            self.sum_sq_prediction_error_px += e * e;
            self.predicted_features += 1;
            self.max_prediction_error_px =
                Some(self.max_prediction_error_px.map_or(e, |m| m.max(e)));
        }
        if any {
            self.predicted_frames += 1;
        }
        if pose_corrected {
            self.pose_corrected_frames += 1;
        }
    }
}

/// Why the loop ended, before the truth is consulted.
#[derive(Debug)]
enum Ended {
    /// The law's stop rule.
    Stop(StopOutcome),
    /// A step returned an error.
    Failed(String),
    /// A joint left its limits.
    JointLimit(vs_robot::LimitViolation),
}

fn vec6(p: &Pose) -> [f64; 6] {
    let v = p.to_vector6();
    [v[0], v[1], v[2], v[3], v[4], v[5]]
}

/// The constant twist over `tau` that explains a motion: the twist itself, or
/// `log(c0Mc1) / tau` for a displacement (for the log and the velocity noise).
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

/// Places the world from the scenario: the free camera at the origin and the
/// target at `c_m_o0`; the arm at `q0` with the target (eye-in-hand) or the
/// camera (eye-to-hand) placed so that the target is at `c_m_o0`.
fn build_world(scn: &Scenario, path: &Path, c_m_o0: &Pose, seed: u64) -> Result<World, SimError> {
    let cal = &scn.calibration;
    let load = |robot: &str, base: &str, tip: &str| -> Result<Chain, SimError> {
        load_chain(robot, path, base, tip).map_err(|e| invalid(path, "rig.robot", e))
    };
    match &scn.rig {
        RigSpec::FreeFlying => Ok(World::FreeFlying {
            w_m_c: Pose::identity(),
            w_m_o: *c_m_o0,
        }),
        RigSpec::EyeInHand {
            robot,
            base_link,
            tip_link,
            q0,
            e_m_c,
        } => {
            let chain = load(robot, base_link, tip_link)?;
            let e_m_c = Pose::from_vector6(e_m_c).map_err(|e| invalid(path, "rig.e_m_c", e))?;
            let e_m_c_model = perturb_pose(
                &e_m_c,
                cal.e_m_c.translation,
                cal.e_m_c.rotation,
                seed ^ SEED_CALIBRATION,
            )
            .map_err(|e| invalid(path, "calibration.e_m_c", e))?;
            let truth = EyeInHand::new(chain.clone(), e_m_c);
            let model = EyeInHand::new(chain.clone(), e_m_c_model);
            let mut data = RigData::new(&chain);
            let b_m_c = truth
                .b_m_c(&mut data, q0)
                .map_err(|e| invalid(path, "rig.q0", e))?;
            Ok(World::EyeInHand {
                truth: Box::new(truth),
                model: Box::new(model),
                data: Box::new(data),
                q: q0.clone(),
                q_dot: vec![0.0; q0.len()],
                b_m_e: b_m_c * e_m_c.inverse(),
                b_m_o: b_m_c * *c_m_o0,
            })
        }
        RigSpec::EyeToHand {
            robot,
            base_link,
            tip_link,
            q0,
            e_m_o,
        } => {
            let chain = load(robot, base_link, tip_link)?;
            let e_m_o = Pose::from_vector6(e_m_o).map_err(|e| invalid(path, "rig.e_m_o", e))?;
            let mut data = RigData::new(&chain);
            let b_m_e = chain
                .forward_kinematics(&mut data.chain, q0)
                .map_err(|e| invalid(path, "rig.q0", e))?;
            let b_m_c = b_m_e * e_m_o * c_m_o0.inverse();
            let e_m_o_model = perturb_pose(
                &e_m_o,
                cal.e_m_o.translation,
                cal.e_m_o.rotation,
                seed ^ SEED_CALIBRATION,
            )
            .map_err(|e| invalid(path, "calibration.e_m_o", e))?;
            let b_m_c_model = perturb_pose(
                &b_m_c,
                cal.b_m_c.translation,
                cal.b_m_c.rotation,
                (seed ^ SEED_CALIBRATION).wrapping_add(1),
            )
            .map_err(|e| invalid(path, "calibration.b_m_c", e))?;
            let truth = EyeToHand::new(chain.clone(), b_m_c, e_m_o);
            let model = EyeToHand::new(chain, b_m_c_model, e_m_o_model);
            Ok(World::EyeToHand {
                truth: Box::new(truth),
                model: Box::new(model),
                data: Box::new(data),
                q: q0.clone(),
                q_dot: vec![0.0; q0.len()],
                b_m_e,
            })
        }
    }
}
