//! The prediction and correction schemes of the paper, and their four
//! combinations.
//!
//! # Serialized forms (serde, snake_case)
//!
//! In a TOML scenario file:
//!
//! ```toml
//! # the four named combinations are plain tables of the two choices
//! [scheme]
//! prediction = "image"                  # eqs (4)(5)
//! correction = "image"                  # eq (9)
//!
//! [scheme2]
//! prediction = { pose = "exact" }       # eq (8), exact SE(3) exponential
//! # prediction = { pose = "euler" }     # eq (8), the paper's first-order update
//! correction = { image_pose = { iterations = 1, tolerance = 0.0 } }   # eqs (10)(11)
//! # correction = { image_pose = {} }    # the same: iterations = 1, tolerance = 0 by default
//! # correction = { image_pose = { recovery = true, robust = "tukey" } }
//! #   step control, closed-form (re)initialisation, Tukey weights
//! ```
//!
//! In JSON: `{"prediction": "image", "correction": {"image_pose": {"iterations": 1,
//! "tolerance": 0.0}}}` and `{"prediction": {"pose": "exact"}, ...}`. Unknown
//! keys are refused. A scheme can also be named by [`Scheme::name`] and parsed
//! back with [`Scheme::from_name`] (or `str::parse`).

use crate::error::{PredictError, Result};
use serde::{Deserialize, Serialize};
use vs_geom::MEstimator;

/// How the model is propagated between frames, from the camera twist.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Prediction {
    /// Eqs (4)(5): Euler steps of `s_m` and `Z_m` with `L_s` (3) and `L_Z` (7);
    /// no pose, no 3D model needed.
    Image,
    /// Eq (8): the pose model `cMo_m` is integrated, then `s_m = f_s(x_m)`,
    /// `Z_m = f_Z(x_m)`.
    Pose(PoseIntegrator),
}

/// How eq (8) integrates the pose model over one frame period.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseIntegrator {
    /// The paper's first-order update on the 6-vector, frames made consistent:
    /// the state is `x = (o t_c, theta u(oRc))` of `oMc`,
    /// `x <- x + tau [oRc, 0; 0, L_omega(theta u(cRo))] c_v`
    /// ([`vs_geom::o_m_c_rate`]). Error O(tau) per unit time.
    Euler,
    /// The exact motion for a twist held constant over the period:
    /// `cMo <- exp(-tau c_v^) cMo` ([`vs_geom::Twist::exp`]).
    Exact,
}

/// How the model is corrected when measurements arrive.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Correction {
    /// Eq (9): `s_m <- s` for the measured features; depths and pose untouched.
    Image,
    /// Eqs (10)(11): the camera displacement `delta = L_s^+ (s - f_s(x_m))`
    /// over the measured rows corrects the pose model,
    /// `cMo_m <- exp(-delta^) cMo_m`; then `s_m <- s`, `Z_m <- f_Z(x_m)`.
    ImagePose {
        /// Gauss-Newton (virtual visual servoing) iterations per frame, at
        /// least 1; 1 is the paper. Default 1.
        #[serde(default = "default_iterations")]
        iterations: usize,
        /// Iterations stop early once the RMS reprojection residual over the
        /// measured features is at or below this (normalized units, >= 0).
        /// Default 0 (never stop early).
        #[serde(default)]
        tolerance: f64,
        /// M-estimator weights on the measured points (scale from their median
        /// absolute deviation, as ViSP's `vpRobust`), so that a wrong
        /// association or a gross outlier does not drag the pose model:
        /// `robust = "tukey"` or `"huber"`. Default none (least squares).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        robust: Option<MEstimator>,
        /// A correction that cannot get lost: each update is accepted only when
        /// it lowers the reprojection error of the visible points (a
        /// backtracking line search along the Gauss-Newton step), and the pose
        /// model is solved in closed form ([`vs_geom::solve_pnp`]) at the first
        /// frame with enough points, after updates were refused some frames in
        /// a row, or when the residual says the model is inconsistent (see
        /// [`crate::PoseCorrectionThresholds`]). Default false: the paper's
        /// plain step.
        #[serde(default, skip_serializing_if = "core::ops::Not::not")]
        recovery: bool,
    },
}

fn default_iterations() -> usize {
    1
}

/// Most Gauss-Newton iterations per frame of [`Correction::ImagePose`]: each
/// costs one pass over the measured points, and the iteration converges
/// quadratically near the solution, so a few are enough; the bound keeps a
/// frame's time bounded whatever the tolerance.
pub const MAX_CORRECTION_ITERATIONS: usize = 100;

impl Correction {
    /// The paper's (10)(11): one iteration per frame.
    pub const IMAGE_POSE: Correction = Correction::ImagePose {
        iterations: 1,
        tolerance: 0.0,
        robust: None,
        recovery: false,
    };

    /// (10)(11) with one iteration per frame, step control and closed-form
    /// (re)initialisation (`recovery`), least squares.
    pub const IMAGE_POSE_RECOVERY: Correction = Correction::ImagePose {
        iterations: 1,
        tolerance: 0.0,
        robust: None,
        recovery: true,
    };

    /// Whether the correction updates a pose model.
    pub fn corrects_pose(&self) -> bool {
        matches!(self, Correction::ImagePose { .. })
    }
}

/// One prediction and one correction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scheme {
    /// Prediction between frames.
    pub prediction: Prediction,
    /// Correction at each frame.
    pub correction: Correction,
}

impl Scheme {
    /// Prediction in the image (4)(5), correction in the image (9).
    pub const IMAGE_PRED_IMAGE_CORR: Scheme = Scheme {
        prediction: Prediction::Image,
        correction: Correction::Image,
    };
    /// Prediction in the image (4)(5), correction in the image and the pose
    /// (10)(11), the paper's eye-to-hand experiment. A pose model is kept beside
    /// the image model (see [`crate::Estimator`]).
    pub const IMAGE_PRED_POSE_CORR: Scheme = Scheme {
        prediction: Prediction::Image,
        correction: Correction::IMAGE_POSE,
    };
    /// Prediction in the pose (8), exact integrator, correction in the image (9).
    pub const POSE_PRED_IMAGE_CORR: Scheme = Scheme {
        prediction: Prediction::Pose(PoseIntegrator::Exact),
        correction: Correction::Image,
    };
    /// Prediction in the pose (8), exact integrator, correction in the image and
    /// the pose (10)(11), the paper's eye-in-hand experiment.
    pub const POSE_PRED_POSE_CORR: Scheme = Scheme {
        prediction: Prediction::Pose(PoseIntegrator::Exact),
        correction: Correction::IMAGE_POSE,
    };

    /// The four combinations compared in the paper.
    pub const PAPER: [Scheme; 4] = [
        Self::IMAGE_PRED_IMAGE_CORR,
        Self::IMAGE_PRED_POSE_CORR,
        Self::POSE_PRED_IMAGE_CORR,
        Self::POSE_PRED_POSE_CORR,
    ];

    /// A short name for logs and bench ids: `<prediction>_pred_<correction>_corr`
    /// with `image` or `pose` (`pose_euler` for the Euler integrator), for example
    /// `"pose_pred_pose_corr"`. The iteration count and tolerance of (10)(11) are
    /// not part of the name.
    pub fn name(&self) -> &'static str {
        match (self.prediction, self.correction.corrects_pose()) {
            (Prediction::Image, false) => "image_pred_image_corr",
            (Prediction::Image, true) => "image_pred_pose_corr",
            (Prediction::Pose(PoseIntegrator::Exact), false) => "pose_pred_image_corr",
            (Prediction::Pose(PoseIntegrator::Exact), true) => "pose_pred_pose_corr",
            (Prediction::Pose(PoseIntegrator::Euler), false) => "pose_euler_pred_image_corr",
            (Prediction::Pose(PoseIntegrator::Euler), true) => "pose_euler_pred_pose_corr",
        }
    }

    /// The scheme of a [`Self::name`] (with the paper's single iteration for
    /// (10)(11)); `None` for an unknown name.
    pub fn from_name(name: &str) -> Option<Scheme> {
        let (prediction, rest) = if let Some(r) = name.strip_prefix("image_pred_") {
            (Prediction::Image, r)
        } else if let Some(r) = name.strip_prefix("pose_euler_pred_") {
            (Prediction::Pose(PoseIntegrator::Euler), r)
        } else if let Some(r) = name.strip_prefix("pose_pred_") {
            (Prediction::Pose(PoseIntegrator::Exact), r)
        } else {
            return None;
        };
        let correction = match rest {
            "image_corr" => Correction::Image,
            "pose_corr" => Correction::IMAGE_POSE,
            _ => return None,
        };
        Some(Scheme {
            prediction,
            correction,
        })
    }

    /// Whether the scheme keeps a pose model `cMo_m` (every scheme but
    /// [`Self::IMAGE_PRED_IMAGE_CORR`]).
    pub fn keeps_pose(&self) -> bool {
        matches!(self.prediction, Prediction::Pose(_)) || self.correction.corrects_pose()
    }

    /// Checks the parameters: 1 to [`MAX_CORRECTION_ITERATIONS`] iterations, a
    /// finite non-negative tolerance.
    pub fn validate(&self) -> Result<()> {
        if let Correction::ImagePose {
            iterations,
            tolerance,
            ..
        } = self.correction
        {
            if iterations == 0 {
                return Err(PredictError::InvalidParameter {
                    what: "correction iterations (must be >= 1)",
                    value: 0.0,
                });
            }
            if iterations > MAX_CORRECTION_ITERATIONS {
                return Err(PredictError::InvalidParameter {
                    what: "correction iterations (must be <= 100, MAX_CORRECTION_ITERATIONS)",
                    value: iterations as f64,
                });
            }
            if !(tolerance.is_finite() && tolerance >= 0.0) {
                return Err(PredictError::InvalidParameter {
                    what: "correction tolerance (must be finite and >= 0)",
                    value: tolerance,
                });
            }
        }
        Ok(())
    }
}

impl core::fmt::Display for Scheme {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that [`Scheme::from_name`] does not know.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown scheme name {0:?} (expected e.g. \"pose_pred_pose_corr\")")]
pub struct UnknownScheme(pub String);

impl core::str::FromStr for Scheme {
    type Err = UnknownScheme;
    fn from_str(s: &str) -> core::result::Result<Self, Self::Err> {
        Scheme::from_name(s).ok_or_else(|| UnknownScheme(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for p in [
            Prediction::Image,
            Prediction::Pose(PoseIntegrator::Euler),
            Prediction::Pose(PoseIntegrator::Exact),
        ] {
            for c in [Correction::Image, Correction::IMAGE_POSE] {
                let s = Scheme {
                    prediction: p,
                    correction: c,
                };
                assert_eq!(Scheme::from_name(s.name()), Some(s));
                assert_eq!(s.name().parse::<Scheme>(), Ok(s));
            }
        }
        assert_eq!(Scheme::POSE_PRED_POSE_CORR.name(), "pose_pred_pose_corr");
        assert_eq!(
            Scheme::IMAGE_PRED_IMAGE_CORR.name(),
            "image_pred_image_corr"
        );
        assert!(Scheme::from_name("pose_pred").is_none());
        assert!("nonsense".parse::<Scheme>().is_err());
        assert!(!Scheme::IMAGE_PRED_IMAGE_CORR.keeps_pose());
        assert!(Scheme::IMAGE_PRED_POSE_CORR.keeps_pose());
        assert!(Scheme::POSE_PRED_IMAGE_CORR.keeps_pose());
    }

    #[test]
    fn toml_forms() {
        #[derive(Deserialize, Serialize, Debug, PartialEq)]
        struct File {
            a: Scheme,
            b: Scheme,
            c: Scheme,
        }
        let text = r#"
            a = { prediction = "image", correction = "image" }
            b = { prediction = { pose = "exact" }, correction = { image_pose = { iterations = 3, tolerance = 1e-9 } } }
            c = { prediction = { pose = "euler" }, correction = { image_pose = {} } }
        "#;
        let f: File = toml::from_str(text).expect("valid toml");
        assert_eq!(f.a, Scheme::IMAGE_PRED_IMAGE_CORR);
        assert_eq!(
            f.b.correction,
            Correction::ImagePose {
                iterations: 3,
                tolerance: 1e-9,
                robust: None,
                recovery: false,
            }
        );
        let r: Correction = toml::from_str::<std::collections::BTreeMap<String, Correction>>(
            "c = { image_pose = { robust = \"tukey\", recovery = true } }",
        )
        .expect("valid")["c"];
        assert_eq!(
            r,
            Correction::ImagePose {
                iterations: 1,
                tolerance: 0.0,
                robust: Some(MEstimator::Tukey),
                recovery: true,
            }
        );
        assert!(
            toml::from_str::<std::collections::BTreeMap<String, Correction>>(
                "c = { image_pose = { robust = \"cauchy\" } }"
            )
            .is_err()
        );
        assert_eq!(f.c.prediction, Prediction::Pose(PoseIntegrator::Euler));
        assert_eq!(f.c.correction, Correction::IMAGE_POSE);
        // round trip through toml and json
        let back: File = toml::from_str(&toml::to_string(&f).expect("ser")).expect("de");
        assert_eq!(back, f);
        let j = serde_json::to_string(&Scheme::POSE_PRED_POSE_CORR).expect("ser");
        assert_eq!(
            j,
            r#"{"prediction":{"pose":"exact"},"correction":{"image_pose":{"iterations":1,"tolerance":0.0}}}"#
        );
        assert_eq!(
            serde_json::from_str::<Scheme>(&j).expect("de"),
            Scheme::POSE_PRED_POSE_CORR
        );
        // unknown keys and variants are refused
        assert!(
            toml::from_str::<Scheme>("prediction = \"image\"\ncorrection = \"image\"\nx = 1")
                .is_err()
        );
        assert!(toml::from_str::<Scheme>("prediction = \"imag\"\ncorrection = \"image\"").is_err());
        assert!(
            toml::from_str::<Scheme>("prediction = { pose = \"rk4\" }\ncorrection = \"image\"")
                .is_err()
        );
    }

    #[test]
    fn validation() {
        assert!(Scheme::POSE_PRED_POSE_CORR.validate().is_ok());
        for (iterations, tolerance) in [
            (0, 0.0),
            (1, -1.0),
            (1, f64::NAN),
            (MAX_CORRECTION_ITERATIONS + 1, 0.0),
            (1_000_000_000, 0.0),
        ] {
            let s = Scheme {
                prediction: Prediction::Image,
                correction: Correction::ImagePose {
                    iterations,
                    tolerance,
                    robust: None,
                    recovery: false,
                },
            };
            assert!(matches!(
                s.validate(),
                Err(PredictError::InvalidParameter { .. })
            ));
        }
    }
}
