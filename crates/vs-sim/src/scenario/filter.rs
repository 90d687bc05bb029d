//! `[filter]`: the pose filter's parameters (vs-predict's `FilterConfig`), read
//! with `scheme = "pose_pred_filter_corr"` only.
//!
//! ```toml
//! [filter]
//! pixel_sigma = 1.0          # px, a measured point's noise as the filter assumes it
//! velocity_sigma = 0.05      # m/s, the reported twist's linear noise
//! angular_sigma = 0.05       # rad/s, its angular noise
//! prior_translation = 0.5    # m, how wrong the initial model may be (one sigma)
//! prior_rotation = 0.5       # rad
//! gate = 0.9999              # the Mahalanobis gate's probability (chi-square, 2 dof)
//! robust = "tukey"           # or "huber", "none"
//! known_below = 0.01         # a direction is known below this fraction of the prior
//! lost_after = 3             # frames with every point gated before a PnP re-initialisation
//! ```
//!
//! Every key is optional. The noise defaults follow the scenario: the filter
//! assumes at least the `[noise]` it will see (twice its standard deviation)
//! and never less than 1 px and 5 cm/s, 0.05 rad/s. The twist noise is far
//! above the reported velocity's own (1 mm/s at most in the bundled
//! campaign) on purpose: the focal and principal-point errors of
//! `[calibration]` bias every frame the same way, which white noise does not
//! model, and a filter that trusts its history more than that bias allows
//! becomes overconfident (on the bundled campaign's draws, 1000 episodes:
//! the true pose inside the 99 % ellipsoid in 70 to 79 % of the frames with
//! 0.01, 95 to 97 % with 0.05; docs/campaign.md).

use serde::{Deserialize, Serialize};
use vs_geom::MEstimator;
use vs_predict::FilterConfig;

/// The filter's robust weights: an M-estimator or none.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FilterRobust {
    /// Tukey's biweight (redescending: a gross outlier ends with weight 0).
    Tukey,
    /// Huber's weights.
    Huber,
    /// Least squares.
    None,
}

/// `[filter]` (module docs); `None` fields take the defaults.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterSpec {
    /// A measured point's noise as the filter assumes it, px (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pixel_sigma: Option<f64>,
    /// The reported twist's linear noise, m/s (>= 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_sigma: Option<f64>,
    /// The reported twist's angular noise, rad/s (>= 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angular_sigma: Option<f64>,
    /// One standard deviation of the initial model's translation error, m (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior_translation: Option<f64>,
    /// One standard deviation of the initial model's rotation error, rad (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior_rotation: Option<f64>,
    /// The Mahalanobis gate's probability, in (0, 1] (1: no gate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gate: Option<f64>,
    /// The robust weights. Default Tukey.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<FilterRobust>,
    /// A direction is known below this fraction of the prior's variance, in (0, 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub known_below: Option<f64>,
    /// Frames with every measured point gated before the estimate is taken
    /// as lost (>= 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lost_after: Option<usize>,
}

/// The smallest pixel noise the filter assumes by default, px.
const MIN_DEFAULT_PIXEL_SIGMA_PX: f64 = 1.0;

/// The smallest twist noise the filter assumes by default, m/s and rad/s
/// (module docs).
const MIN_DEFAULT_TWIST_SIGMA: f64 = 0.05;

impl FilterSpec {
    /// The filter's parameters for a scenario of focal length `focal_px`,
    /// period `period` (s), pixel noise `noise_px` and twist noise
    /// `noise_twist` (module docs for the defaults). The values are checked
    /// by `FilterConfig::validate` when the estimator is built.
    pub fn config(
        &self,
        focal_px: f64,
        period: f64,
        noise_px: f64,
        noise_twist: f64,
    ) -> FilterConfig {
        let d = FilterConfig::default();
        let pixel_px = self
            .pixel_sigma
            .unwrap_or((2.0 * noise_px).max(MIN_DEFAULT_PIXEL_SIGMA_PX));
        FilterConfig {
            pixel_sigma: pixel_px / focal_px,
            velocity_sigma_v: self
                .velocity_sigma
                .unwrap_or((2.0 * noise_twist).max(MIN_DEFAULT_TWIST_SIGMA)),
            velocity_sigma_w: self
                .angular_sigma
                .unwrap_or((2.0 * noise_twist).max(MIN_DEFAULT_TWIST_SIGMA)),
            period,
            prior_sigma_t: self.prior_translation.unwrap_or(d.prior_sigma_t),
            prior_sigma_r: self.prior_rotation.unwrap_or(d.prior_sigma_r),
            gate: self.gate.unwrap_or(d.gate),
            robust: match self.robust {
                None => d.robust,
                Some(FilterRobust::Tukey) => Some(MEstimator::Tukey),
                Some(FilterRobust::Huber) => Some(MEstimator::Huber),
                Some(FilterRobust::None) => None,
            },
            known_below: self.known_below.unwrap_or(d.known_below),
            lost_after: self.lost_after.unwrap_or(d.lost_after),
        }
    }
}
