//! `[control]` and `[stop]`: which controller drives the rig, the IBVS law's
//! parameters, the stop rule and the truth tolerances of a convergence.

use serde::{Deserialize, Serialize};
use vs_control::{IbvsConfig, StopRule};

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

/// The `[control]` table: `law` and the keys of vs-control's `IbvsConfig`.
///
/// Read through a table ([`TryFrom<toml::Table>`]): `law` is taken out and
/// the rest must be an `IbvsConfig`, whose unknown keys are refused (serde's
/// `deny_unknown_fields` does not see through `flatten`, which let a typo
/// such as `gian = 0.5` pass in silence).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(try_from = "toml::Table")]
pub struct ControlSpec {
    /// The controller. Default `ibvs`.
    #[serde(default)]
    pub law: ControlLaw,
    /// The IBVS law's parameters.
    #[serde(flatten)]
    pub ibvs: IbvsConfig,
}

impl TryFrom<toml::Table> for ControlSpec {
    type Error = String;

    fn try_from(mut table: toml::Table) -> Result<Self, String> {
        let law = match table.remove("law") {
            Some(v) => v
                .try_into::<ControlLaw>()
                .map_err(|e| format!("`law`: {}", e.message()))?,
            None => ControlLaw::default(),
        };
        let ibvs = toml::Value::Table(table.clone())
            .try_into::<IbvsConfig>()
            .map_err(|e| {
                // name the key: the whole table's error does not (every key
                // has a default, so each can be read alone)
                let key = table.iter().find(|(k, v)| {
                    let mut one = toml::Table::new();
                    one.insert((*k).clone(), (*v).clone());
                    toml::Value::Table(one).try_into::<IbvsConfig>().is_err()
                });
                match key {
                    Some((k, _)) => format!("`{k}`: {}", e.message()),
                    None => e.message().to_string(),
                }
            })?;
        Ok(Self { law, ibvs })
    }
}

/// The `[stop]` table: the law's stop and task-switching rule (its first four
/// keys, vs-control's rule) and the tolerances against the truth that tell a
/// convergence of the real camera from a convergence of the estimate alone
/// ([`crate::record::outcome::RunOutcome::ConvergedOffTarget`]), and how long
/// a run whose predictions converged waits for its unmeasured features
/// ([`crate::record::outcome::RunOutcome::Unconfirmed`]).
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
    /// on predicted features. Default true; `false` is the paper's printed
    /// rule, under which a servo converges on its predictions (10)(11) and a
    /// wrong model stops the camera off target
    /// ([`crate::record::outcome::RunOutcome::ConvergedOffTarget`]).
    pub require_measured: bool,
    /// With `require_measured`: the frames a run waits, once its predictions
    /// have met the rule (`||s - s*|| < eps` for `frames` frames) with features
    /// unmeasured, for the measurements to come back before it ends as
    /// [`crate::record::outcome::RunOutcome::Unconfirmed`] (0: at once; the
    /// frame limit `max_iterations` ends a longer wait first). Default 250: 10 s at the bundled 25 Hz, longer than
    /// the occlusions of the bundled scenarios (the 5 s sheet) and campaigns
    /// (at most 6 s), so that a transient occlusion of a right model ends in a
    /// convergence and an unconfirmed run is one whose points do not return.
    pub unconfirmed_wait: usize,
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
            // the safe rule, not vs-control's default (the paper's)
            require_measured: true,
            unconfirmed_wait: DEFAULT_UNCONFIRMED_WAIT,
        }
    }
}

/// The default `[stop] unconfirmed_wait`, frames ([`StopSpec::unconfirmed_wait`]).
pub const DEFAULT_UNCONFIRMED_WAIT: usize = 250;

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
}
