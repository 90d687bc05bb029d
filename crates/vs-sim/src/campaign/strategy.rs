//! The strategies a campaign compares: the paper's four prediction/correction
//! schemes, iterated virtual visual servoing, the DROP and WEIGHT baselines
//! that use no prediction in the control law, and the visibility-constrained
//! predictive controller.

use crate::campaign::spec::VvsSpec;
use crate::scenario::ControlLaw;
use vs_control::MissingPolicy;
use vs_predict::{Correction, PoseIntegrator, Prediction, Scheme};

/// One way of servoing with missing features.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Strategy {
    /// Prediction in the image (4)(5), correction (9).
    ImagePredImageCorr,
    /// Prediction in the image (4)(5), correction (10)(11).
    ImagePredPoseCorr,
    /// Prediction of the pose (8), exact integrator, correction (9).
    PosePredImageCorr,
    /// Prediction of the pose (8), exact integrator, correction (10)(11) with
    /// one Gauss-Newton iteration: the paper's eye-in-hand scheme.
    PosePredPoseCorr,
    /// Prediction of the pose (8), correction (10)(11) iterated as virtual
    /// visual servoing ([`VvsSpec`]).
    PosePredVvsCorr,
    /// Prediction of the pose (8), correction (10)(11) with one step per frame
    /// under step control and closed-form (re)initialisation
    /// ([`Correction::IMAGE_POSE_RECOVERY`]).
    PosePredRecoveryCorr,
    /// The law drops the unmeasured features' rows (vs-control's
    /// [`MissingPolicy::Drop`]); it stops with fewer than 3 measured points.
    Drop,
    /// The law weights the features by their distance to the window border
    /// (vs-control's [`MissingPolicy::Weight`], Garcia-Aracil et al. 2005).
    Weight,
    /// The predictive controller of vs-mpc (the base scenario's `[mpc]`
    /// options) on prediction of the pose (8) and correction (10)(11), the
    /// law (14) with prediction as its fallback.
    Mpc,
}

impl Strategy {
    /// Every strategy, in the default table order.
    pub const ALL: [Strategy; 9] = [
        Strategy::ImagePredImageCorr,
        Strategy::ImagePredPoseCorr,
        Strategy::PosePredImageCorr,
        Strategy::PosePredPoseCorr,
        Strategy::PosePredVvsCorr,
        Strategy::PosePredRecoveryCorr,
        Strategy::Drop,
        Strategy::Weight,
        Strategy::Mpc,
    ];

    /// The names of [`Self::ALL`], as written in campaign files and CSV rows.
    pub const NAMES: [&'static str; 9] = [
        "image_pred_image_corr",
        "image_pred_pose_corr",
        "pose_pred_image_corr",
        "pose_pred_pose_corr",
        "pose_pred_vvs_corr",
        "pose_pred_recovery_corr",
        "drop",
        "weight",
        "mpc",
    ];

    /// The name of the strategy (see [`Self::NAMES`]).
    pub fn name(&self) -> &'static str {
        let i = Self::ALL.iter().position(|s| s == self).unwrap_or(0);
        Self::NAMES[i]
    }

    /// The strategy of a name; `None` for an unknown one.
    pub fn from_name(name: &str) -> Option<Strategy> {
        Self::NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| Self::ALL[i])
    }

    /// The estimator's scheme. DROP and WEIGHT run prediction in the image
    /// (4)(5) and correction (9): the law ignores the unmeasured features, so
    /// the scheme only shows in the prediction error columns.
    pub fn scheme(&self, vvs: &VvsSpec) -> Scheme {
        match self {
            Strategy::ImagePredImageCorr | Strategy::Drop | Strategy::Weight => {
                Scheme::IMAGE_PRED_IMAGE_CORR
            }
            Strategy::ImagePredPoseCorr => Scheme::IMAGE_PRED_POSE_CORR,
            Strategy::PosePredImageCorr => Scheme::POSE_PRED_IMAGE_CORR,
            Strategy::PosePredPoseCorr | Strategy::Mpc => Scheme::POSE_PRED_POSE_CORR,
            Strategy::PosePredVvsCorr => Scheme {
                prediction: Prediction::Pose(PoseIntegrator::Exact),
                correction: Correction::ImagePose {
                    iterations: vvs.iterations,
                    tolerance: vvs.tolerance,
                    robust: None,
                    recovery: false,
                },
            },
            Strategy::PosePredRecoveryCorr => Scheme {
                prediction: Prediction::Pose(PoseIntegrator::Exact),
                correction: Correction::IMAGE_POSE_RECOVERY,
            },
        }
    }

    /// What the law does with the unmeasured features.
    pub fn missing(&self) -> MissingPolicy {
        match self {
            Strategy::Drop => MissingPolicy::Drop,
            Strategy::Weight => MissingPolicy::Weight,
            _ => MissingPolicy::Predict,
        }
    }

    /// The controller: the predictive one for [`Strategy::Mpc`], the IBVS
    /// law otherwise.
    pub fn law(&self) -> ControlLaw {
        match self {
            Strategy::Mpc => ControlLaw::Mpc,
            _ => ControlLaw::Ibvs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for s in Strategy::ALL {
            assert_eq!(Strategy::from_name(s.name()), Some(s));
        }
        assert_eq!(Strategy::from_name("predict"), None);
    }

    #[test]
    fn baselines_ignore_predictions_and_vvs_iterates() {
        let vvs = VvsSpec::default();
        assert_eq!(Strategy::Drop.missing(), MissingPolicy::Drop);
        assert_eq!(Strategy::Weight.missing(), MissingPolicy::Weight);
        assert_eq!(Strategy::PosePredPoseCorr.missing(), MissingPolicy::Predict);
        assert_eq!(
            Strategy::PosePredVvsCorr.scheme(&vvs).correction,
            Correction::ImagePose {
                iterations: 5,
                tolerance: 1e-12,
                robust: None,
                recovery: false,
            }
        );
        assert_eq!(
            Strategy::PosePredPoseCorr.scheme(&vvs),
            Scheme::POSE_PRED_POSE_CORR
        );
    }
}
