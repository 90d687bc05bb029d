//! The campaign file (TOML): the scenario template, the ranges the episodes are
//! drawn from, the strategies, the success rule and the paired comparisons.
//!
//! The format is documented in `docs/campaign.md`; unknown keys are refused and
//! every error names the file and the key.

use crate::campaign::strategy::{Strategy, VvsSpec};
use crate::error::SimError;
use crate::scenario::Scenario;
use crate::scenario::limits::{
    MAX_CORRECTION_ITERATIONS, MAX_DURATION_BINS, MAX_EPISODES, MAX_FRAMES, MAX_ITEMS,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A closed interval `[lo, hi]` a value is drawn from, uniformly (`lo == hi`:
/// the fixed value `lo`).
pub type Range = [f64; 2];

/// A campaign, as read from its file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSpec {
    /// Campaign name; default: the file's stem. Names the output directory.
    #[serde(default)]
    pub name: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
    /// The scenario every episode starts from (a path relative to the campaign
    /// file): rig, target, tasks, camera, control law and stop rule. Its
    /// initial poses, visibility, noise, calibration, scheme and missing-feature
    /// policy are replaced by each episode's draws and each strategy.
    pub base: PathBuf,
    /// Number of episodes (>= 1).
    pub episodes: usize,
    /// Campaign seed: episode `k` draws everything from a stream keyed by
    /// `(seed, k)` only.
    pub seed: u64,
    /// The strategies run on every episode, in table order (names of
    /// [`Strategy::name`]: the named [`Strategy::ALL`] or compositions); at
    /// least one, no repeats.
    pub strategies: Vec<String>,
    /// Frames per episode at most (the base's `stop.max_iterations` is replaced).
    /// Default 1000.
    #[serde(default = "default_max_frames")]
    pub max_frames: usize,
    /// Convergence threshold on `||s - s*||` (normalized); default: the base's
    /// `stop.eps`.
    #[serde(default)]
    pub eps: Option<f64>,
    /// The stop rule's options applied to every strategy's run (`[stop]`).
    #[serde(default, skip_serializing_if = "CampaignStopSpec::is_default")]
    pub stop: CampaignStopSpec,
    /// Iterated virtual visual servoing (the `pose_pred_vvs_corr` strategy).
    #[serde(default)]
    pub vvs: VvsSpec,
    /// When an episode counts as a success.
    #[serde(default)]
    pub success: SuccessSpec,
    /// Range of the true initial pose `x(t0)`.
    #[serde(default)]
    pub pose: PoseRangeSpec,
    /// Range of the initial model error `x_m(t0)` against `x(t0)`.
    #[serde(default)]
    pub model: ModelErrorSpec,
    /// The reduced field of view.
    #[serde(default)]
    pub window: WindowSpec,
    /// The occluder: start, duration and coverage.
    #[serde(default)]
    pub occlusion: OcclusionSpec,
    /// Noise and calibration ranges.
    #[serde(default)]
    pub noise: NoiseRangeSpec,
    /// Number of occlusion-duration bins of the table and the plot (>= 1).
    /// Default 8.
    #[serde(default = "default_bins")]
    pub duration_bins: usize,
    /// Paired comparisons to test (`[[compare]]`).
    #[serde(default, rename = "compare")]
    pub comparisons: Vec<CompareSpec>,
}

fn default_max_frames() -> usize {
    1000
}

fn default_bins() -> usize {
    8
}

/// The campaign's `[stop]` table: stop-rule options that replace the base
/// scenario's in every run of every strategy, so that the strategies are
/// compared under one rule.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CampaignStopSpec {
    /// Replaces the base's `stop.require_measured` when given: only frames
    /// whose features are all measured count towards convergence. Default:
    /// the base's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub require_measured: Option<bool>,
}

impl CampaignStopSpec {
    /// True when nothing is set (the table is then not written, and the
    /// definition's hash is that of a file without it).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// The success rule, judged against the truth at the end of the episode: the
/// run neither failed nor stopped for too few features or divergence, and the
/// final camera pose is within these distances of the desired one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SuccessSpec {
    /// Translation tolerance, m (> 0). Default 0.01.
    pub pose_m: f64,
    /// Rotation tolerance, rad (> 0). Default 0.02.
    pub pose_rad: f64,
}

impl Default for SuccessSpec {
    fn default() -> Self {
        Self {
            pose_m: 0.01,
            pose_rad: 0.02,
        }
    }
}

/// The true initial pose `cMo(t0) = (t, theta u)`, each component uniform in
/// `[min_i, max_i]`; a draw is kept only when every target point projects into
/// the image in front of the camera (at most 1000 draws).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PoseRangeSpec {
    /// Lower bounds; default: the base's `target.c_m_o`.
    #[serde(deserialize_with = "crate::scenario::exact::opt_array")]
    pub c_m_o_min: Option<[f64; 6]>,
    /// Upper bounds; default: the base's `target.c_m_o`.
    #[serde(deserialize_with = "crate::scenario::exact::opt_array")]
    pub c_m_o_max: Option<[f64; 6]>,
}

/// The initial model `cMo_m(t0) = cMo(t0) dM`: `dM` translates by a norm drawn
/// from `translation` and rotates by an angle drawn from `rotation`, in
/// directions drawn from the episode's stream (uniform on the sphere). A draw is
/// kept only when every model point is at least 5 cm in front of the camera.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelErrorSpec {
    /// Translation error, m. Default `[0, 0]`.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub translation: Range,
    /// Rotation error, rad. Default `[0, 0]`.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub rotation: Range,
}

impl Default for ModelErrorSpec {
    fn default() -> Self {
        Self {
            translation: [0.0, 0.0],
            rotation: [0.0, 0.0],
        }
    }
}

/// The reduced field of view: a square window of half-size `half`
/// (normalized coordinates, around the principal point), present with
/// probability `probability`; otherwise the base's window (if any) is removed
/// and the whole image is seen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindowSpec {
    /// Probability that an episode has a reduced window, in `[0, 1]`. Default 0.
    pub probability: f64,
    /// Half-size range, normalized (> 0). Default `[0.12, 0.12]` (the paper's).
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub half: Range,
}

impl Default for WindowSpec {
    fn default() -> Self {
        Self {
            probability: 0.0,
            half: [0.12, 0.12],
        }
    }
}

/// What the occluder covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coverage {
    /// The whole image: no point is measured while it is active.
    #[default]
    Full,
    /// One half of the image (left, right, top or bottom, drawn per episode).
    Half,
}

/// An image-space occluder over `[start, start + duration)`, present with
/// probability `probability`. The duration is the campaign's controlled
/// variable: the table and the plot bin the episodes by it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OcclusionSpec {
    /// Probability that an episode has an occluder, in `[0, 1]`. Default 0.
    pub probability: f64,
    /// Start time range, s (>= 0). Default `[1, 1]`.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub start: Range,
    /// Duration range, s (>= 0). Default `[0, 0]`.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub duration: Range,
    /// What it covers. Default `full`.
    pub coverage: Coverage,
}

impl Default for OcclusionSpec {
    fn default() -> Self {
        Self {
            probability: 0.0,
            start: [1.0, 1.0],
            duration: [0.0, 0.0],
            coverage: Coverage::Full,
        }
    }
}

/// Noise and calibration ranges (each drawn uniformly per episode).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseRangeSpec {
    /// Pixel noise standard deviation, px (>= 0). Default `[0, 0]`.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub pixel_sigma: Range,
    /// Velocity noise standard deviation per component, m/s and rad/s (>= 0).
    /// Default `[0, 0]`.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub velocity_sigma: Range,
    /// Relative error of the estimator's focal ratios (> -0.5). Default `[0, 0]`.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub focal_relative: Range,
    /// Error of the estimator's principal point, px. Default `[0, 0]`.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub principal_point_px: Range,
}

impl Default for NoiseRangeSpec {
    fn default() -> Self {
        Self {
            pixel_sigma: [0.0, 0.0],
            velocity_sigma: [0.0, 0.0],
            focal_relative: [0.0, 0.0],
            principal_point_px: [0.0, 0.0],
        }
    }
}

/// Which episodes a comparison is made on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Subset {
    /// Every episode.
    #[default]
    All,
    /// The episodes in which at least one of the two runs had fewer than 3
    /// measured points in some frame.
    #[serde(rename = "below_3")]
    Below3,
}

impl Subset {
    /// `all` or `below_3`.
    pub fn name(&self) -> &'static str {
        match self {
            Subset::All => "all",
            Subset::Below3 => "below_3",
        }
    }
}

/// A paired test: does `better` succeed more often than `than` on the same
/// episodes (exact McNemar test on the discordant pairs)?
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompareSpec {
    /// The strategy claimed better.
    pub better: String,
    /// The strategy it is compared with.
    pub than: String,
    /// The episodes compared. Default `all`.
    #[serde(default)]
    pub subset: Subset,
}

impl CampaignSpec {
    /// Reads and validates a campaign file; returns it with its base scenario
    /// (read and validated too) and the base's path.
    pub fn from_file(path: &Path) -> Result<(CampaignSpec, Scenario, PathBuf), SimError> {
        let text = crate::scenario::limits::read_text(path)?;
        let spec = Self::from_str_at(&text, path)?;
        let base_path = spec.base_path(path);
        let (base, base_path) = Scenario::from_file(&base_path)?;
        spec.validate_with_base(&base, path)?;
        Ok((spec, base, base_path))
    }

    /// Parses and validates campaign text (without reading the base); `path`
    /// names it in errors.
    pub fn from_str_at(text: &str, path: &Path) -> Result<CampaignSpec, SimError> {
        let spec: CampaignSpec = toml::from_str(text).map_err(|e| SimError::toml(path, &e))?;
        spec.validate(path)?;
        Ok(spec)
    }

    /// The base scenario's path: `base` relative to the campaign file's directory.
    pub fn base_path(&self, campaign_path: &Path) -> PathBuf {
        campaign_path
            .parent()
            .unwrap_or_else(|| Path::new("."))
            .join(&self.base)
    }

    /// The campaign name: `name`, else the file stem.
    pub fn campaign_name(&self, path: &Path) -> String {
        self.name.clone().unwrap_or_else(|| {
            path.file_stem().map_or_else(
                || "campaign".to_string(),
                |s| s.to_string_lossy().into_owned(),
            )
        })
    }

    /// The strategies, parsed, in table order.
    pub fn parsed_strategies(&self) -> Vec<Strategy> {
        // validated: every name parses
        self.strategies
            .iter()
            .filter_map(|s| Strategy::from_name(s))
            .collect()
    }

    /// Checks every key against its documented domain, table by table.
    pub fn validate(&self, path: &Path) -> Result<(), SimError> {
        let bad = |key: &str, reason: String| SimError::Invalid {
            path: path.to_path_buf(),
            key: key.to_string(),
            reason,
        };
        self.check_name(&bad, path)?;
        self.check_strategies(&bad)?;
        self.check_stop(&bad)?;
        self.check_vvs(&bad)?;
        self.check_draws(&bad)?;
        self.check_tables(&bad)
    }

    /// The name (or the file's stem) and the number of episodes.
    fn check_name(&self, bad: &Bad<'_>, path: &Path) -> Result<(), SimError> {
        if let Err(reason) = crate::scenario::limits::check_name(&self.campaign_name(path)) {
            let key = if self.name.is_some() {
                "name"
            } else {
                "name (absent: the file's stem names the campaign)"
            };
            return Err(bad(key, reason));
        }
        if !(1..=MAX_EPISODES).contains(&self.episodes) {
            return Err(bad(
                "episodes",
                format!("{} (must be >= 1 and <= {MAX_EPISODES})", self.episodes),
            ));
        }
        Ok(())
    }

    /// `strategies`: at least one, every name a strategy's, no repeats.
    fn check_strategies(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        if self.strategies.is_empty() {
            return Err(bad("strategies", "no strategy".to_string()));
        }
        if self.strategies.len() > MAX_ITEMS {
            return Err(bad(
                "strategies",
                format!("{} strategies (at most {MAX_ITEMS})", self.strategies.len()),
            ));
        }
        for (i, s) in self.strategies.iter().enumerate() {
            if Strategy::from_name(s).is_none() {
                return Err(bad(
                    &format!("strategies[{i}]"),
                    format!(
                        "unknown strategy `{s}`, expected one of {}, or a scheme's name \
                         (e.g. `pose_pred_recovery_corr_tukey`) with `+drop`, `+weight` \
                         or `+mpc`",
                        Strategy::ALL.map(|s| s.name()).join(", ")
                    ),
                ));
            }
            if self.strategies[..i].contains(s) {
                return Err(bad(
                    &format!("strategies[{i}]"),
                    format!("`{s}` is listed twice"),
                ));
            }
        }
        Ok(())
    }

    /// `max_frames` and `eps`.
    fn check_stop(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        if !(1..=MAX_FRAMES).contains(&self.max_frames) {
            return Err(bad(
                "max_frames",
                format!("{} (must be >= 1 and <= {MAX_FRAMES})", self.max_frames),
            ));
        }
        if let Some(eps) = self.eps
            && !(eps.is_finite() && eps > 0.0)
        {
            return Err(bad("eps", format!("{eps} (must be finite and > 0)")));
        }
        Ok(())
    }

    /// `[vvs]`.
    fn check_vvs(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        if !(1..=MAX_CORRECTION_ITERATIONS).contains(&self.vvs.iterations) {
            return Err(bad(
                "vvs.iterations",
                format!(
                    "{} (must be >= 1 and <= {MAX_CORRECTION_ITERATIONS})",
                    self.vvs.iterations
                ),
            ));
        }
        if !(self.vvs.tolerance.is_finite() && self.vvs.tolerance >= 0.0) {
            return Err(bad(
                "vvs.tolerance",
                format!("{} (must be finite and >= 0)", self.vvs.tolerance),
            ));
        }
        Ok(())
    }

    /// `[success]` and the ranges the episodes draw from: `[pose]`, `[model]`, `[window]`, `[occlusion]`, `[noise]`.
    fn check_draws(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        for (key, v) in [
            ("success.pose_m", self.success.pose_m),
            ("success.pose_rad", self.success.pose_rad),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(key, format!("{v} (must be finite and > 0)")));
            }
        }
        for (key, bound) in [
            ("pose.c_m_o_min", self.pose.c_m_o_min),
            ("pose.c_m_o_max", self.pose.c_m_o_max),
        ] {
            if let Some(b) = bound
                && let Some(i) = b.iter().position(|v| !v.is_finite())
            {
                return Err(bad(
                    &format!("{key}[{i}]"),
                    format!("{} is not finite", b[i]),
                ));
            }
        }
        for (key, r, min) in [
            ("model.translation", self.model.translation, Some(0.0)),
            ("model.rotation", self.model.rotation, Some(0.0)),
            ("window.half", self.window.half, Some(1e-6)),
            ("occlusion.start", self.occlusion.start, Some(0.0)),
            ("occlusion.duration", self.occlusion.duration, Some(0.0)),
            ("noise.pixel_sigma", self.noise.pixel_sigma, Some(0.0)),
            ("noise.velocity_sigma", self.noise.velocity_sigma, Some(0.0)),
            (
                "noise.focal_relative",
                self.noise.focal_relative,
                Some(-0.499),
            ),
            (
                "noise.principal_point_px",
                self.noise.principal_point_px,
                None,
            ),
        ] {
            check_range(bad, key, r, min)?;
        }
        {
            use crate::scenario::limits::{
                MAX_ANGLE_RAD, MAX_DISTANCE_M, MAX_FOCAL_RELATIVE, MAX_PIXELS, MAX_VELOCITY_SIGMA,
            };
            // the scenario's bounds (`docs/limits.md`) on what each range draws
            for (key, r, max) in [
                ("model.translation", self.model.translation, MAX_DISTANCE_M),
                ("model.rotation", self.model.rotation, MAX_ANGLE_RAD),
                ("window.half", self.window.half, 1e3),
                ("noise.pixel_sigma", self.noise.pixel_sigma, MAX_PIXELS),
                (
                    "noise.velocity_sigma",
                    self.noise.velocity_sigma,
                    MAX_VELOCITY_SIGMA,
                ),
                (
                    "noise.focal_relative",
                    self.noise.focal_relative,
                    MAX_FOCAL_RELATIVE,
                ),
                (
                    "noise.principal_point_px",
                    [
                        self.noise.principal_point_px[0].abs(),
                        self.noise.principal_point_px[1].abs(),
                    ],
                    MAX_PIXELS,
                ),
            ] {
                if r[1] > max || r[0] > max {
                    return Err(bad(
                        key,
                        format!("[{}, {}] (values at most {max})", r[0], r[1]),
                    ));
                }
            }
        }
        for (key, p) in [
            ("window.probability", self.window.probability),
            ("occlusion.probability", self.occlusion.probability),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return Err(bad(key, format!("{p} (must be in [0, 1])")));
            }
        }
        Ok(())
    }

    /// `duration_bins` and `[[compare]]` (between two of the strategies).
    fn check_tables(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        if !(1..=MAX_DURATION_BINS).contains(&self.duration_bins) {
            return Err(bad(
                "duration_bins",
                format!(
                    "{} (must be >= 1 and <= {MAX_DURATION_BINS})",
                    self.duration_bins
                ),
            ));
        }
        for (i, c) in self.comparisons.iter().enumerate() {
            for (field, name) in [("better", &c.better), ("than", &c.than)] {
                if !self.strategies.contains(name) {
                    return Err(bad(
                        &format!("compare[{i}].{field}"),
                        format!("`{name}` is not one of the campaign's strategies"),
                    ));
                }
            }
            if c.better == c.than {
                return Err(bad(
                    &format!("compare[{i}]"),
                    format!("`{}` compared with itself", c.better),
                ));
            }
        }
        Ok(())
    }

    /// Checks what depends on the base scenario: the pose bounds (default: the
    /// base's pose) must be complete, and `eps` (which replaces the base's
    /// `stop.eps`) must stay below the base's `stop.diverge_above`.
    pub fn validate_with_base(&self, base: &Scenario, path: &Path) -> Result<(), SimError> {
        let (lo, hi) = self.pose_bounds(base);
        let bad = |key: String, reason: String| SimError::Invalid {
            path: path.to_path_buf(),
            key,
            reason,
        };
        // the stop rule needs diverge_above > eps (vs-control's
        // `StopRule::validate`); checked here, the error names the key the
        // campaign file sets rather than the base's `stop.diverge_above`
        if let Some(eps) = self.eps
            && !(eps < base.stop.diverge_above)
        {
            return Err(bad(
                "eps".to_string(),
                format!(
                    "{eps} (must be below the base scenario's stop.diverge_above = {})",
                    base.stop.diverge_above
                ),
            ));
        }
        use crate::scenario::limits::{MAX_ANGLE_RAD, MAX_DISTANCE_M};
        for i in 0..3 {
            if lo[i].abs().max(hi[i].abs()) > MAX_DISTANCE_M {
                return Err(bad(
                    format!("pose.c_m_o_max[{i}]"),
                    format!(
                        "[{}, {}] m (|translation| at most {MAX_DISTANCE_M} m)",
                        lo[i], hi[i]
                    ),
                ));
            }
        }
        // the largest |theta u| in the box: each component at its largest magnitude
        let corner: f64 = (3..6)
            .map(|i| lo[i].abs().max(hi[i].abs()).powi(2))
            .sum::<f64>()
            .sqrt();
        if !(corner <= MAX_ANGLE_RAD) {
            return Err(bad(
                "pose.c_m_o_max".to_string(),
                format!(
                    "the box reaches |theta u| = {corner} rad (at most 2 pi = {MAX_ANGLE_RAD})"
                ),
            ));
        }
        for i in 0..6 {
            if !(lo[i] <= hi[i]) {
                return Err(SimError::Invalid {
                    path: path.to_path_buf(),
                    key: format!("pose.c_m_o_min[{i}]"),
                    reason: format!("{} is above the upper bound {}", lo[i], hi[i]),
                });
            }
        }
        Ok(())
    }

    /// The pose bounds, the base's pose standing in for a missing bound.
    pub fn pose_bounds(&self, base: &Scenario) -> ([f64; 6], [f64; 6]) {
        (
            self.pose.c_m_o_min.unwrap_or(base.target.c_m_o),
            self.pose.c_m_o_max.unwrap_or(base.target.c_m_o),
        )
    }
}

fn check_range(
    bad: &dyn Fn(&str, String) -> SimError,
    key: &str,
    r: Range,
    min: Option<f64>,
) -> Result<(), SimError> {
    let [lo, hi] = r;
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        return Err(bad(
            key,
            format!("[{lo}, {hi}] (must be finite with lo <= hi)"),
        ));
    }
    if let Some(m) = min
        && lo < m
    {
        return Err(bad(key, format!("[{lo}, {hi}] (must be >= {m})")));
    }
    // every drawn value enters a scenario, whose own bounds are at most
    // 1e5 (pixels); 1e6 keeps the draws finite and lets the scenario's
    // check name the exact bound of the key
    if lo.abs().max(hi.abs()) > 1e6 {
        return Err(bad(key, format!("[{lo}, {hi}] (|value| must be <= 1e6)")));
    }
    Ok(())
}

/// How a check names a key and says why its value is refused.
type Bad<'a> = dyn Fn(&str, String) -> SimError + 'a;
