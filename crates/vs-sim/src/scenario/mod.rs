//! Scenario files (TOML): the rig, the target, the tasks, visibility, noise,
//! calibration errors, the estimator scheme and the control law.
//!
//! The format is documented in `docs/scenarios.md`; unknown keys are refused
//! everywhere, and errors name the file, the line and the key.

pub mod bundled;
mod control;
pub mod exact;
mod filter;
pub mod limits;
mod measurement;
mod rig;
mod validate;
mod visibility;

pub use control::{ControlLaw, ControlSpec, StopSpec};
pub use filter::{FilterRobust, FilterSpec};
pub use measurement::{
    CalibrationSpec, MeasurementMode, MeasurementSpec, NoiseSpec, PoseError, TrackerKind,
};
pub use rig::{RigSpec, TargetSpec, TaskSpec};
pub use visibility::{OccluderSpec, SheetFrame, SheetSpec, VisibilitySpec};

use crate::error::SimError;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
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
    /// How the run is expected to end: an outcome label
    /// ([`crate::RunOutcome::LABELS`], e.g. `expect = "converged"`) or a list
    /// of accepted labels (`expect = ["iteration_limit", "diverged"]`: the
    /// paper's failing scheme). The suite and `vs-sim run` exit 0 when every
    /// run ends as its scenario expects. Default: `converged`
    /// ([`Scenario::expected`]).
    #[serde(
        default,
        deserialize_with = "expect_labels",
        skip_serializing_if = "Option::is_none"
    )]
    pub expect: Option<Vec<String>>,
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
    #[serde(default, deserialize_with = "rig::rig_spec")]
    pub rig: RigSpec,
    /// Prediction and correction (vs-predict's `Scheme`). Default
    /// `pose_pred_filter_corr`, the estimator that learns from every point
    /// and cannot be led off by a wrong PnP root; the paper's schemes are
    /// written by name.
    #[serde(default = "default_scheme")]
    pub scheme: Scheme,
    /// The pose filter's parameters (`[filter]`), read only with the filter
    /// correction (`scheme = "pose_pred_filter_corr"`); absent: the defaults
    /// of [`FilterSpec`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter: Option<FilterSpec>,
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

fn default_scheme() -> Scheme {
    Scheme::POSE_PRED_FILTER_CORR
}

/// `expect`: one label or a list of them (the labels are checked by
/// [`Scenario::validate`], which names the file and the key).
fn expect_labels<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Vec<String>>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum OneOrMany {
        One(String),
        Many(Vec<String>),
    }
    match OneOrMany::deserialize(d) {
        Ok(OneOrMany::One(s)) => Ok(Some(vec![s])),
        Ok(OneOrMany::Many(v)) => Ok(Some(v)),
        Err(_) => Err(serde::de::Error::custom(
            "`expect` takes an outcome label or a list of labels (strings)",
        )),
    }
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

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn from_file(path: &Path) -> Result<(Scenario, PathBuf), SimError> {
        let text = crate::scenario::limits::read_text(path)?;
        let scn = Self::from_str_at(&text, path)?;
        Ok((scn, path.to_path_buf()))
    }

    /// Parses and validates scenario text; `path` names it in errors and
    /// anchors relative URDF paths.
    pub fn from_str_at(text: &str, path: &Path) -> Result<Scenario, SimError> {
        let scn: Scenario = toml::from_str(text).map_err(|e| SimError::toml(path, &e))?;
        scn.validate(path)?;
        Ok(scn)
    }

    /// The outcome labels the run is expected to end with: `expect`, else
    /// `["converged"]`.
    pub fn expected(&self) -> Vec<String> {
        self.expect
            .clone()
            .unwrap_or_else(|| vec!["converged".to_string()])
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

    /// The pose filter's parameters: `[filter]` with the defaults drawn
    /// from the camera, the period and `[noise]` ([`FilterSpec::config`]).
    pub fn filter_config(&self) -> vs_predict::FilterConfig {
        self.filter.clone().unwrap_or_default().config(
            self.camera.px.min(self.camera.py),
            self.period,
            self.noise.pixel_sigma,
            self.noise.velocity_sigma,
        )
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
