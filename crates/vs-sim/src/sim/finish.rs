//! The end of a run: the stop rule's verdict judged against the truth, the
//! summary, the log's header and what the sensors and the predictive
//! controller kept.

use crate::error::SimError;
use crate::record::log::{RunLog, RunSummary};
use crate::record::outcome::RunOutcome;
use crate::sim::data::{Ended, SimulationData};
use crate::sim::predictive::Predictive;
use crate::sim::world::World;
use crate::sim::{RunOutput, Simulation};
use vs_control::StopOutcome;
use vs_geom::ImagePoint;
use vs_predict::Prediction;

/// The run's final errors against the truth, in the last task.
struct FinalErrors {
    /// `||s_true - s*||` over every feature (none: a true point at or behind
    /// the camera has no projection).
    true_error: Option<f64>,
    /// Translation error of the camera, m.
    pose_m: f64,
    /// Rotation error of the camera, rad.
    pose_rad: f64,
}

impl Simulation {
    /// The outputs of the run `data` holds: its summary (the outcome judged
    /// against the truth), its log's header (without frames: [`Self::run`]
    /// and the caller's [`crate::record::sink::FrameSink`] keep those), the
    /// rendered path's metrics and sample image, the predictive controller's
    /// counters. A run not yet ended (the caller stopped stepping) is judged
    /// where it stands, with the outcome of a run cut by the iteration limit.
    ///
    /// # Errors
    ///
    /// [`SimError::ForeignData`] when `data` was made for another simulation.
    pub fn finish(&self, data: SimulationData) -> Result<RunOutput, SimError> {
        self.check_data(&data)?;
        let SimulationData {
            world,
            pdata,
            rec,
            logged,
            stats,
            rendered,
            overlays,
            horizons,
            ended,
            ..
        } = data;
        let ended = ended.unwrap_or(Ended::Stop(StopOutcome::IterationLimit));
        let errors = self.final_errors(&world, stats.last_task, &rec.s_true);
        let (vision, sample_image) = match rendered {
            Some(r) => {
                let (v, img) = r.finish();
                (Some(v), img)
            }
            None => (None, None),
        };
        let outcome = self.outcome(ended, &errors, &world);
        let converged = outcome.is_converged();
        let scheme = self.estimator.scheme();
        let summary = RunSummary {
            name: self.name.clone(),
            scheme: scheme.name(),
            prediction: match scheme.prediction {
                Prediction::Image => "image".to_string(),
                Prediction::Pose(vs_predict::PoseIntegrator::Exact) => "pose_exact".to_string(),
                Prediction::Pose(vs_predict::PoseIntegrator::Euler) => "pose_euler".to_string(),
            },
            correction: match scheme.correction {
                vs_predict::Correction::Image => "image",
                vs_predict::Correction::ImagePose { .. } => "image_pose",
                vs_predict::Correction::Filter => "filter",
            }
            .to_string(),
            rig: world.kind().to_string(),
            converged,
            outcome,
            expected: self.scenario.expected(),
            frames: logged,
            final_error: stats.last_error,
            final_true_error: errors.true_error,
            final_pose_error_m: errors.pose_m,
            final_pose_error_rad: errors.pose_rad,
            max_prediction_error_px: stats.max_prediction_error_px,
            prediction_rmse_px: (stats.predicted_features > 0).then(|| {
                (stats.sum_sq_prediction_error_px / stats.predicted_features as f64).sqrt()
            }),
            frames_to_converge: converged.then_some(logged),
            final_depth_error_m: stats.last_depth_error,
            predicted_frames: stats.predicted_frames,
            pose_corrected_frames: stats.pose_corrected_frames,
            tasks_completed: stats.tasks_completed,
            features_seen: stats.seen.iter().filter(|&&v| v).count(),
            filter: stats.filter.summary(),
            vision,
        };
        let log = RunLog {
            name: self.name.clone(),
            camera: self.sensor.camera,
            window: self.scenario.window().ok().flatten(),
            s_star: (0..self.ibvs.n_tasks())
                .filter_map(|i| self.ibvs.task(i).map(|t| t.s_star.clone()))
                .collect(),
            frames: Vec::new(),
            period: self.scenario.period,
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

    /// The true errors where the world stands, against task `last_task`'s
    /// goal (the last task when past it); `s_true` the last frame's true
    /// projections.
    fn final_errors(&self, world: &World, last_task: usize, s_true: &[ImagePoint]) -> FinalErrors {
        let task = last_task.min(self.desired.len() - 1);
        let (pose_m, pose_rad) = world.c_m_o().distance(&self.desired[task]);
        let s_star = self
            .ibvs
            .task(task)
            .map(|t| t.s_star.clone())
            .unwrap_or_default();
        // a true point at or behind the camera has no projection (NaN): then
        // the error against the truth is absent, not NaN
        let true_error = s_true.iter().all(ImagePoint::is_finite).then(|| {
            s_true
                .iter()
                .zip(&s_star)
                .map(|(a, b)| (a.x - b.x).powi(2) + (a.y - b.y).powi(2))
                .sum::<f64>()
                .sqrt()
        });
        FinalErrors {
            true_error,
            pose_m,
            pose_rad,
        }
    }

    /// Why the loop ended, judged against the truth: a convergence of the
    /// estimate is a [`RunOutcome::Converged`] only on target (`[stop]`'s
    /// tolerances).
    fn outcome(&self, ended: Ended, errors: &FinalErrors, world: &World) -> RunOutcome {
        match ended {
            Ended::Stop(StopOutcome::Converged) => {
                // no true error (a point behind the camera) is not on target
                let true_error = errors.true_error.unwrap_or(f64::NAN);
                if self
                    .scenario
                    .stop
                    .on_target(true_error, errors.pose_m, errors.pose_rad)
                {
                    RunOutcome::Converged
                } else {
                    RunOutcome::ConvergedOffTarget {
                        true_error: errors.true_error,
                        pose_error_m: errors.pose_m,
                        pose_error_rad: errors.pose_rad,
                    }
                }
            }
            Ended::Stop(StopOutcome::IterationLimit) => RunOutcome::IterationLimit,
            Ended::Stop(StopOutcome::Diverged) => RunOutcome::Diverged,
            Ended::Stop(StopOutcome::TooFewFeatures) => RunOutcome::TooFewFeatures,
            Ended::Failed(message) => RunOutcome::Failed { message },
            Ended::Unconfirmed {
                unmeasured,
                in_view,
                frame,
            } => RunOutcome::Unconfirmed {
                unmeasured,
                in_view,
                frame,
            },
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
        }
    }
}
