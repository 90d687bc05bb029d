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
//! keys are refused. A scheme is also named, losslessly, by [`Scheme::name`]
//! (`pose_pred_pose_corr`, `pose_pred_recovery_corr_tukey`,
//! `pose_pred_pose_corr_vvs5_tol1e-12`) and parsed back with
//! [`Scheme::from_name`] (or `str::parse`); [`Scheme::NAMED`] lists the named
//! ones.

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
    /// The pose filter ([`crate::filter`]): `cMo_m` with a 6 x 6 covariance,
    /// updated by every measured point (one or two points give a rank-2 or
    /// rank-4 update; nothing is refused for too few points), each gated by
    /// its Mahalanobis distance, with gated PnP (re)initialisation. Then, as
    /// (11), `s_m <- s` where measured, `f_s(x_m)` elsewhere, `Z_m <- f_Z(x_m)`.
    /// Its parameters are the estimator's ([`crate::Estimator::with_filter`]),
    /// not the scheme's. Needs the exact pose prediction (8), which the
    /// filter's own prediction is.
    Filter,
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
        matches!(self, Correction::ImagePose { .. } | Correction::Filter)
    }
}

/// One prediction and one correction.
///
/// Written as a table of the two (the serialized form), or read from a
/// canonical name as well ([`Self::name`]: `scheme = "pose_pred_recovery_corr"`
/// in TOML, `"scheme": "pose_pred_pose_corr"` in JSON).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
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

    /// Prediction in the pose (8), exact integrator, with the pose filter
    /// ([`Correction::Filter`]): the estimator that learns from every point.
    pub const POSE_PRED_FILTER_CORR: Scheme = Scheme {
        prediction: Prediction::Pose(PoseIntegrator::Exact),
        correction: Correction::Filter,
    };

    /// The four combinations compared in the paper.
    pub const PAPER: [Scheme; 4] = [
        Self::IMAGE_PRED_IMAGE_CORR,
        Self::IMAGE_PRED_POSE_CORR,
        Self::POSE_PRED_IMAGE_CORR,
        Self::POSE_PRED_POSE_CORR,
    ];

    /// The scheme's canonical name, lossless: [`Self::from_name`] is its
    /// inverse for every valid scheme ([`Self::validate`]). The grammar is
    ///
    /// `<prediction>_pred_<correction>_corr[_<robust>][_vvs<N>][_tol<T>]`
    ///
    /// - `<prediction>`: `image` (4)(5), `pose` (8) with the exact
    ///   integrator, `pose_euler` (8) with the first-order one;
    /// - `<correction>`: `image` (9), `pose` (10)(11), `recovery` (10)(11)
    ///   with step control and closed-form (re)initialisation, `filter` the
    ///   pose filter (only after `pose`: `pose_pred_filter_corr`);
    /// - for `pose` and `recovery` only, each part only when it is not the
    ///   default: `_tukey` or `_huber` (the M-estimator), `_vvs<N>` (`N`
    ///   Gauss-Newton iterations per frame, `N != 1`), `_tol<T>` (the
    ///   early-stop tolerance in Rust's shortest round-trip exponent form,
    ///   e.g. `1e-12`, `T != 0`).
    ///
    /// So the paper's four keep their names (`pose_pred_pose_corr`, ...),
    /// and e.g. `pose_pred_recovery_corr`, `pose_pred_pose_corr_tukey`,
    /// `pose_pred_pose_corr_vvs5_tol1e-12`. [`Self::NAMED`] lists the
    /// named schemes.
    pub fn name(&self) -> String {
        let prediction = match self.prediction {
            Prediction::Image => "image",
            Prediction::Pose(PoseIntegrator::Exact) => "pose",
            Prediction::Pose(PoseIntegrator::Euler) => "pose_euler",
        };
        let mut name = format!("{prediction}_pred_");
        match self.correction {
            Correction::Image => name.push_str("image_corr"),
            Correction::Filter => name.push_str("filter_corr"),
            Correction::ImagePose {
                iterations,
                tolerance,
                robust,
                recovery,
            } => {
                name.push_str(if recovery {
                    "recovery_corr"
                } else {
                    "pose_corr"
                });
                if let Some(m) = robust {
                    name.push('_');
                    name.push_str(robust_name(m));
                }
                if iterations != 1 {
                    name.push_str(&format!("_vvs{iterations}"));
                }
                // the bits, not the value: -0 is no default (and is named)
                if tolerance.to_bits() != 0 {
                    name.push_str(&format!("_tol{tolerance:e}"));
                }
            }
        }
        name
    }

    /// The scheme of a canonical [`Self::name`]; `None` for any other text
    /// (also a parameter written at its default, such as `_vvs1`, or a
    /// tolerance not in its shortest form, so that each scheme has one
    /// name).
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
        let (recovery, mut rest) = if rest == "image_corr" {
            return Some(Scheme {
                prediction,
                correction: Correction::Image,
            });
        } else if rest == "filter_corr" {
            // the filter predicts with the exact motion only
            return (prediction == Prediction::Pose(PoseIntegrator::Exact))
                .then_some(Self::POSE_PRED_FILTER_CORR);
        } else if let Some(r) = rest.strip_prefix("pose_corr") {
            (false, r)
        } else if let Some(r) = rest.strip_prefix("recovery_corr") {
            (true, r)
        } else {
            return None;
        };
        let mut robust = None;
        for m in [MEstimator::Tukey, MEstimator::Huber] {
            let after = rest
                .strip_prefix('_')
                .and_then(|r| r.strip_prefix(robust_name(m)));
            if let Some(r) = after.filter(|r| r.is_empty() || r.starts_with('_')) {
                robust = Some(m);
                rest = r;
                break;
            }
        }
        let mut iterations = 1;
        if let Some(r) = rest.strip_prefix("_vvs") {
            let end = r.find('_').unwrap_or(r.len());
            let text = &r[..end];
            iterations = text.parse::<usize>().ok()?;
            if iterations == 1 || iterations.to_string() != text {
                return None;
            }
            rest = &r[end..];
        }
        let mut tolerance = 0.0;
        if let Some(text) = rest.strip_prefix("_tol") {
            tolerance = text.parse::<f64>().ok()?;
            if tolerance.to_bits() == 0 || format!("{tolerance:e}") != text {
                return None;
            }
            rest = "";
        }
        if !rest.is_empty() {
            return None;
        }
        Some(Scheme {
            prediction,
            correction: Correction::ImagePose {
                iterations,
                tolerance,
                robust,
                recovery,
            },
        })
    }

    /// The named schemes, as tools offer them (the Python bindings' list):
    /// the paper's four, the Euler integrator's two, the recovery
    /// correction after each prediction, and the robust weights on the
    /// plain and the recovery correction after the exact pose prediction,
    /// and the pose filter. Each name is the scheme's [`Self::name`]; any other canonical name
    /// (more iterations, a tolerance) parses too.
    pub const NAMED: [(&'static str, Scheme); 14] = [
        ("image_pred_image_corr", Self::IMAGE_PRED_IMAGE_CORR),
        ("image_pred_pose_corr", Self::IMAGE_PRED_POSE_CORR),
        ("pose_pred_image_corr", Self::POSE_PRED_IMAGE_CORR),
        ("pose_pred_pose_corr", Self::POSE_PRED_POSE_CORR),
        (
            "pose_euler_pred_image_corr",
            Self::pair(Prediction::Pose(PoseIntegrator::Euler), Correction::Image),
        ),
        (
            "pose_euler_pred_pose_corr",
            Self::pair(
                Prediction::Pose(PoseIntegrator::Euler),
                Correction::IMAGE_POSE,
            ),
        ),
        (
            "image_pred_recovery_corr",
            Self::pair(Prediction::Image, Correction::IMAGE_POSE_RECOVERY),
        ),
        ("pose_pred_recovery_corr", Self::POSE_PRED_RECOVERY_CORR),
        (
            "pose_euler_pred_recovery_corr",
            Self::pair(
                Prediction::Pose(PoseIntegrator::Euler),
                Correction::IMAGE_POSE_RECOVERY,
            ),
        ),
        (
            "pose_pred_pose_corr_tukey",
            Self::robust(false, MEstimator::Tukey),
        ),
        (
            "pose_pred_pose_corr_huber",
            Self::robust(false, MEstimator::Huber),
        ),
        (
            "pose_pred_recovery_corr_tukey",
            Self::robust(true, MEstimator::Tukey),
        ),
        (
            "pose_pred_recovery_corr_huber",
            Self::robust(true, MEstimator::Huber),
        ),
        ("pose_pred_filter_corr", Self::POSE_PRED_FILTER_CORR),
    ];

    /// Prediction in the pose (8), exact integrator, correction (10)(11)
    /// with step control and closed-form (re)initialisation.
    pub const POSE_PRED_RECOVERY_CORR: Scheme = Scheme {
        prediction: Prediction::Pose(PoseIntegrator::Exact),
        correction: Correction::IMAGE_POSE_RECOVERY,
    };

    const fn pair(prediction: Prediction, correction: Correction) -> Scheme {
        Scheme {
            prediction,
            correction,
        }
    }

    /// Exact pose prediction, one (10)(11) step weighted by `m`.
    const fn robust(recovery: bool, m: MEstimator) -> Scheme {
        Scheme {
            prediction: Prediction::Pose(PoseIntegrator::Exact),
            correction: Correction::ImagePose {
                iterations: 1,
                tolerance: 0.0,
                robust: Some(m),
                recovery,
            },
        }
    }

    /// Whether the scheme keeps a pose model `cMo_m` (every scheme but
    /// [`Self::IMAGE_PRED_IMAGE_CORR`]).
    pub fn keeps_pose(&self) -> bool {
        matches!(self.prediction, Prediction::Pose(_)) || self.correction.corrects_pose()
    }

    /// Checks the parameters: 1 to [`MAX_CORRECTION_ITERATIONS`] iterations, a
    /// finite non-negative tolerance; the filter only after the exact pose
    /// prediction.
    pub fn validate(&self) -> Result<()> {
        if self.correction == Correction::Filter
            && self.prediction != Prediction::Pose(PoseIntegrator::Exact)
        {
            return Err(PredictError::FilterNeedsExactPose);
        }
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

/// The table form of a [`Scheme`], as read.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename = "Scheme")]
struct SchemeTable {
    prediction: Prediction,
    correction: Correction,
}

impl<'de> Deserialize<'de> for Scheme {
    /// A canonical name or the table of `prediction` and `correction`
    /// (unknown keys refused).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> core::result::Result<Self, D::Error> {
        struct Form;
        impl<'de> serde::de::Visitor<'de> for Form {
            type Value = Scheme;
            fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str(
                    "a scheme's name (e.g. \"pose_pred_pose_corr\") or a table of \
                     `prediction` and `correction`",
                )
            }
            fn visit_str<E: serde::de::Error>(self, s: &str) -> core::result::Result<Scheme, E> {
                Scheme::from_name(s)
                    .ok_or_else(|| E::invalid_value(serde::de::Unexpected::Str(s), &self))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> core::result::Result<Scheme, A::Error> {
                let t =
                    SchemeTable::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(Scheme {
                    prediction: t.prediction,
                    correction: t.correction,
                })
            }
        }
        d.deserialize_any(Form)
    }
}

/// The name of an M-estimator in a scheme's name.
fn robust_name(m: MEstimator) -> &'static str {
    match m {
        MEstimator::Tukey => "tukey",
        MEstimator::Huber => "huber",
    }
}

impl core::fmt::Display for Scheme {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.name())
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
    use proptest::prelude::*;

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
                assert_eq!(Scheme::from_name(&s.name()), Some(s));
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

    fn any_scheme() -> impl Strategy<Value = Scheme> {
        let prediction = prop_oneof![
            Just(Prediction::Image),
            Just(Prediction::Pose(PoseIntegrator::Exact)),
            Just(Prediction::Pose(PoseIntegrator::Euler)),
        ];
        let robust = prop_oneof![
            Just(None),
            Just(Some(MEstimator::Tukey)),
            Just(Some(MEstimator::Huber)),
        ];
        // tolerances: the default 0, round decimals, and any finite
        // non-negative double (its shortest form must read back exactly)
        let tolerance = prop_oneof![
            Just(0.0),
            Just(1e-12),
            Just(2.5e-7),
            (0.0..1.0f64),
            (0u64..0x7FF0_0000_0000_0000).prop_map(f64::from_bits),
        ];
        let correction = prop_oneof![
            Just(Correction::Image),
            Just(Correction::Filter),
            (
                1..=MAX_CORRECTION_ITERATIONS,
                tolerance,
                robust,
                any::<bool>()
            )
                .prop_map(|(iterations, tolerance, robust, recovery)| {
                    Correction::ImagePose {
                        iterations,
                        tolerance,
                        robust,
                        recovery,
                    }
                }),
        ];
        // the filter only after the exact pose prediction (a valid scheme)
        (prediction, correction).prop_map(|(prediction, correction)| Scheme {
            prediction: if correction == Correction::Filter {
                Prediction::Pose(PoseIntegrator::Exact)
            } else {
                prediction
            },
            correction,
        })
    }

    proptest! {
        /// `from_name` inverts `name` for every scheme, and `FromStr` and
        /// `Display` are the same pair.
        #[test]
        fn every_name_round_trips(s in any_scheme()) {
            let name = s.name();
            prop_assert_eq!(Scheme::from_name(&name), Some(s), "{}", name);
            prop_assert_eq!(name.parse::<Scheme>(), Ok(s));
            prop_assert_eq!(s.to_string(), name);
        }
    }

    #[test]
    fn named_schemes_are_their_names() {
        for (name, s) in Scheme::NAMED {
            assert_eq!(s.name(), name);
            assert_eq!(Scheme::from_name(name), Some(s));
        }
        for (i, (a, _)) in Scheme::NAMED.iter().enumerate() {
            assert!(Scheme::NAMED[..i].iter().all(|(b, _)| a != b), "{a} twice");
        }
        for (s, name) in [
            (Scheme::POSE_PRED_RECOVERY_CORR, "pose_pred_recovery_corr"),
            (
                Scheme {
                    prediction: Prediction::Pose(PoseIntegrator::Exact),
                    correction: Correction::ImagePose {
                        iterations: 5,
                        tolerance: 1e-12,
                        robust: Some(MEstimator::Tukey),
                        recovery: false,
                    },
                },
                "pose_pred_pose_corr_tukey_vvs5_tol1e-12",
            ),
        ] {
            assert_eq!(s.name(), name);
        }
        // one name per scheme: defaults written out, other spellings and
        // trailing text are refused
        for bad in [
            "pose_pred_pose_corr_vvs1",
            "pose_pred_pose_corr_tol0e0",
            "pose_pred_pose_corr_vvs05",
            "pose_pred_pose_corr_tol0.000000000001",
            "pose_pred_pose_corr_tukey_huber",
            "pose_pred_pose_corr_vvs5_tukey",
            "pose_pred_image_corr_tukey",
            "pose_pred_pose_corr_",
            "pose_pred_pose_corrx",
        ] {
            assert_eq!(Scheme::from_name(bad), None, "{bad}");
        }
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
        // a canonical name reads as its scheme, in TOML and JSON
        #[derive(Deserialize)]
        struct Named {
            scheme: Scheme,
        }
        let named: Named =
            toml::from_str("scheme = \"pose_pred_recovery_corr_tukey\"").expect("a name");
        assert_eq!(named.scheme.name(), "pose_pred_recovery_corr_tukey");
        assert_eq!(
            serde_json::from_str::<Scheme>("\"image_pred_pose_corr\"").expect("a name"),
            Scheme::IMAGE_PRED_POSE_CORR
        );
        assert!(toml::from_str::<Named>("scheme = \"pose_pred_pose_corr_vvs1\"").is_err());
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
