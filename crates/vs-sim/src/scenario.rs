//! Scenario files (TOML): the rig, the target, the tasks, visibility, noise,
//! calibration errors, the estimator scheme and the control law.
//!
//! The format is documented in `docs/scenarios.md`; unknown keys are refused
//! everywhere, and errors name the file, the line and the key.

use crate::error::SimError;
use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use vs_control::{IbvsConfig, StopRule};
use vs_geom::{CameraIntrinsics, ImageWindow};
use vs_predict::Scheme;

/// A scenario, as read from its file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Run name; default: the file's stem.
    #[serde(default)]
    pub name: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
    /// Frame period tau, s (> 0). Default 0.04.
    #[serde(default = "default_period")]
    pub period: f64,
    /// Camera intrinsics. Default 640 x 480, px = py = 800, centred principal point.
    #[serde(default)]
    pub camera: CameraIntrinsics,
    /// The target and its initial true and model poses.
    pub target: TargetSpec,
    /// The tasks, servoed in order (`[[task]]`); at least one.
    #[serde(rename = "task")]
    pub tasks: Vec<TaskSpec>,
    /// The rig.
    #[serde(default, deserialize_with = "rig_spec")]
    pub rig: RigSpec,
    /// Prediction and correction (vs-predict's `Scheme`).
    pub scheme: Scheme,
    /// The control law: `law` (the IBVS law, or the predictive controller)
    /// and vs-control's `IbvsConfig` (the law (14)(15), the stop rule's
    /// error and the MPC's fallback); its `camera` and `weight_window` are
    /// set from this file's `camera` and visibility window unless given.
    #[serde(default)]
    pub control: ControlSpec,
    /// The predictive controller's options (`[mpc]`, vs-mpc's `MpcConfig`),
    /// used when `control.law = "mpc"`; absent: its defaults.
    #[serde(default)]
    pub mpc: Option<vs_mpc::MpcConfig>,
    /// Stop and task-switching rule, and the truth tolerances of a convergence.
    #[serde(default)]
    pub stop: StopSpec,
    /// What the camera sees.
    #[serde(default)]
    pub visibility: VisibilitySpec,
    /// Measurement and velocity noise.
    #[serde(default)]
    pub noise: NoiseSpec,
    /// Calibration errors of the controller's and predictor's models.
    #[serde(default)]
    pub calibration: CalibrationSpec,
    /// How the features are measured (`[measurement]`): the analytic labelled
    /// path (default), or rendered images, dot detection and tracking.
    #[serde(default)]
    pub measurement: MeasurementSpec,
    /// What the run's outputs show beyond the defaults (`[output]`).
    #[serde(default)]
    pub output: OutputSpec,
}

/// `[output]`: what the run's outputs show beyond the defaults.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// The frames `k` at which the predictive controller's planned feature
    /// trajectories (its `Np` predicted steps) are drawn in the image-plane
    /// figure, e.g. `mpc_horizons = [0, 25, 50]`. Only with
    /// `[control] law = "mpc"`; a frame the run does not reach, or on which
    /// the controller fell back, draws nothing. Default: none.
    #[serde(default)]
    pub mpc_horizons: Vec<usize>,
}

fn default_period() -> f64 {
    0.04
}

/// `P(X < x)` for `X` chi-square with `2 k` degrees of freedom (`k >= 1`):
/// `P(Poisson(x / 2) >= k)`, summed from the tail in log space so that small
/// probabilities keep their digits (`1 - P(Poisson <= k - 1)` would cancel).
pub(crate) fn chi_square_below(x: f64, k: usize) -> f64 {
    if !(x > 0.0) {
        return 0.0;
    }
    let lambda = x / 2.0;
    let ln_lambda = lambda.ln();
    // ln(e^-lambda lambda^j / j!) for j = k
    let mut ln_term = -lambda;
    for j in 1..=k {
        ln_term += ln_lambda - (j as f64).ln();
    }
    let mut sum = 0.0;
    let mut j = k;
    loop {
        let term = ln_term.exp();
        sum += term;
        j += 1;
        ln_term += ln_lambda - (j as f64).ln();
        // past the mode the terms fall geometrically: stop when negligible
        if (j as f64 > lambda && (term < 1e-17 * sum || term < f64::MIN_POSITIVE))
            || j > k + 100_000
        {
            break;
        }
    }
    sum.min(1.0)
}

/// Which controller drives the rig (`[control] law`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlLaw {
    /// The IBVS law (14) (eye-to-hand (15)): vs-control.
    #[default]
    Ibvs,
    /// The visibility-constrained predictive controller of vs-mpc on the
    /// estimator's pose model, with the IBVS law as its fallback; needs a
    /// scheme with pose prediction.
    Mpc,
}

/// The `[control]` table: `law` and the keys of vs-control's `IbvsConfig`
/// (unknown keys are refused by the latter).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct ControlSpec {
    /// The controller. Default `ibvs`.
    #[serde(default)]
    pub law: ControlLaw,
    /// The IBVS law's parameters.
    #[serde(flatten)]
    pub ibvs: IbvsConfig,
}

/// The `[stop]` table: the law's stop and task-switching rule (its first four
/// keys, vs-control's rule) and the tolerances against the truth that tell a
/// convergence of the real camera from a convergence of the estimate alone
/// ([`crate::RunOutcome::ConvergedOffTarget`]).
///
/// The default tolerances (1e-2 normalized, 1 cm, 0.02 rad) sit between what
/// noise and calibration errors leave and what a wrong model gives: pixel noise
/// of sigma px moves the true features by about `sqrt(2 N) sigma / px` (3.5e-4
/// for 4 points, 0.1 px, px = 800) and a 1 % focal error the depth by 1 %
/// (5 mm at 0.5 m), while a pose model gone wrong leaves the camera decimetres
/// to metres away.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StopSpec {
    /// Convergence threshold on `||s - s*||_2` of the values the law uses
    /// (normalized, > 0). Default 1e-5.
    pub eps: f64,
    /// Consecutive frames below `eps` needed (>= 1). Default 5.
    pub frames: usize,
    /// Frames of the whole sequence at most (>= 1). Default 10000.
    pub max_iterations: usize,
    /// `||s - s*||` above this ends the run as diverged (> `eps`; infinity
    /// disables it). Default 10.
    pub diverge_above: f64,
    /// Largest true `||s_true - s*||` (normalized, over every feature) of a
    /// convergence (> 0; infinity disables the check). Default 1e-2.
    pub true_error: f64,
    /// Largest true translation error of a convergence, m (> 0). Default 0.01.
    pub pose_m: f64,
    /// Largest true rotation error of a convergence, rad (> 0). Default 0.02.
    pub pose_rad: f64,
    /// When true, only frames whose features are all measured count towards
    /// convergence (vs-control's `StopRule::require_measured`): no convergence
    /// on predicted features. Default false. (Not written when false, so that
    /// the hash of a definition that leaves it out does not change.)
    #[serde(skip_serializing_if = "core::ops::Not::not")]
    pub require_measured: bool,
}

impl Default for StopSpec {
    fn default() -> Self {
        let rule = StopRule::default();
        Self {
            eps: rule.eps,
            frames: rule.frames,
            max_iterations: rule.max_iterations,
            diverge_above: rule.diverge_above,
            true_error: 1e-2,
            pose_m: 0.01,
            pose_rad: 0.02,
            require_measured: rule.require_measured,
        }
    }
}

impl StopSpec {
    /// The law's stop rule (the first four keys and `require_measured`).
    pub fn rule(&self) -> StopRule {
        StopRule {
            eps: self.eps,
            frames: self.frames,
            max_iterations: self.max_iterations,
            diverge_above: self.diverge_above,
            require_measured: self.require_measured,
        }
    }

    /// True when the true errors are within the tolerances (a NaN error is not).
    pub fn on_target(&self, true_error: f64, pose_m: f64, pose_rad: f64) -> bool {
        true_error <= self.true_error && pose_m <= self.pose_m && pose_rad <= self.pose_rad
    }

    fn validate(&self, path: &Path) -> Result<(), SimError> {
        self.rule().validate().map_err(|e| SimError::Invalid {
            path: path.to_path_buf(),
            key: "stop".to_string(),
            reason: e.to_string(),
        })?;
        for (key, v) in [
            ("stop.true_error", self.true_error),
            ("stop.pose_m", self.pose_m),
            ("stop.pose_rad", self.pose_rad),
        ] {
            if !(v > 0.0) {
                return Err(SimError::Invalid {
                    path: path.to_path_buf(),
                    key: key.to_string(),
                    reason: format!("{v} (must be > 0; infinity disables the check)"),
                });
            }
        }
        Ok(())
    }
}

/// The target: its points in the object frame and its initial poses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Object points `oP_i`, m (at least 1; 3 or more for the pose correction).
    #[serde(deserialize_with = "crate::exact::vec_of")]
    pub points: Vec<[f64; 3]>,
    /// True initial pose `x(t0)` = cMo as `(t, theta u)`.
    #[serde(deserialize_with = "crate::exact::array")]
    pub c_m_o: [f64; 6],
    /// Initial model `x_m(t0)` = cMo_m as `(t, theta u)`.
    #[serde(deserialize_with = "crate::exact::array")]
    pub model_c_m_o: [f64; 6],
}

impl TargetSpec {
    /// The points as nalgebra points.
    pub fn o_points(&self) -> Vec<Point3<f64>> {
        self.points
            .iter()
            .map(|p| Point3::new(p[0], p[1], p[2]))
            .collect()
    }
}

/// One task: the desired pose of the target in the camera frame; the desired
/// features `s*` and depths `Z*` are its projection.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// Desired cMo as `(t, theta u)`.
    #[serde(deserialize_with = "crate::exact::array")]
    pub desired_c_m_o: [f64; 6],
}

/// The robot (or none) carrying the camera or the target.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RigSpec {
    /// A free-flying camera that moves exactly as commanded, as ViSP's
    /// `vpSimulatorCamera`: `wMc <- wMc exp(tau v)`, the twist saturated by one
    /// factor (1 m/s, pi/2 rad/s per axis).
    #[default]
    FreeFlying,
    /// A camera on the arm's tip.
    EyeInHand {
        /// URDF: a bundled name (`ur5`, `panda`, `iiwa14`, `jaco2`) or a path
        /// relative to the scenario file.
        robot: String,
        /// Base link of the chain.
        base_link: String,
        /// Tip link of the chain (the effector E).
        tip_link: String,
        /// Initial joint positions.
        q0: Vec<f64>,
        /// Hand-eye calibration eMc as `(t, theta u)`.
        #[serde(deserialize_with = "crate::exact::array")]
        e_m_c: [f64; 6],
    },
    /// A static camera watching a target carried by the arm.
    EyeToHand {
        /// URDF (see `EyeInHand::robot`).
        robot: String,
        /// Base link.
        base_link: String,
        /// Tip link (the effector E).
        tip_link: String,
        /// Initial joint positions.
        q0: Vec<f64>,
        /// Target on the effector, eMo as `(t, theta u)`. The static camera bMc is
        /// placed so that the target is at `target.c_m_o` at `q0`.
        #[serde(deserialize_with = "crate::exact::array")]
        e_m_o: [f64; 6],
    },
}

/// Reads `[rig]`, refusing keys that its `kind` does not take: serde accepts
/// (and ignores) them beside a unit variant such as `free_flying`.
fn rig_spec<'de, D: serde::Deserializer<'de>>(d: D) -> Result<RigSpec, D::Error> {
    use serde::de::Error as _;
    let table = toml::Table::deserialize(d)?;
    if table.get("kind").and_then(toml::Value::as_str) == Some("free_flying") {
        if let Some(extra) = table.keys().find(|k| k.as_str() != "kind") {
            return Err(D::Error::custom(format!(
                "`kind = \"free_flying\"` takes no other key, found `{extra}` (an arm needs \
                 `kind = \"eye_in_hand\"` or `\"eye_to_hand\"`)"
            )));
        }
    }
    RigSpec::deserialize(toml::Value::Table(table)).map_err(D::Error::custom)
}

impl RigSpec {
    /// `free_flying`, `eye_in_hand` or `eye_to_hand`.
    pub fn kind(&self) -> &'static str {
        match self {
            RigSpec::FreeFlying => "free_flying",
            RigSpec::EyeInHand { .. } => "eye_in_hand",
            RigSpec::EyeToHand { .. } => "eye_to_hand",
        }
    }
}

/// What hides the features.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VisibilitySpec {
    /// The artificially reduced field of view, pixels.
    #[serde(default)]
    pub window: Option<ImageWindow>,
    /// The same, as half-sizes `[hx, hy]` in normalized coordinates around the
    /// principal point (exclusive with `window`).
    #[serde(default)]
    #[serde(deserialize_with = "crate::exact::opt_array")]
    pub window_normalized: Option<[f64; 2]>,
    /// Image-space occluders over time intervals (`[[visibility.occluder]]`).
    #[serde(default, rename = "occluder")]
    pub occluders: Vec<OccluderSpec>,
    /// A planar rectangular sheet fixed in the world that hides the points
    /// behind it (`[[visibility.sheet]]`).
    #[serde(default, rename = "sheet")]
    pub sheets: Vec<SheetSpec>,
    /// Probability that a visible feature is dropped in a frame (tracker
    /// failure), in `[0, 1]`. Default 0.
    #[serde(default)]
    pub dropout: f64,
}

/// A rectangle of the image (pixels) that hides features during `[t_start, t_end)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OccluderSpec {
    /// The rectangle, pixels.
    pub rect: ImageWindow,
    /// Start time, s. Default 0.
    #[serde(default)]
    pub t_start: f64,
    /// End time, s. Default: never.
    #[serde(default = "infinity")]
    pub t_end: f64,
}

/// The frame a sheet is fixed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SheetFrame {
    /// The world: the robot base, or the initial camera frame for a free-flying
    /// camera.
    #[default]
    World,
    /// The target's frame O (it moves with the target in eye-to-hand).
    Object,
}

/// A planar rectangle `centre + a * u + b * v`, `|a|, |b| <= 1`, that hides the
/// points whose line of sight crosses it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SheetSpec {
    /// The frame the coordinates are given in. Default `world`.
    #[serde(default)]
    pub frame: SheetFrame,
    /// Centre, m.
    #[serde(deserialize_with = "crate::exact::array")]
    pub centre: [f64; 3],
    /// First half-extent vector, m.
    #[serde(deserialize_with = "crate::exact::array")]
    pub half_u: [f64; 3],
    /// Second half-extent vector, m.
    #[serde(deserialize_with = "crate::exact::array")]
    pub half_v: [f64; 3],
    /// Start time, s. Default 0.
    #[serde(default)]
    pub t_start: f64,
    /// End time, s. Default: never.
    #[serde(default = "infinity")]
    pub t_end: f64,
}

fn infinity() -> f64 {
    f64::INFINITY
}

/// Noise, all seeded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseSpec {
    /// Standard deviation of the Gaussian noise on measured pixel coordinates, px.
    pub pixel_sigma: f64,
    /// Standard deviation of the noise on the reported velocity, per component
    /// (m/s for the linear part, rad/s for the angular part).
    pub velocity_sigma: f64,
    /// Seed of every random draw of the run.
    pub seed: u64,
}

impl Default for NoiseSpec {
    fn default() -> Self {
        Self {
            pixel_sigma: 0.0,
            velocity_sigma: 0.0,
            seed: 1,
        }
    }
}

/// A calibration error: a translation of the given norm and a rotation of the
/// given angle, in directions drawn from the run's seed.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseError {
    /// Translation error, m.
    #[serde(default)]
    pub translation: f64,
    /// Rotation error, rad.
    #[serde(default)]
    pub rotation: f64,
}

/// Calibration errors of what the controller and predictor believe.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrationSpec {
    /// Error on eMc (eye-in-hand).
    pub e_m_c: PoseError,
    /// Error on eMo (eye-to-hand).
    pub e_m_o: PoseError,
    /// Error on bMc (eye-to-hand).
    pub b_m_c: PoseError,
    /// Relative error on px and py of the intrinsics the estimator uses (0.01 = 1 %).
    pub focal_relative: f64,
    /// Error on the principal point, px (added to u0 and v0).
    pub principal_point_px: f64,
}

/// Where the measurements come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeasurementMode {
    /// The true projection, labelled, hidden by the visibility rules (fast).
    #[default]
    Analytic,
    /// Rendered camera images, dot detection and tracking (`crate::vision`).
    Rendered,
}

/// Which tracker associates the detections with the features.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackerKind {
    /// Gates around the estimator's predictions.
    #[default]
    Predicted,
    /// Gates around the last associated positions (the baseline).
    LastSeen,
}

/// The measurement path (`[measurement]`); every key but `mode` matters only
/// with `mode = "rendered"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeasurementSpec {
    /// `analytic` (default) or `rendered`.
    pub mode: MeasurementMode,
    /// Radius of the target's dots, m. Default 0.005.
    pub dot_radius: f64,
    /// Normal of the dots' disks in the object frame. Default `[0, 0, 1]`.
    #[serde(deserialize_with = "crate::exact::array")]
    pub dot_normal: [f64; 3],
    /// `predicted` (default) or `last_seen`; the other one runs beside it on
    /// the same detections and is reported as `vision.shadow`.
    pub tracker: TrackerKind,
    /// Gate radius, px. Default 12.
    pub gate_px: f64,
    /// Ambiguity margin, px. Default 2.
    pub ambiguity_px: f64,
    /// Sensor noise, gray levels (dots 220 on a background of 40). Default 0.
    pub image_noise_sigma: f64,
    /// Clutter dots on the target, object frame, m (look like the target's
    /// dots, are none of them).
    #[serde(deserialize_with = "crate::exact::vec_of")]
    pub clutter: Vec<[f64; 3]>,
    /// Clutter blobs in the image, `[u, v, radius]` px.
    #[serde(deserialize_with = "crate::exact::vec_of")]
    pub clutter_px: Vec<[f64; 3]>,
    /// Write `sample.png` (the frame with detections and predictions) into
    /// the run's output folder.
    pub write_sample_image: bool,
    /// The frame drawn in `sample.png`; default: the first re-entry of a
    /// feature (frame 0 when none re-enters).
    pub sample_frame: Option<usize>,
}

impl Default for MeasurementSpec {
    fn default() -> Self {
        Self {
            mode: MeasurementMode::Analytic,
            dot_radius: 0.005,
            dot_normal: [0.0, 0.0, 1.0],
            tracker: TrackerKind::Predicted,
            gate_px: 12.0,
            ambiguity_px: 2.0,
            image_noise_sigma: 0.0,
            clutter: Vec::new(),
            clutter_px: Vec::new(),
            write_sample_image: false,
            sample_frame: None,
        }
    }
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn from_file(path: &Path) -> Result<(Scenario, PathBuf), SimError> {
        let text = crate::limits::read_text(path)?;
        let scn = Self::from_str_at(&text, path)?;
        Ok((scn, path.to_path_buf()))
    }

    /// Parses and validates scenario text; `path` names it in errors and
    /// anchors relative URDF paths.
    pub fn from_str_at(text: &str, path: &Path) -> Result<Scenario, SimError> {
        let scn: Scenario = toml::from_str(text).map_err(|e| SimError::Parse {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        scn.validate(path)?;
        Ok(scn)
    }

    /// The run name: `name`, else the file stem.
    pub fn run_name(&self, path: &Path) -> String {
        self.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map_or_else(|| "run".to_string(), |s| s.to_string_lossy().into_owned())
        })
    }

    /// The smallest `||s - s*||` the configured pixel noise lets the law see
    /// once the camera is at the goal, normalized: measured features carry
    /// independent noise of `sigma` px on u and v, i.e. `sigma / px` and
    /// `sigma / py` in normalized coordinates (the estimator's intrinsics), so
    /// over `N` features `E ||n||^2 = N sigma^2 (1/px^2 + 1/py^2)` and
    ///
    /// `floor = sigma sqrt(N (1/px^2 + 1/py^2))`.
    ///
    /// Each frame draws new noise that the camera cannot follow, so the
    /// measured `||s - s*||` stays near this value at the goal; the chance that
    /// one frame's noise alone is below `eps` is `chi_square_below` and the
    /// stop rule needs it `frames` times in a row. 0 without pixel noise.
    ///
    /// ```
    /// # use std::path::Path;
    /// let text = r#"
    ///     [target]
    ///     points = [[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]]
    ///     c_m_o = [0.0, 0.0, 0.6, 0.0, 0.0, 0.1]
    ///     model_c_m_o = [0.0, 0.0, 0.6, 0.0, 0.0, 0.1]
    ///     [[task]]
    ///     desired_c_m_o = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]
    ///     [scheme]
    ///     prediction = "image"
    ///     correction = "image"
    ///     [noise]
    ///     pixel_sigma = 0.2
    /// "#;
    /// let scn = vs_sim::Scenario::from_str_at(text, Path::new("noisy.toml")).unwrap();
    /// // 0.2 px * sqrt(4 * 2) / 800 px
    /// assert!((scn.noise_floor() - 0.2 * 8f64.sqrt() / 800.0).abs() < 1e-15);
    /// let warning = &scn.warnings()[0];
    /// assert!(warning.contains("7.071e-4") && warning.contains("stop.eps = 1.000e-5"));
    /// ```
    pub fn noise_floor(&self) -> f64 {
        let f = 1.0 + self.calibration.focal_relative;
        let (px, py) = (self.camera.px * f, self.camera.py * f);
        let n = self.target.points.len() as f64;
        self.noise.pixel_sigma * (n * (1.0 / (px * px) + 1.0 / (py * py))).sqrt()
    }

    /// What is valid but will not do what it seems to ask: `stop.eps` below
    /// the pixel noise's floor ([`Self::noise_floor`]). `vs-sim check` and
    /// `vs-sim run` print them.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        let floor = self.noise_floor();
        if self.stop.eps < floor {
            let n = self.target.points.len();
            // ||n||^2 / sigma'^2 is chi-square with 2N degrees of freedom;
            // sigma'^2 = floor^2 / (2N) per coordinate
            let x = 2.0 * n as f64 * (self.stop.eps / floor).powi(2);
            let p = chi_square_below(x, n);
            out.push(format!(
                "stop.eps = {:.3e} is below the noise floor {floor:.3e} of noise.pixel_sigma = \
                 {} px (sigma sqrt(N (1/px^2 + 1/py^2)), N = {n} features): the measured \
                 features keep ||s - s*|| near the floor at the goal; one frame's noise alone \
                 is below eps with probability {p:.1e}, {} frames in a row {:.1e}, so the run \
                 will likely end at stop.max_iterations = {}; an eps near {floor:.1e} or above \
                 can be met",
                self.stop.eps,
                self.noise.pixel_sigma,
                self.stop.frames,
                p.powi(i32::try_from(self.stop.frames).unwrap_or(i32::MAX)),
                self.stop.max_iterations,
            ));
        }
        out
    }

    /// The field-of-view window in pixels, if any.
    pub fn window(&self) -> Result<Option<ImageWindow>, vs_geom::GeomError> {
        match (self.visibility.window, self.visibility.window_normalized) {
            (Some(w), _) => Ok(Some(w)),
            (None, Some([hx, hy])) => {
                ImageWindow::centered_normalized(&self.camera, hx, hy).map(Some)
            }
            (None, None) => Ok(None),
        }
    }

    fn validate(&self, path: &Path) -> Result<(), SimError> {
        use crate::limits::*;
        let bad = |key: &str, reason: String| SimError::Invalid {
            path: path.to_path_buf(),
            key: key.to_string(),
            reason,
        };
        if let Err(reason) = crate::output::check_name(&self.run_name(path)) {
            let key = if self.name.is_some() {
                "name"
            } else {
                "name (absent: the file's stem names the run)"
            };
            return Err(bad(key, reason));
        }
        if !(self.period.is_finite() && self.period > 0.0 && self.period <= MAX_PERIOD_S) {
            return Err(bad(
                "period",
                format!(
                    "{} (must be finite, > 0 and <= {MAX_PERIOD_S} s)",
                    self.period
                ),
            ));
        }
        self.camera
            .validate()
            .map_err(|e| bad("camera", e.to_string()))?;
        let c = &self.camera;
        for (key, v, max) in [
            ("camera.px", c.px, MAX_FOCAL_PX),
            ("camera.py", c.py, MAX_FOCAL_PX),
            ("camera.u0", c.u0.abs(), MAX_PIXELS),
            ("camera.v0", c.v0.abs(), MAX_PIXELS),
        ] {
            check_max(&bad, key, v, max, "px")?;
        }
        for (key, v) in [("camera.width", c.width), ("camera.height", c.height)] {
            if v > MAX_IMAGE_SIDE {
                return Err(bad(key, format!("{v} px (at most {MAX_IMAGE_SIDE})")));
            }
        }
        if self.measurement.mode == MeasurementMode::Rendered {
            let pixels = u64::from(c.width) * u64::from(c.height);
            if pixels > MAX_RENDERED_PIXELS {
                return Err(bad(
                    "camera.width",
                    format!(
                        "{} x {} = {pixels} px rendered per frame (at most {MAX_RENDERED_PIXELS} with \
                         measurement.mode = \"rendered\")",
                        c.width, c.height
                    ),
                ));
            }
        }
        if self.target.points.is_empty() {
            return Err(bad("target.points", "no point".to_string()));
        }
        check_count(&bad, "target.points", self.target.points.len(), MAX_POINTS)?;
        if !self.output.mpc_horizons.is_empty() && self.control.law != ControlLaw::Mpc {
            return Err(bad(
                "output.mpc_horizons",
                "draws the predictive controller's plans: needs [control] law = \"mpc\""
                    .to_string(),
            ));
        }
        check_count(
            &bad,
            "output.mpc_horizons",
            self.output.mpc_horizons.len(),
            MAX_ITEMS,
        )?;
        for (i, p) in self.target.points.iter().enumerate() {
            check_vec3(&bad, &format!("target.points[{i}]"), p, MAX_DISTANCE_M)?;
        }
        check_pose(&bad, "target.c_m_o", &self.target.c_m_o)?;
        check_pose(&bad, "target.model_c_m_o", &self.target.model_c_m_o)?;
        if self.tasks.is_empty() {
            return Err(bad("task", "at least one [[task]] is needed".to_string()));
        }
        check_count(&bad, "task", self.tasks.len(), MAX_ITEMS)?;
        for (i, t) in self.tasks.iter().enumerate() {
            check_pose(&bad, &format!("task[{i}].desired_c_m_o"), &t.desired_c_m_o)?;
        }
        match &self.rig {
            RigSpec::FreeFlying => {}
            RigSpec::EyeInHand { q0, e_m_c, .. } => {
                check_pose(&bad, "rig.e_m_c", e_m_c)?;
                check_joints(&bad, q0)?;
            }
            RigSpec::EyeToHand { q0, e_m_o, .. } => {
                check_pose(&bad, "rig.e_m_o", e_m_o)?;
                check_joints(&bad, q0)?;
            }
        }
        self.validate_visibility(path)?;
        check_max(
            &bad,
            "noise.pixel_sigma",
            self.noise.pixel_sigma,
            MAX_PIXELS,
            "px",
        )?;
        check_max(
            &bad,
            "noise.velocity_sigma",
            self.noise.velocity_sigma,
            MAX_VELOCITY_SIGMA,
            "m/s, rad/s",
        )?;
        for (key, e) in [
            ("calibration.e_m_c", self.calibration.e_m_c),
            ("calibration.e_m_o", self.calibration.e_m_o),
            ("calibration.b_m_c", self.calibration.b_m_c),
        ] {
            check_max(
                &bad,
                &format!("{key}.translation"),
                e.translation,
                MAX_DISTANCE_M,
                "m",
            )?;
            check_max(
                &bad,
                &format!("{key}.rotation"),
                e.rotation,
                MAX_ANGLE_RAD,
                "rad",
            )?;
        }
        self.measurement.validate(path)?;
        self.stop.validate(path)?;
        check_count(
            &bad,
            "measurement.clutter",
            self.measurement.clutter.len(),
            MAX_POINTS,
        )?;
        check_count(
            &bad,
            "measurement.clutter_px",
            self.measurement.clutter_px.len(),
            MAX_POINTS,
        )?;
        for (i, p) in self.measurement.clutter.iter().enumerate() {
            check_vec3(
                &bad,
                &format!("measurement.clutter[{i}]"),
                p,
                MAX_DISTANCE_M,
            )?;
        }
        for (i, p) in self.measurement.clutter_px.iter().enumerate() {
            check_vec3(&bad, &format!("measurement.clutter_px[{i}]"), p, MAX_PIXELS)?;
        }
        let f = self.calibration.focal_relative;
        if !(f.is_finite() && f > -0.5 && f <= MAX_FOCAL_RELATIVE) {
            return Err(bad(
                "calibration.focal_relative",
                format!("{f} (must be finite, > -0.5 and <= {MAX_FOCAL_RELATIVE})"),
            ));
        }
        let pp = self.calibration.principal_point_px;
        if !(pp.is_finite() && pp.abs() <= MAX_PIXELS) {
            return Err(bad(
                "calibration.principal_point_px",
                format!("{pp} (must be finite, |value| <= {MAX_PIXELS} px)"),
            ));
        }
        if self.stop.max_iterations > MAX_FRAMES {
            return Err(bad(
                "stop.max_iterations",
                format!("{} frames (at most {MAX_FRAMES})", self.stop.max_iterations),
            ));
        }
        self.scheme
            .validate()
            .map_err(|e| bad("scheme.correction", e.to_string()))?;
        Ok(())
    }

    /// The window, occluders, sheets and drop-out rate.
    fn validate_visibility(&self, path: &Path) -> Result<(), SimError> {
        use crate::limits::*;
        let bad = |key: &str, reason: String| SimError::Invalid {
            path: path.to_path_buf(),
            key: key.to_string(),
            reason,
        };
        let v = &self.visibility;
        if v.window.is_some() && v.window_normalized.is_some() {
            return Err(bad(
                "visibility.window_normalized",
                "give either `window` or `window_normalized`, not both".to_string(),
            ));
        }
        if let Some([hx, hy]) = v.window_normalized {
            for (i, h) in [hx, hy].into_iter().enumerate() {
                if !(h.is_finite() && h > 0.0 && h <= 1e3) {
                    return Err(bad(
                        &format!("visibility.window_normalized[{i}]"),
                        format!("{h} (a half-size: finite, > 0 and <= 1000)"),
                    ));
                }
            }
        }
        if let Some(w) = self
            .window()
            .map_err(|e| bad("visibility.window", e.to_string()))?
        {
            let key = if v.window.is_some() {
                "visibility.window"
            } else {
                "visibility.window_normalized"
            };
            check_rect(&bad, key, &w)?;
            // the window must keep some of the image: an empty intersection
            // hides every feature in every frame
            let c = &self.camera;
            let (w_img, h_img) = (f64::from(c.width), f64::from(c.height));
            if !(w.u_max > 0.0 && w.u_min < w_img && w.v_max > 0.0 && w.v_min < h_img) {
                return Err(bad(
                    key,
                    format!(
                        "[{}, {}] x [{}, {}] px does not overlap the {} x {} image",
                        w.u_min, w.u_max, w.v_min, w.v_max, c.width, c.height
                    ),
                ));
            }
        }
        check_count(&bad, "visibility.occluder", v.occluders.len(), MAX_ITEMS)?;
        for (i, o) in v.occluders.iter().enumerate() {
            check_rect(&bad, &format!("visibility.occluder[{i}].rect"), &o.rect)?;
            check_times(
                &bad,
                &format!("visibility.occluder[{i}]"),
                o.t_start,
                o.t_end,
            )?;
        }
        check_count(&bad, "visibility.sheet", v.sheets.len(), MAX_ITEMS)?;
        for (i, sh) in v.sheets.iter().enumerate() {
            let key = format!("visibility.sheet[{i}]");
            check_vec3(&bad, &format!("{key}.centre"), &sh.centre, MAX_DISTANCE_M)?;
            check_vec3(&bad, &format!("{key}.half_u"), &sh.half_u, MAX_DISTANCE_M)?;
            check_vec3(&bad, &format!("{key}.half_v"), &sh.half_v, MAX_DISTANCE_M)?;
            let u = nalgebra::Vector3::from(sh.half_u);
            let w = nalgebra::Vector3::from(sh.half_v);
            // below 1 micrometre a half extent is a degenerate sheet; the
            // sine of the angle between them below 1e-6 a degenerate one too
            // (the hit test divides by |u x v|)
            for (name, h) in [("half_u", u), ("half_v", w)] {
                if !(h.norm() >= 1e-6) {
                    return Err(bad(
                        &format!("{key}.{name}"),
                        format!("{h:?} has length {} m (must be >= 1e-6)", h.norm()),
                    ));
                }
            }
            if !(u.cross(&w).norm() >= 1e-6 * u.norm() * w.norm()) {
                return Err(bad(
                    &format!("{key}.half_v"),
                    "is parallel to half_u (the sheet has no area)".to_string(),
                ));
            }
            check_times(&bad, &key, sh.t_start, sh.t_end)?;
        }
        if !(0.0..=1.0).contains(&v.dropout) {
            return Err(bad(
                "visibility.dropout",
                format!("{} (must be in [0, 1])", v.dropout),
            ));
        }
        Ok(())
    }
}

type Bad<'a> = dyn Fn(&str, String) -> SimError + 'a;

/// `0 <= v <= max` and finite.
fn check_max(bad: &Bad<'_>, key: &str, v: f64, max: f64, unit: &str) -> Result<(), SimError> {
    if v.is_finite() && (0.0..=max).contains(&v) {
        Ok(())
    } else {
        Err(bad(
            key,
            format!("{v} (must be finite, >= 0 and <= {max} {unit})"),
        ))
    }
}

fn check_count(bad: &Bad<'_>, key: &str, n: usize, max: usize) -> Result<(), SimError> {
    if n <= max {
        Ok(())
    } else {
        Err(bad(key, format!("{n} entries (at most {max})")))
    }
}

/// Finite components of magnitude at most `max`.
fn check_vec3(bad: &Bad<'_>, key: &str, p: &[f64; 3], max: f64) -> Result<(), SimError> {
    if p.iter().all(|v| v.is_finite() && v.abs() <= max) {
        Ok(())
    } else {
        Err(bad(
            key,
            format!("{p:?} (components must be finite, |value| <= {max})"),
        ))
    }
}

/// A pose `(t, theta u)`: finite, `|t_i| <= MAX_DISTANCE_M`, `|theta u| <=
/// MAX_ANGLE_RAD` (the norm, not only the components: theta u = (1e300, 0, 0)
/// has finite components and no rotation matrix).
fn check_pose(bad: &Bad<'_>, key: &str, x: &[f64; 6]) -> Result<(), SimError> {
    use crate::limits::{MAX_ANGLE_RAD, MAX_DISTANCE_M};
    if let Some(i) = (0..6).find(|&i| !x[i].is_finite()) {
        return Err(bad(
            &format!("{key}[{i}]"),
            format!("{} is not finite", x[i]),
        ));
    }
    if let Some(i) = (0..3).find(|&i| x[i].abs() > MAX_DISTANCE_M) {
        return Err(bad(
            &format!("{key}[{i}]"),
            format!("{} m (|translation| at most {MAX_DISTANCE_M} m)", x[i]),
        ));
    }
    let angle = x[3].hypot(x[4]).hypot(x[5]);
    if !(angle <= MAX_ANGLE_RAD) {
        return Err(bad(
            key,
            format!("|theta u| = {angle} rad (at most 2 pi = {MAX_ANGLE_RAD})"),
        ));
    }
    vs_geom::Pose::from_vector6(x).map_err(|e| bad(key, e.to_string()))?;
    Ok(())
}

fn check_joints(bad: &Bad<'_>, q0: &[f64]) -> Result<(), SimError> {
    check_count(bad, "rig.q0", q0.len(), crate::limits::MAX_ITEMS)?;
    if let Some(i) = q0.iter().position(|q| !(q.is_finite() && q.abs() <= 1e3)) {
        return Err(bad(
            &format!("rig.q0[{i}]"),
            format!("{} (must be finite, |q| <= 1000)", q0[i]),
        ));
    }
    Ok(())
}

/// A rectangle of pixels: finite, `min < max`, inside `+-MAX_PIXELS`.
fn check_rect(bad: &Bad<'_>, key: &str, w: &ImageWindow) -> Result<(), SimError> {
    use crate::limits::MAX_PIXELS;
    w.validate().map_err(|e| bad(key, e.to_string()))?;
    if [w.u_min, w.u_max, w.v_min, w.v_max]
        .iter()
        .any(|v| v.abs() > MAX_PIXELS)
    {
        return Err(bad(key, format!("a corner is beyond {MAX_PIXELS} px")));
    }
    Ok(())
}

/// `t_start` finite and >= 0, `t_end` > `t_start` (infinite: never ends).
fn check_times(bad: &Bad<'_>, key: &str, t_start: f64, t_end: f64) -> Result<(), SimError> {
    if !(t_start.is_finite() && t_start >= 0.0) {
        return Err(bad(
            &format!("{key}.t_start"),
            format!("{t_start} (must be finite and >= 0)"),
        ));
    }
    if !(t_end > t_start) {
        return Err(bad(
            &format!("{key}.t_end"),
            format!("{t_end} (must be > t_start = {t_start}, or absent: never)"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::chi_square_below;

    #[test]
    fn chi_square_below_matches_closed_forms() {
        // 8 degrees of freedom: 1 - e^-1 (1 + 1 + 1/2 + 1/6) at x = 2; the
        // tail sum and the closed form differ by rounding only (1e-14)
        let p = chi_square_below(2.0, 4);
        assert!((p - (1.0 - (-1.0f64).exp() * (8.0 / 3.0))).abs() < 1e-14);
        // 2 degrees of freedom: the exponential law, 1 - e^(-x/2)
        for x in [1e-3, 0.5, 3.0, 20.0] {
            let p = chi_square_below(x, 1);
            assert!((p - (-(-x / 2.0f64).exp_m1())).abs() < 1e-14, "{x}: {p}");
        }
        // a small probability keeps its digits: P(X < 1e-3), 4 dof, is
        // e^-l l^2 / 2 (1 + l / 3 + ...) with l = x / 2, i.e. 1.25e-7 to a
        // relative 2 l / 3 = 3.3e-4 (hence the tolerance 1e-3)
        let p = chi_square_below(1e-3, 2);
        assert!((p / 1.25e-7 - 1.0).abs() < 1e-3, "{p}");
        // no mass below 0, and NaN is no probability
        for x in [0.0, -1.0, f64::NAN] {
            assert!(chi_square_below(x, 3).abs() < f64::MIN_POSITIVE, "{x}");
        }
    }
}
