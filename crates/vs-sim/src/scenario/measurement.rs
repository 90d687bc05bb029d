//! `[noise]`, `[calibration]` and `[measurement]`: the seeded noise, the
//! calibration errors of the models, and where the measurements come from.

use serde::{Deserialize, Serialize};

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
    #[serde(deserialize_with = "crate::scenario::exact::array")]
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
    #[serde(deserialize_with = "crate::scenario::exact::vec_of")]
    pub clutter: Vec<[f64; 3]>,
    /// Clutter blobs in the image, `[u, v, radius]` px.
    #[serde(deserialize_with = "crate::scenario::exact::vec_of")]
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
