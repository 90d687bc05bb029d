//! The parameters of the law: interaction-matrix choice, inverse, missing-feature
//! policy, gain, saturation, continuity, weighting window.

use crate::error::{ControlError, Result};
use crate::gain::Gain;
use serde::{Deserialize, Serialize};
use vs_geom::{CameraIntrinsics, DEFAULT_RCOND, ImageWindow};

/// Which interaction matrix `Lhat` the law (14)(15) inverts (ViSP's
/// `vpServo::DESIRED`, `CURRENT`, `MEAN`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InteractionChoice {
    /// `Lhat = L(s*, Z*)`, eq (3) at the desired features and depths; its
    /// inverse is computed once per task, at construction. The paper's choice.
    #[default]
    Desired,
    /// `Lhat = L(s, Z)` from the frame's estimate (measured or predicted `s`,
    /// estimated `Z`).
    Current,
    /// `Lhat = (L(s, Z) + L(s*, Z*)) / 2`.
    Mean,
}

/// What the law does with the features the estimator marks as unmeasured.
///
/// `Drop` and `Weight` are the baselines the paper's prediction is compared with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissingPolicy {
    /// Use every feature, measured or predicted (the estimator's value stands
    /// in for a missing measurement): the paper's scheme.
    #[default]
    Predict,
    /// Remove the rows of unmeasured features: `v = -lambda (S L)^+ S e` with
    /// `S` the 0/1 selection. Fewer than [`IbvsConfig::min_points`] measured
    /// features end the run with [`crate::StopOutcome::TooFewFeatures`].
    Drop,
    /// The continuous visibility weighting of Garcia-Aracil et al. (2005):
    /// `v = -lambda (W L)^+ W e`, `W = diag(w_i, w_i)` per feature, `w_i` from
    /// [`crate::visibility_weight`] (0 for unmeasured features). Its parameters
    /// are [`IbvsConfig::weight_window`], [`IbvsConfig::camera`] and
    /// [`IbvsConfig::weight_border`].
    Weight,
}

/// How `Lhat^+` is computed.
/// Unknown keys inside a variant (`dls = { mu = 0.01, muu = 3 }`) are refused.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Inverse {
    /// Moore-Penrose pseudo-inverse: singular values `sigma_i <= rcond sigma_max`
    /// are dropped (`rcond` finite, in `[0, 1)`; ViSP's default 1e-6).
    ///
    /// Computed, except for the precomputed `L*^+` of an all-measured
    /// `Desired` task, by solving the 6 x 6 normal equations
    /// `(A^T A) q = A^T b` (`A = W Lhat`, `b = W e`) with an `L D L^T`
    /// factorisation; that squares the conditioning, so `q` is accurate to
    /// about `cond(A)^2 eps` relative (1e-8 at `cond(A)` = 1e4), not the
    /// `cond(A) eps` of an SVD. When a pivot ratio falls below
    /// `max(1e-8, rcond^2)` (`vs_geom::FAST_PATH_MIN_PIVOT_RATIO`, about
    /// `cond(A)` = 1e4) it falls back to the SVD pseudo-inverse with threshold
    /// `rcond` (the path taken is reported in `ControlOutput::solve`). A
    /// singular value below `rcond sigma_max` whose pivots still pass is solved
    /// as full rank, not dropped.
    Pinv {
        /// Relative singular-value threshold (no unit).
        rcond: f64,
    },
    /// Damped least squares, `Lhat^# = (Lhat^T Lhat + mu^2 I)^-1 Lhat^T`
    /// (`mu` finite, > 0, in the units of `Lhat`'s singular values: 1/m for the
    /// translation columns at the working depth).
    Dls {
        /// The damping `mu`.
        mu: f64,
    },
}

impl Default for Inverse {
    /// `Pinv { rcond: 1e-6 }` ([`vs_geom::DEFAULT_RCOND`]).
    fn default() -> Self {
        Inverse::Pinv {
            rcond: DEFAULT_RCOND,
        }
    }
}

impl Inverse {
    /// Checks the domain of the parameter.
    pub fn validate(&self) -> Result<()> {
        match *self {
            Inverse::Pinv { rcond } if !(rcond.is_finite() && (0.0..1.0).contains(&rcond)) => {
                Err(ControlError::InvalidParameter {
                    what: "inverse.rcond",
                    value: rcond,
                    reason: "must be finite, in [0, 1)",
                })
            }
            Inverse::Dls { mu } if !(mu.is_finite() && mu > 0.0) => {
                Err(ControlError::InvalidParameter {
                    what: "inverse.mu",
                    value: mu,
                    reason: "must be finite and > 0",
                })
            }
            _ => Ok(()),
        }
    }
}

/// The parameters of an [`crate::Ibvs`] law. Plain data: build it with
/// `IbvsConfig { gain: .., ..Default::default() }` or read it with serde
/// (unknown keys are refused, missing keys take their default).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IbvsConfig {
    /// The gain `lambda`, 1/s. Default `Constant(0.5)`.
    pub gain: Gain,
    /// Which `Lhat`. Default `Desired` (the paper's choice).
    pub interaction: InteractionChoice,
    /// How `Lhat^+` is computed. Default `Pinv { rcond: 1e-6 }`.
    pub inverse: Inverse,
    /// What to do with unmeasured features. Default `Predict` (the paper).
    pub missing: MissingPolicy,
    /// Per-axis limit on the translational velocity, m/s; the twist is scaled
    /// by one factor so that its direction is kept ([`vs_geom::Twist::saturated`]).
    /// `0` (or infinity) disables it. Default 1.0 (ViSP's simulated camera).
    pub v_max: f64,
    /// Per-axis limit on the angular velocity, rad/s, same factor as `v_max`.
    /// `0` disables it. Default pi/2 (ViSP's simulated camera).
    pub w_max: f64,
    /// Continuity at each task start: when `Some(mu)`, the law becomes
    /// `v = -lambda (Lhat^+ e - Lhat^+ e(0) exp(-mu (t - t0)))`, with `t0` and
    /// `Lhat^+ e(0)` taken at the task's first frame, so that the twist starts
    /// from zero. `mu` in 1/s (finite, > 0). Default `None`.
    pub continuity_mu: Option<f64>,
    /// The window of the `Weight` policy, pixels. `None`: the whole image of
    /// `camera`. Default `None`.
    pub weight_window: Option<ImageWindow>,
    /// Intrinsics converting the features to pixels for the `Weight` policy.
    /// Default [`CameraIntrinsics::default`] (640 x 480, px = py = 800).
    pub camera: CameraIntrinsics,
    /// Width of the band inside the window's border over which a feature's
    /// weight falls from 1 to 0, pixels (finite, > 0). Default 20.
    pub weight_border: f64,
    /// Fewer usable features than this (measured ones for `Drop`, non-zero
    /// weights for `Weight`) ends the run with
    /// [`crate::StopOutcome::TooFewFeatures`]; must be >= 1. Default 3 (three
    /// points are the fewest that constrain the six degrees of freedom).
    pub min_points: usize,
}

impl Default for IbvsConfig {
    fn default() -> Self {
        Self {
            gain: Gain::default(),
            interaction: InteractionChoice::default(),
            inverse: Inverse::default(),
            missing: MissingPolicy::default(),
            v_max: 1.0,
            w_max: core::f64::consts::FRAC_PI_2,
            continuity_mu: None,
            weight_window: None,
            camera: CameraIntrinsics::default(),
            weight_border: 20.0,
            min_points: 3,
        }
    }
}

impl IbvsConfig {
    /// Checks every field against the domain given in its docs.
    pub fn validate(&self) -> Result<()> {
        self.gain.validate()?;
        self.inverse.validate()?;
        for (what, value) in [("v_max", self.v_max), ("w_max", self.w_max)] {
            if value.is_nan() || value < 0.0 {
                return Err(ControlError::InvalidParameter {
                    what,
                    value,
                    reason: "must be >= 0 (0 or infinity disables the limit)",
                });
            }
        }
        if let Some(mu) = self.continuity_mu
            && !(mu.is_finite() && mu > 0.0)
        {
            return Err(ControlError::InvalidParameter {
                what: "continuity_mu",
                value: mu,
                reason: "must be finite and > 0",
            });
        }
        if self.min_points == 0 {
            return Err(ControlError::InvalidParameter {
                what: "min_points",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        // The `Weight` policy's parameters are checked whatever the policy: a
        // NaN given for one of them is a mistake even where it goes unused
        // (`weight_border = nan` with `missing = "predict"` was accepted).
        self.camera.validate()?;
        if let Some(w) = &self.weight_window {
            w.validate()?;
        }
        if !(self.weight_border.is_finite() && self.weight_border > 0.0) {
            return Err(ControlError::InvalidParameter {
                what: "weight_border",
                value: self.weight_border,
                reason: "must be finite and > 0 (pixels)",
            });
        }
        Ok(())
    }

    /// The window of the `Weight` policy: `weight_window`, or the whole image.
    pub fn window(&self) -> ImageWindow {
        self.weight_window
            .unwrap_or_else(|| self.camera.full_window())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate() {
        assert!(IbvsConfig::default().validate().is_ok());
        let c = IbvsConfig {
            missing: MissingPolicy::Weight,
            ..Default::default()
        };
        assert!(c.validate().is_ok());
    }

    /// A key unknown inside a gain's or an inverse's table is refused, as at
    /// the top of the table (a misspelt `slope_at_zer` was dropped in silence).
    #[test]
    fn unknown_keys_inside_variants_are_refused() {
        for (text, key) in [
            (
                "gain = { adaptive = { at_zero = 4.0, at_infinity = 0.4, slope_at_zero = 30.0, typo = 1.0 } }",
                "typo",
            ),
            ("inverse = { dls = { mu = 0.01, muu = 3.0 } }", "muu"),
            ("inverse = { pinv = { rcond = 1e-6, tol = 1.0 } }", "tol"),
        ] {
            let err = toml::from_str::<IbvsConfig>(text).err();
            let msg = err.map(|e| e.to_string()).unwrap_or_default();
            assert!(
                msg.contains(&format!("keys in table: {key}")),
                "{text}: {msg}"
            );
        }
        let ok = "gain = { adaptive = { at_zero = 4.0, at_infinity = 0.4, slope_at_zero = 30.0 } }";
        assert!(toml::from_str::<IbvsConfig>(ok).is_ok());
    }

    #[test]
    fn bad_fields_are_named() {
        let bad = [
            IbvsConfig {
                inverse: Inverse::Pinv { rcond: 1.5 },
                ..Default::default()
            },
            IbvsConfig {
                inverse: Inverse::Dls { mu: 0.0 },
                ..Default::default()
            },
            IbvsConfig {
                v_max: -1.0,
                ..Default::default()
            },
            IbvsConfig {
                continuity_mu: Some(f64::NAN),
                ..Default::default()
            },
            IbvsConfig {
                min_points: 0,
                ..Default::default()
            },
            IbvsConfig {
                missing: MissingPolicy::Weight,
                weight_border: 0.0,
                ..Default::default()
            },
            // unused by the policy, still refused
            IbvsConfig {
                weight_border: f64::NAN,
                ..Default::default()
            },
        ];
        let names = [
            "inverse.rcond",
            "inverse.mu",
            "v_max",
            "continuity_mu",
            "min_points",
            "weight_border",
            "weight_border",
        ];
        for (c, name) in bad.iter().zip(names) {
            match c.validate() {
                Err(ControlError::InvalidParameter { what, .. }) => assert_eq!(what, name),
                other => panic!("{name}: {other:?}"),
            }
        }
    }
}
