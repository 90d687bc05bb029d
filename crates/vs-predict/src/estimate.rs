//! What the estimator hands to the control law, per feature.

use serde::{Deserialize, Serialize};
use vs_geom::ImagePoint;

/// The estimate of one feature after a correction (or a prediction).
///
/// After [`crate::Estimator::correct`], `s` is the measurement when the feature
/// was measured this frame (`measured == true`), else the model prediction
/// `s_m`; `z` is the depth model `Z_m` in both cases. After
/// [`crate::Estimator::predict`] every entry is a prediction for the next frame
/// and `measured` is false.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct FeatureEstimate {
    /// The feature value for the control law, normalized coordinates.
    pub s: ImagePoint,
    /// The depth model `Z_m`, metres (always > [`vs_geom::MIN_DEPTH`]).
    pub z: f64,
    /// Whether `s` is this frame's measurement.
    pub measured: bool,
}
