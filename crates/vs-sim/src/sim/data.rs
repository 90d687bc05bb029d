//! One run's state ([`SimulationData`]): the true world, the estimator's,
//! the law's and the predictive controller's data, the sensors, the frame
//! being recorded and the running statistics.

use crate::error::SimError;
use crate::record::log::{FrameRecord, Horizon, Overlay};
use crate::sim::Simulation;
use crate::sim::confirm::Confirmation;
use crate::sim::predictive::PredictiveData;
use crate::sim::sensor::analytic::AnalyticSensor;
use crate::sim::sensor::rendered::RenderedSensor;
use crate::sim::world::World;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use vs_control::{IbvsData, StopOutcome};
use vs_geom::{CameraIntrinsics, ImagePoint};
use vs_predict::{EstimatorData, Measurements};

/// The state of one run of a [`Simulation`] (its model: the scenario
/// built): the true world, the estimator's, the law's and the predictive
/// controller's data, the sensor's state, the frame being recorded and the
/// running statistics. Made by [`SimulationData::new`], advanced by
/// [`Simulation::step`], read out by [`Simulation::finish`]; sized once,
/// refilled in place every frame.
#[derive(Debug)]
pub struct SimulationData {
    /// The simulation it belongs to.
    pub(super) id: u64,
    pub(super) world: World,
    pub(super) rng: ChaCha8Rng,
    pub(super) edata: EstimatorData,
    pub(super) cdata: IbvsData,
    pub(super) pdata: Option<PredictiveData>,
    pub(super) meas: Measurements,
    /// The frame handed out, sized once and refilled in place: the one copy
    /// of the frame's truth (the sensor writes it) and of the estimate the
    /// law used ([`FrameRecord::fill_estimate`]).
    pub(super) rec: FrameRecord,
    pub(super) logged: usize,
    pub(super) stats: Stats,
    pub(super) analytic: AnalyticSensor,
    pub(super) rendered: Option<RenderedSensor>,
    pub(super) overlays: Vec<Overlay>,
    pub(super) sheet_seen: Vec<bool>,
    /// The predictive controller's plans asked for by `[output] mpc_horizons`.
    pub(super) horizons: Vec<Horizon>,
    /// The default stop rule's count of frames converged on predictions.
    pub(super) confirm: Confirmation,
    /// The next frame's index.
    pub(super) k: usize,
    /// Why the run ended, once it has.
    pub(super) ended: Option<Ended>,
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
            rec: FrameRecord::new(n, sim.world.q().len()),
            logged: 0,
            stats: Stats {
                seen: vec![false; n],
                ..Stats::default()
            },
            analytic: sim.sensor.clone(),
            rendered: sim.rendered.clone(),
            overlays: sim.sensor.occluder_overlays(),
            sheet_seen: vec![false; sim.sensor.n_sheets()],
            horizons: Vec::new(),
            confirm: Confirmation::default(),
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

    /// The estimator's state: between two frames, the pose model and the
    /// features predicted for the next frame ((4)(5) or (8)), which that
    /// frame's correction starts from.
    pub fn estimator_data(&self) -> &EstimatorData {
        &self.edata
    }
}

/// Running statistics of a run (kept also when frames are not recorded).
#[derive(Debug, Default)]
pub(super) struct Stats {
    pub(super) max_prediction_error_px: Option<f64>,
    pub(super) sum_sq_prediction_error_px: f64,
    pub(super) predicted_features: usize,
    pub(super) predicted_frames: usize,
    pub(super) pose_corrected_frames: usize,
    pub(super) last_error: f64,
    pub(super) last_depth_error: f64,
    pub(super) last_task: usize,
    pub(super) tasks_completed: usize,
    /// Per feature, whether it was measured at least once.
    pub(super) seen: Vec<bool>,
    /// The pose filter's frames (with the filter correction).
    pub(super) filter: FilterStats,
}

/// What the pose filter knew, frame by frame (summed).
#[derive(Debug, Default)]
pub(super) struct FilterStats {
    pub(super) frames: usize,
    pub(super) observable_at: Option<usize>,
    pub(super) nees_inside_99: usize,
    pub(super) nees_sum: f64,
    pub(super) reinitialised: usize,
}

/// The chi-square quantile of 6 dof at 0.99: the 99 % ellipsoid of the
/// filter's error.
pub(super) const NEES_99: f64 = 16.811_893_829_770_93;

impl FilterStats {
    pub(super) fn frame(&mut self, k: usize, f: &crate::record::log::FilterFrame, reinit: bool) {
        self.frames += 1;
        if f.known == 6 && self.observable_at.is_none() {
            self.observable_at = Some(k);
        }
        if f.nees <= NEES_99 {
            self.nees_inside_99 += 1;
        }
        // an infinite NEES (a covariance that cannot be factored) is outside
        // and kept out of the mean
        if f.nees.is_finite() {
            self.nees_sum += f.nees;
        }
        self.reinitialised += usize::from(reinit);
    }

    pub(super) fn summary(&self) -> Option<crate::record::log::FilterSummary> {
        (self.frames > 0).then(|| crate::record::log::FilterSummary {
            observable_at: self.observable_at,
            nees_inside_99: self.nees_inside_99 as f64 / self.frames as f64,
            nees_mean: self.nees_sum / self.frames as f64,
            reinitialised_frames: self.reinitialised,
        })
    }
}

impl Stats {
    pub(super) fn frame(
        &mut self,
        cam: &CameraIntrinsics,
        s: &[ImagePoint],
        measured: &[bool],
        s_true: &[ImagePoint],
        pose_corrected: bool,
    ) {
        let mut any = false;
        for (seen, &m) in self.seen.iter_mut().zip(measured) {
            *seen |= m;
        }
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
pub(super) enum Ended {
    /// The law's stop rule.
    Stop(StopOutcome),
    /// A step returned an error.
    Failed(String),
    /// A joint left its limits.
    JointLimit(vs_robot::LimitViolation),
    /// The predictions met the stop rule and the unmeasured features did not
    /// come back ([`crate::record::outcome::RunOutcome::Unconfirmed`]).
    Unconfirmed {
        /// Features unmeasured on the last frame.
        unmeasured: usize,
        /// Of those, the ones predicted inside the window.
        in_view: usize,
        /// The frame at which the predictions met the rule.
        frame: usize,
    },
}
