//! The per-frame record of a run and its CSV form.
//!
//! Columns of `log.csv` (one row per frame; `i` runs over the features):
//! `k,t`, then for each feature `x{i},y{i}` (the value the control law used),
//! `meas{i}` (1 measured, 0 predicted), `xt{i},yt{i}` (true projection, also when
//! not visible), `Z{i}` (true depth), `Zm{i}` (model depth), then
//! `vx,vy,vz,wx,wy,wz` (camera twist in the camera frame, as applied),
//! `tx,ty,tz,tux,tuy,tuz` (true cMo), `err_norm` (`||s - s*||` as used by the law),
//! `task` (index of the running task), `pose_corrected` (1 when the pose model was
//! corrected this frame), then for an arm, for each joint `j` (base to tip),
//! `q{j}` (position at the start of the frame, rad or m) and `qd{j}` (the
//! velocity applied during the frame, after the URDF's velocity limits).

use serde::Serialize;
use std::io::Write;
use std::path::Path;
use vs_geom::{CameraIntrinsics, FeaturesRef, ImagePoint, ImageWindow, Twist};

/// One frame of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameRecord {
    /// Frame index, from 0.
    pub k: usize,
    /// Time, s.
    pub t: f64,
    /// Per feature, the value the control law used (normalized coordinates).
    pub s: Vec<ImagePoint>,
    /// Per feature, true when it was measured this frame (false: predicted).
    pub measured: Vec<bool>,
    /// Per feature, the true projection (also when not visible).
    pub s_true: Vec<ImagePoint>,
    /// Per feature, the true depth (m).
    pub z_true: Vec<f64>,
    /// Per feature, the model depth `Z_m` (m).
    pub z_model: Vec<f64>,
    /// The camera twist applied this frame, in the camera frame (for eye-to-hand,
    /// the equivalent camera twist of the target's motion).
    pub c_v: Twist,
    /// True `cMo` as `(t, theta u)`.
    pub c_m_o: [f64; 6],
    /// `||s - s*||` over the features the law used.
    pub err_norm: f64,
    /// Index of the task being servoed.
    pub task: usize,
    /// True when the pose model was corrected (eq (10)(11)) this frame.
    pub pose_corrected: bool,
    /// Joint positions at the start of the frame (empty without an arm).
    pub q: Vec<f64>,
    /// Joint velocities applied during the frame (empty without an arm).
    pub q_dot: Vec<f64>,
    /// The pose filter's state after this frame's correction (`None`
    /// without the filter correction).
    pub filter: Option<FilterFrame>,
}

/// What the pose filter knows after a frame's correction (the `sigma_t`,
/// `sigma_r`, `known`, `nees` columns of `log.csv`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterFrame {
    /// `sqrt(trace P_rho)`: the translational part of the covariance, m
    /// (object frame).
    pub sigma_t: f64,
    /// `sqrt(trace P_phi)`: the rotational part, rad.
    pub sigma_r: f64,
    /// The known directions, 0 to 6 (vs-predict's `FilterData::known_directions`).
    pub known: usize,
    /// The true pose's normalized estimation error squared `xi^T P^-1 xi`
    /// (chi-square with 6 dof when the filter is consistent).
    pub nees: f64,
}

impl FrameRecord {
    /// A record of `n` features and `joints` joints, zeroed (the joints'
    /// buffers empty, with their capacity), to be refilled in place every
    /// frame.
    pub fn new(n: usize, joints: usize) -> Self {
        Self {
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
            q: Vec::with_capacity(joints),
            q_dot: Vec::with_capacity(joints),
            filter: None,
        }
    }

    /// Copies the estimate the law used this frame (per feature the value,
    /// measured or predicted, `Z_m` and the flag) into `s`, `z_model` and
    /// `measured`: the frame's one copy of it, which the predictive
    /// controller, the statistics and the log read (features beyond the
    /// record's `n` are not copied).
    pub fn fill_estimate(&mut self, estimate: FeaturesRef<'_>) {
        for i in 0..self.s.len().min(estimate.len()) {
            let f = estimate.get(i);
            self.s[i] = f.s;
            self.z_model[i] = f.z;
            self.measured[i] = f.measured;
        }
    }
}

/// Everything a run produced, frame by frame, plus what the figures need.
#[derive(Clone, Debug, PartialEq)]
pub struct RunLog {
    /// Run name (the scenario file's stem).
    pub name: String,
    /// Camera intrinsics (to draw in pixels).
    pub camera: CameraIntrinsics,
    /// The artificially reduced field of view, when there is one.
    pub window: Option<ImageWindow>,
    /// Desired features of each task, normalized coordinates.
    pub s_star: Vec<Vec<ImagePoint>>,
    /// The frames.
    pub frames: Vec<FrameRecord>,
    /// Frame period, s.
    pub period: f64,
    /// The arm's joints, base to tip (empty without an arm): the `q{j}` and
    /// `qd{j}` columns.
    pub joint_names: Vec<String>,
    /// What hides features, as seen in the image (drawn in the image-plane
    /// figure): the occluders, and each sheet where the camera saw it when it
    /// began to hide.
    pub overlays: Vec<Overlay>,
    /// The predictive controller's planned feature trajectories at the
    /// frames `[output] mpc_horizons` asks for (empty otherwise).
    pub horizons: Vec<Horizon>,
}

/// The features a predictive controller planned at one frame, over its
/// prediction horizon (the pose model (8) integrated over the planned twists).
#[derive(Clone, Debug, PartialEq)]
pub struct Horizon {
    /// The frame it was planned at.
    pub k: usize,
    /// Its time, s.
    pub t: f64,
    /// Per horizon step `j = 1..=Np`, per feature, the predicted feature
    /// (normalized coordinates; NaN where the plan has none).
    pub steps: Vec<Vec<ImagePoint>>,
}

/// What an [`Overlay`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OverlayKind {
    /// An image-space occluder (`[[visibility.occluder]]`).
    Occluder,
    /// A sheet in the world (`[[visibility.sheet]]`), projected through the
    /// true camera pose at time [`Overlay::seen_at`].
    Sheet,
}

/// The outline in the image of something that hides features.
#[derive(Clone, Debug, PartialEq)]
pub struct Overlay {
    /// Occluder or sheet.
    pub kind: OverlayKind,
    /// When it starts hiding, s.
    pub t_start: f64,
    /// When it stops hiding, s (infinite: never).
    pub t_end: f64,
    /// The time of the camera pose it was projected with, s (a sheet moves
    /// in the image as the camera moves; an occluder does not).
    pub seen_at: f64,
    /// Its outline, normalized coordinates of the true camera, in order.
    pub outline: Vec<ImagePoint>,
}

impl RunLog {
    /// Number of features.
    pub fn n_features(&self) -> usize {
        self.s_star.first().map_or(0, Vec::len)
    }

    /// The CSV header (see the module docs); the filter's columns when the
    /// frames have them.
    pub fn header(&self) -> Vec<String> {
        let filter = self.frames.first().is_some_and(|f| f.filter.is_some());
        header(self.n_features(), self.joint_names.len(), filter)
    }

    /// Writes `log.csv` with the `csv` crate.
    pub fn write_csv<W: Write>(&self, w: W) -> Result<(), csv::Error> {
        let mut out = csv::Writer::from_writer(w);
        out.write_record(self.header())?;
        let mut row: Vec<String> = Vec::new();
        for f in &self.frames {
            frame_row(f, &mut row);
            out.write_record(&row)?;
        }
        out.flush()?;
        Ok(())
    }

    /// Writes `log.csv` into `dir`.
    pub fn write_csv_file(&self, dir: &Path) -> Result<(), crate::error::SimError> {
        let path = dir.join("log.csv");
        let file =
            std::fs::File::create(&path).map_err(|e| crate::error::SimError::write_io(&path, e))?;
        self.write_csv(std::io::BufWriter::new(file))
            .map_err(|e| crate::error::SimError::Output {
                path: path.clone(),
                reason: e.to_string(),
            })
    }
}

/// The CSV header of a log of `n` features and `joints` joints, with the
/// filter's columns `sigma_t, sigma_r, known, nees` at the end when `filter`
/// (see the module docs).
pub fn header(n: usize, joints: usize, filter: bool) -> Vec<String> {
    let mut h = vec!["k".to_string(), "t".to_string()];
    for i in 0..n {
        h.push(format!("x{i}"));
        h.push(format!("y{i}"));
        h.push(format!("meas{i}"));
        h.push(format!("xt{i}"));
        h.push(format!("yt{i}"));
        h.push(format!("Z{i}"));
        h.push(format!("Zm{i}"));
    }
    for c in [
        "vx", "vy", "vz", "wx", "wy", "wz", "tx", "ty", "tz", "tux", "tuy", "tuz",
    ] {
        h.push(c.to_string());
    }
    h.push("err_norm".to_string());
    h.push("task".to_string());
    h.push("pose_corrected".to_string());
    for j in 0..joints {
        h.push(format!("q{j}"));
    }
    for j in 0..joints {
        h.push(format!("qd{j}"));
    }
    if filter {
        for c in ["sigma_t", "sigma_r", "known", "nees"] {
            h.push(c.to_string());
        }
    }
    h
}

/// The CSV row of a frame (the columns of [`header`]) into `row`.
pub(crate) fn frame_row(f: &FrameRecord, row: &mut Vec<String>) {
    row.clear();
    row.push(f.k.to_string());
    row.push(fmt(f.t));
    for i in 0..f.s.len() {
        row.push(fmt(f.s[i].x));
        row.push(fmt(f.s[i].y));
        row.push(u8::from(f.measured[i]).to_string());
        row.push(fmt(f.s_true[i].x));
        row.push(fmt(f.s_true[i].y));
        row.push(fmt(f.z_true[i]));
        row.push(fmt(f.z_model[i]));
    }
    for v in f.c_v.to_vector6().iter().chain(f.c_m_o.iter()) {
        row.push(fmt(*v));
    }
    row.push(fmt(f.err_norm));
    row.push(f.task.to_string());
    row.push(u8::from(f.pose_corrected).to_string());
    for v in f.q.iter().chain(&f.q_dot) {
        row.push(fmt(*v));
    }
    if let Some(ff) = &f.filter {
        row.push(fmt(ff.sigma_t));
        row.push(fmt(ff.sigma_r));
        row.push(ff.known.to_string());
        row.push(fmt(ff.nees));
    }
}

/// Shortest round-trip representation of a float (Rust's `Display`).
fn fmt(v: f64) -> String {
    format!("{v}")
}

/// What the pose filter knew over a run (`summary.json`'s `filter`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FilterSummary {
    /// The first frame after whose correction all 6 directions were known
    /// (`None`: never).
    pub observable_at: Option<usize>,
    /// Fraction of the frames whose true pose was inside the filter's 99 %
    /// ellipsoid (NEES at most the chi-square quantile of 6 dof, 16.81).
    pub nees_inside_99: f64,
    /// Mean NEES over the frames (6 for a consistent filter).
    pub nees_mean: f64,
    /// Frames whose correction re-initialised the estimate from PnP.
    pub reinitialised_frames: usize,
}

/// The summary of one run (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunSummary {
    /// Run name.
    pub name: String,
    /// The estimator's scheme by its lossless name (vs-predict's
    /// `Scheme::name`, e.g. `pose_pred_recovery_corr`), the name a scenario's
    /// `[scheme]` and the Python bindings take back.
    pub scheme: String,
    /// Prediction scheme (`image`, `pose_exact`, `pose_euler`).
    pub prediction: String,
    /// Correction scheme (`image`, `image_pose`, `filter`).
    pub correction: String,
    /// Rig kind (`free_flying`, `eye_in_hand`, `eye_to_hand`).
    pub rig: String,
    /// True when every task converged and the real camera is on target
    /// ([`crate::record::outcome::RunOutcome::Converged`]).
    pub converged: bool,
    /// How the run ended.
    pub outcome: crate::record::outcome::RunOutcome,
    /// The outcome labels its scenario expects (`expect`; default
    /// `["converged"]`).
    pub expected: Vec<String>,
    /// Frames simulated.
    pub frames: usize,
    /// Final `||s - s*||` (normalized units) over the features used by the law.
    pub final_error: f64,
    /// Final `||s_true - s*||` over all features, against the truth; `None`
    /// (`null` in `summary.json`) when a true point ended at or behind the
    /// camera plane, where it has no projection.
    pub final_true_error: Option<f64>,
    /// Translation distance between the final and the desired camera/target pose, m.
    pub final_pose_error_m: f64,
    /// Rotation angle between the final and the desired pose, rad.
    pub final_pose_error_rad: f64,
    /// Largest prediction error over predicted features against the truth, px
    /// (`None` when no feature was ever predicted).
    pub max_prediction_error_px: Option<f64>,
    /// Root mean square of the prediction error over every predicted feature of
    /// every frame, against the truth, px (`None` when nothing was predicted).
    pub prediction_rmse_px: Option<f64>,
    /// Frames to convergence (the frame count when the run converged).
    pub frames_to_converge: Option<usize>,
    /// Largest `|Z_m - Z|` at the end, m.
    pub final_depth_error_m: f64,
    /// Frames in which at least one feature was predicted.
    pub predicted_frames: usize,
    /// Frames in which the pose model was corrected by (10)(11).
    pub pose_corrected_frames: usize,
    /// Number of tasks completed.
    pub tasks_completed: usize,
    /// Distinct features measured at least once over the run.
    pub features_seen: usize,
    /// The pose filter's account of the run (`None` without the filter
    /// correction; the key is then left out of `summary.json`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub filter: Option<FilterSummary>,
    /// The rendered measurement path's metrics (`None`: analytic path, and the
    /// key is then left out of `summary.json`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vision: Option<crate::record::vision_summary::VisionSummary>,
}

impl RunSummary {
    /// True when the run ended as its scenario expects: its outcome's label
    /// is one of [`Self::expected`].
    pub fn as_expected(&self) -> bool {
        let label = self.outcome.label();
        self.expected.iter().any(|e| e == label)
    }
}
