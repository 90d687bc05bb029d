//! The strategies a campaign compares. A strategy is a composition: the
//! estimator's scheme (vs-predict's [`Scheme`], or the iterated virtual
//! visual servoing of the campaign's `[vvs]` table), what the law does with
//! the unmeasured features ([`MissingPolicy`]) and the controller
//! ([`ControlLaw`]). Its one name comes from [`Strategy::name`] and is read
//! back by [`Strategy::from_name`]:
//!
//! - a scheme's name (`Scheme::name`, e.g. `pose_pred_pose_corr`,
//!   `pose_pred_recovery_corr_tukey`): that scheme, prediction in the law,
//!   the IBVS law;
//! - `pose_pred_vvs_corr`: the exact pose prediction (8) and (10)(11) iterated
//!   as virtual visual servoing with the campaign's [`VvsSpec`];
//! - `drop` and `weight`: the baselines that use no prediction in the law
//!   (their estimator, prediction (4)(5) and correction (9), only shows in the
//!   prediction error columns), and `mpc`: the visibility-constrained
//!   predictive controller on the paper's eye-in-hand scheme;
//! - `pose_pred_filter` and `mpc_filter`: the pose filter
//!   (`pose_pred_filter_corr`) under the IBVS law and under the predictive
//!   controller;
//! - any other composition: the estimator's name followed by `+drop` or
//!   `+weight` and `+mpc` (e.g. `pose_pred_recovery_corr+mpc`).

use crate::scenario::ControlLaw;
use serde::{Deserialize, Serialize};
use vs_control::MissingPolicy;
use vs_predict::{Correction, PoseIntegrator, Prediction, Scheme};

/// Iterated VVS correction: (10)(11) repeated up to `iterations` times per
/// frame (the `pose_pred_vvs_corr` strategy, the campaign's `[vvs]` table).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VvsSpec {
    /// Gauss-Newton iterations per frame (>= 1). Default 5.
    pub iterations: usize,
    /// RMS reprojection residual below which the iterations stop (normalized,
    /// >= 0). Default 1e-12.
    pub tolerance: f64,
}

impl Default for VvsSpec {
    fn default() -> Self {
        Self {
            iterations: 5,
            tolerance: 1e-12,
        }
    }
}

/// The estimator of a strategy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StrategyScheme {
    /// This scheme.
    Fixed(Scheme),
    /// Prediction of the pose (8), exact integrator, correction (10)(11)
    /// iterated as virtual visual servoing with the campaign's [`VvsSpec`].
    Vvs,
}

/// One way of servoing with missing features: an estimator, a policy for
/// the unmeasured features and a controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Strategy {
    /// The estimator's scheme.
    pub scheme: StrategyScheme,
    /// What the law does with the unmeasured features.
    pub missing: MissingPolicy,
    /// The controller.
    pub law: ControlLaw,
}

/// The name of the iterated VVS estimator.
const VVS: &str = "pose_pred_vvs_corr";

/// The short names: a name, the estimator and policy it stands for, the
/// controller.
const ALIASES: [(&str, Scheme, MissingPolicy, ControlLaw); 5] = [
    (
        "drop",
        Scheme::IMAGE_PRED_IMAGE_CORR,
        MissingPolicy::Drop,
        ControlLaw::Ibvs,
    ),
    (
        "weight",
        Scheme::IMAGE_PRED_IMAGE_CORR,
        MissingPolicy::Weight,
        ControlLaw::Ibvs,
    ),
    (
        "mpc",
        Scheme::POSE_PRED_POSE_CORR,
        MissingPolicy::Predict,
        ControlLaw::Mpc,
    ),
    (
        "pose_pred_filter",
        Scheme::POSE_PRED_FILTER_CORR,
        MissingPolicy::Predict,
        ControlLaw::Ibvs,
    ),
    (
        "mpc_filter",
        Scheme::POSE_PRED_FILTER_CORR,
        MissingPolicy::Predict,
        ControlLaw::Mpc,
    ),
];

impl Strategy {
    /// A scheme with prediction in the law (14) and the IBVS law.
    pub const fn with_scheme(scheme: Scheme) -> Strategy {
        Strategy {
            scheme: StrategyScheme::Fixed(scheme),
            missing: MissingPolicy::Predict,
            law: ControlLaw::Ibvs,
        }
    }

    /// Prediction in the image (4)(5), correction (9).
    pub const IMAGE_PRED_IMAGE_CORR: Strategy = Self::with_scheme(Scheme::IMAGE_PRED_IMAGE_CORR);
    /// Prediction in the image (4)(5), correction (10)(11).
    pub const IMAGE_PRED_POSE_CORR: Strategy = Self::with_scheme(Scheme::IMAGE_PRED_POSE_CORR);
    /// Prediction of the pose (8), exact integrator, correction (9).
    pub const POSE_PRED_IMAGE_CORR: Strategy = Self::with_scheme(Scheme::POSE_PRED_IMAGE_CORR);
    /// Prediction of the pose (8), exact integrator, correction (10)(11) with
    /// one Gauss-Newton iteration: the paper's eye-in-hand scheme.
    pub const POSE_PRED_POSE_CORR: Strategy = Self::with_scheme(Scheme::POSE_PRED_POSE_CORR);
    /// Prediction of the pose (8), correction (10)(11) iterated as virtual
    /// visual servoing ([`VvsSpec`]).
    pub const POSE_PRED_VVS_CORR: Strategy = Strategy {
        scheme: StrategyScheme::Vvs,
        missing: MissingPolicy::Predict,
        law: ControlLaw::Ibvs,
    };
    /// Prediction of the pose (8), correction (10)(11) with one step per frame
    /// under step control and closed-form (re)initialisation
    /// ([`Correction::IMAGE_POSE_RECOVERY`]).
    pub const POSE_PRED_RECOVERY_CORR: Strategy =
        Self::with_scheme(Scheme::POSE_PRED_RECOVERY_CORR);
    /// The law drops the unmeasured features' rows (vs-control's
    /// [`MissingPolicy::Drop`]); it stops with fewer than 3 measured points.
    pub const DROP: Strategy = Strategy {
        scheme: StrategyScheme::Fixed(ALIASES[0].1),
        missing: ALIASES[0].2,
        law: ALIASES[0].3,
    };
    /// The law weights the features by their distance to the window border
    /// (vs-control's [`MissingPolicy::Weight`], Garcia-Aracil et al. 2005).
    pub const WEIGHT: Strategy = Strategy {
        scheme: StrategyScheme::Fixed(ALIASES[1].1),
        missing: ALIASES[1].2,
        law: ALIASES[1].3,
    };
    /// The predictive controller of vs-mpc (the base scenario's `[mpc]`
    /// options) on prediction of the pose (8) and correction (10)(11), the
    /// law (14) with prediction as its fallback.
    pub const MPC: Strategy = Strategy {
        scheme: StrategyScheme::Fixed(ALIASES[2].1),
        missing: ALIASES[2].2,
        law: ALIASES[2].3,
    };

    /// The pose filter ([`Scheme::POSE_PRED_FILTER_CORR`]) under the IBVS law.
    pub const POSE_PRED_FILTER: Strategy = Strategy {
        scheme: StrategyScheme::Fixed(ALIASES[3].1),
        missing: ALIASES[3].2,
        law: ALIASES[3].3,
    };
    /// The pose filter under the predictive controller.
    pub const MPC_FILTER: Strategy = Strategy {
        scheme: StrategyScheme::Fixed(ALIASES[4].1),
        missing: ALIASES[4].2,
        law: ALIASES[4].3,
    };

    /// The named strategies, in the default table order.
    pub const ALL: [Strategy; 11] = [
        Self::IMAGE_PRED_IMAGE_CORR,
        Self::IMAGE_PRED_POSE_CORR,
        Self::POSE_PRED_IMAGE_CORR,
        Self::POSE_PRED_POSE_CORR,
        Self::POSE_PRED_VVS_CORR,
        Self::POSE_PRED_RECOVERY_CORR,
        Self::DROP,
        Self::WEIGHT,
        Self::MPC,
        Self::POSE_PRED_FILTER,
        Self::MPC_FILTER,
    ];

    /// The strategy's name, as written in campaign files and CSV rows (see
    /// the module's docs); [`Self::from_name`] is its inverse.
    pub fn name(&self) -> String {
        let alias = ALIASES.iter().find(|(_, scheme, missing, law)| {
            self.scheme == StrategyScheme::Fixed(*scheme)
                && self.missing == *missing
                && self.law == *law
        });
        if let Some((name, ..)) = alias {
            return (*name).to_string();
        }
        let mut name = match self.scheme {
            StrategyScheme::Fixed(s) => s.name(),
            StrategyScheme::Vvs => VVS.to_string(),
        };
        match self.missing {
            MissingPolicy::Predict => {}
            MissingPolicy::Drop => name.push_str("+drop"),
            MissingPolicy::Weight => name.push_str("+weight"),
        }
        if self.law == ControlLaw::Mpc {
            name.push_str("+mpc");
        }
        name
    }

    /// The strategy of a [`Self::name`]; `None` for any other text (also a
    /// composition written other than its name, such as
    /// `image_pred_image_corr+drop` for `drop`).
    pub fn from_name(name: &str) -> Option<Strategy> {
        let mut parts = name.split('+');
        let first = parts.next()?;
        let mut strategy = if let Some((_, scheme, missing, law)) =
            ALIASES.iter().find(|(alias, ..)| *alias == first)
        {
            Strategy {
                scheme: StrategyScheme::Fixed(*scheme),
                missing: *missing,
                law: *law,
            }
        } else if first == VVS {
            Self::POSE_PRED_VVS_CORR
        } else {
            Self::with_scheme(Scheme::from_name(first)?)
        };
        for part in parts {
            match part {
                "drop" => strategy.missing = MissingPolicy::Drop,
                "weight" => strategy.missing = MissingPolicy::Weight,
                "mpc" => strategy.law = ControlLaw::Mpc,
                _ => return None,
            }
        }
        // one name per strategy: anything but the canonical spelling is refused
        (strategy.name() == name).then_some(strategy)
    }

    /// The estimator's scheme, the VVS one from the campaign's `vvs`.
    pub fn scheme(&self, vvs: &VvsSpec) -> Scheme {
        match self.scheme {
            StrategyScheme::Fixed(s) => s,
            StrategyScheme::Vvs => Scheme {
                prediction: Prediction::Pose(PoseIntegrator::Exact),
                correction: Correction::ImagePose {
                    iterations: vvs.iterations,
                    tolerance: vvs.tolerance,
                    robust: None,
                    recovery: false,
                },
            },
        }
    }

    /// What the law does with the unmeasured features.
    pub fn missing(&self) -> MissingPolicy {
        self.missing
    }

    /// The controller: the predictive one or the IBVS law.
    pub fn law(&self) -> ControlLaw {
        self.law
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::{Just, any, prop_assert_eq, prop_oneof, proptest};

    #[test]
    fn names_round_trip() {
        let names: Vec<String> = Strategy::ALL.iter().map(Strategy::name).collect();
        // the names campaign files and CSV rows have always used
        assert_eq!(
            names,
            [
                "image_pred_image_corr",
                "image_pred_pose_corr",
                "pose_pred_image_corr",
                "pose_pred_pose_corr",
                "pose_pred_vvs_corr",
                "pose_pred_recovery_corr",
                "drop",
                "weight",
                "mpc",
                "pose_pred_filter",
                "mpc_filter",
            ]
        );
        for s in Strategy::ALL {
            assert_eq!(Strategy::from_name(&s.name()), Some(s));
        }
        for bad in [
            "predict",
            "image_pred_image_corr+drop",
            "pose_pred_pose_corr+mpc",
            "mpc+mpc",
            "pose_pred_pose_corr+mpc+drop",
            "pose_pred_pose_corr+",
            "pose_pred_filter_corr",
            "pose_pred_filter_corr+mpc",
        ] {
            assert_eq!(Strategy::from_name(bad), None, "{bad}");
        }
        assert_eq!(
            Strategy::from_name("pose_pred_recovery_corr_tukey+drop+mpc"),
            Some(Strategy {
                scheme: StrategyScheme::Fixed(Scheme {
                    prediction: Prediction::Pose(PoseIntegrator::Exact),
                    correction: Correction::ImagePose {
                        iterations: 1,
                        tolerance: 0.0,
                        robust: Some(vs_geom::MEstimator::Tukey),
                        recovery: true,
                    },
                }),
                missing: MissingPolicy::Drop,
                law: ControlLaw::Mpc,
            })
        );
    }

    proptest! {
        /// Every composition of a named scheme (or VVS), a policy and a
        /// controller has a name that reads back to it.
        #[test]
        fn compositions_round_trip(
            i in 0..Scheme::NAMED.len() + 1,
            missing in prop_oneof![
                Just(MissingPolicy::Predict),
                Just(MissingPolicy::Drop),
                Just(MissingPolicy::Weight),
            ],
            mpc in any::<bool>(),
        ) {
            let scheme = Scheme::NAMED
                .get(i)
                .map_or(StrategyScheme::Vvs, |(_, s)| StrategyScheme::Fixed(*s));
            let law = if mpc { ControlLaw::Mpc } else { ControlLaw::Ibvs };
            let s = Strategy { scheme, missing, law };
            prop_assert_eq!(Strategy::from_name(&s.name()), Some(s), "{}", s.name());
        }
    }

    #[test]
    fn baselines_ignore_predictions_and_vvs_iterates() {
        let vvs = VvsSpec::default();
        assert_eq!(Strategy::DROP.missing(), MissingPolicy::Drop);
        assert_eq!(Strategy::WEIGHT.missing(), MissingPolicy::Weight);
        assert_eq!(
            Strategy::POSE_PRED_POSE_CORR.missing(),
            MissingPolicy::Predict
        );
        assert_eq!(Strategy::MPC.law(), ControlLaw::Mpc);
        assert_eq!(
            Strategy::POSE_PRED_VVS_CORR.scheme(&vvs).correction,
            Correction::ImagePose {
                iterations: 5,
                tolerance: 1e-12,
                robust: None,
                recovery: false,
            }
        );
        assert_eq!(
            Strategy::POSE_PRED_POSE_CORR.scheme(&vvs),
            Scheme::POSE_PRED_POSE_CORR
        );
        assert_eq!(Strategy::DROP.scheme(&vvs), Scheme::IMAGE_PRED_IMAGE_CORR);
    }
}
