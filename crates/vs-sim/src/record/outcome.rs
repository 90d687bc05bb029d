//! How a run ended: the stop rule's verdict checked against the truth the
//! simulator owns.
//!
//! The control law stops on the estimate: `||s - s*|| < eps` over the values it
//! used (measured or predicted). A wrong pose model can satisfy that test while
//! the real camera is far from the goal; the simulator knows the real camera,
//! so a convergence of the estimate is reported as [`RunOutcome::Converged`]
//! only when the true features and the true pose are also within the `[stop]`
//! tolerances ([`crate::scenario::StopSpec`]), and as
//! [`RunOutcome::ConvergedOffTarget`] otherwise.
//!
//! With the default `[stop] require_measured = true` the law converges only on
//! frames whose features are all measured. A servo whose *predictions* meet
//! the rule while features are unmeasured has reached the model's `s*`, which
//! the camera cannot confirm; after `[stop] unconfirmed_wait` frames without
//! the measurements coming back the run ends as [`RunOutcome::Unconfirmed`].

use serde::Serialize;
use std::fmt;

/// How a run ended (`summary.json`'s `outcome`, tagged by `kind`).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RunOutcome {
    /// The last task converged on the estimate (`||s - s*|| < eps` for
    /// `frames` frames) and the real camera is on target: the true feature
    /// error and the true pose error are within the `[stop]` tolerances.
    Converged,
    /// The estimate converged but the real camera did not: the true error or
    /// the true pose error exceeds its `[stop]` tolerance. Counted as a failure.
    ConvergedOffTarget {
        /// `||s_true - s*||` over every feature, normalized (`None`, `null`
        /// in JSON: a point is behind the camera).
        true_error: Option<f64>,
        /// Distance between the true and the desired pose, m.
        pose_error_m: f64,
        /// Rotation angle between the true and the desired pose, rad.
        pose_error_rad: f64,
    },
    /// The predictions met the stop rule (`||s - s*|| < eps` for `frames`
    /// frames) while features were unmeasured, and the measurements did not
    /// come back within `[stop] unconfirmed_wait` frames (the default stop
    /// rule, `require_measured = true`). The servo stands at the goal its
    /// model predicts and cannot confirm it: the model is wrong (the points
    /// are elsewhere, out of view), or the goal is hidden (an occlusion that
    /// outlasts the wait, or a window that leaves some `s*` outside it).
    /// Counted as a failure by the suite; a campaign judges it by the pose.
    Unconfirmed {
        /// Features unmeasured on the last frame.
        unmeasured: usize,
        /// Of those, the ones predicted inside the field of view (where a
        /// right model would have them measured, unless something hides them).
        in_view: usize,
        /// The frame (index from 0) at which the predictions met the stop rule.
        frame: usize,
    },
    /// `max_iterations` frames went by without convergence.
    IterationLimit,
    /// `||s - s*||` exceeded `diverge_above`.
    Diverged,
    /// Fewer features were usable than the law needs.
    TooFewFeatures,
    /// A joint left its URDF limits (the arm stops there).
    JointLimit {
        /// The joint's name in the URDF.
        joint: String,
        /// Its position, rad (or m for a prismatic joint).
        position: f64,
        /// The lower limit.
        lower: f64,
        /// The upper limit.
        upper: f64,
    },
    /// A step of the loop returned an error (the message names it).
    Failed {
        /// The error.
        message: String,
    },
}

impl RunOutcome {
    /// Every label [`Self::label`] gives, in declaration order.
    pub const LABELS: [&'static str; 8] = [
        "converged",
        "converged_off_target",
        "unconfirmed",
        "iteration_limit",
        "diverged",
        "too_few_features",
        "joint_limit",
        "failed",
    ];

    /// The outcome's name: `converged`, `converged_off_target`, `unconfirmed`,
    /// `iteration_limit`, `diverged`, `too_few_features`, `joint_limit`, `failed`.
    pub fn label(&self) -> &'static str {
        match self {
            RunOutcome::Converged => "converged",
            RunOutcome::ConvergedOffTarget { .. } => "converged_off_target",
            RunOutcome::Unconfirmed { .. } => "unconfirmed",
            RunOutcome::IterationLimit => "iteration_limit",
            RunOutcome::Diverged => "diverged",
            RunOutcome::TooFewFeatures => "too_few_features",
            RunOutcome::JointLimit { .. } => "joint_limit",
            RunOutcome::Failed { .. } => "failed",
        }
    }

    /// True only for [`RunOutcome::Converged`]: the real camera reached the goal.
    pub fn is_converged(&self) -> bool {
        matches!(self, RunOutcome::Converged)
    }

    /// True when the law's stop rule ended the run on convergence of the
    /// estimate, whether or not the truth agrees.
    pub fn estimate_converged(&self) -> bool {
        matches!(
            self,
            RunOutcome::Converged | RunOutcome::ConvergedOffTarget { .. }
        )
    }

    /// What went wrong, in a sentence (`None` for a convergence).
    pub fn message(&self) -> Option<String> {
        match self {
            RunOutcome::Converged => None,
            RunOutcome::ConvergedOffTarget {
                true_error,
                pose_error_m,
                pose_error_rad,
            } => Some(format!(
                "the estimate converged, the real camera did not: true feature error {}, \
                 pose error {pose_error_m:.3e} m, {pose_error_rad:.3e} rad",
                match true_error {
                    Some(e) => format!("{e:.3e}"),
                    None => "undefined (a point is behind the camera)".to_string(),
                }
            )),
            RunOutcome::Unconfirmed {
                unmeasured,
                in_view,
                frame,
            } => Some(format!(
                "the predictions reached s* at frame {frame} with {unmeasured} feature(s) \
                 unmeasured ({in_view} predicted in view) and the measurements did not \
                 come back (`stop.unconfirmed_wait`): the model is wrong or the goal is hidden"
            )),
            RunOutcome::IterationLimit => {
                Some("the frame limit (`stop.max_iterations`) was reached".to_string())
            }
            RunOutcome::Diverged => Some("||s - s*|| exceeded `stop.diverge_above`".to_string()),
            RunOutcome::TooFewFeatures => {
                Some("fewer features were usable than the law needs".to_string())
            }
            RunOutcome::JointLimit {
                joint,
                position,
                lower,
                upper,
            } => Some(format!(
                "joint `{joint}` at {position:.4} left its limits [{lower:.4}, {upper:.4}]"
            )),
            RunOutcome::Failed { message } => Some(message.clone()),
        }
    }
}

impl fmt::Display for RunOutcome {
    /// The label, then `: ` and the message for anything but a convergence.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.message() {
            None => f.write_str(self.label()),
            Some(m) => write!(f, "{}: {m}", self.label()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_lists_every_variant_in_order() {
        let all = [
            RunOutcome::Converged,
            RunOutcome::ConvergedOffTarget {
                true_error: Some(1.0),
                pose_error_m: 1.0,
                pose_error_rad: 1.0,
            },
            RunOutcome::Unconfirmed {
                unmeasured: 1,
                in_view: 0,
                frame: 0,
            },
            RunOutcome::IterationLimit,
            RunOutcome::Diverged,
            RunOutcome::TooFewFeatures,
            RunOutcome::JointLimit {
                joint: "j".into(),
                position: 0.0,
                lower: 0.0,
                upper: 0.0,
            },
            RunOutcome::Failed {
                message: "m".into(),
            },
        ];
        let labels: Vec<&str> = all.iter().map(RunOutcome::label).collect();
        assert_eq!(labels, RunOutcome::LABELS);
    }

    #[test]
    fn labels_and_messages() {
        assert_eq!(RunOutcome::Converged.to_string(), "converged");
        assert!(RunOutcome::Converged.is_converged());
        let off = RunOutcome::ConvergedOffTarget {
            true_error: None,
            pose_error_m: 2.3,
            pose_error_rad: 0.5,
        };
        assert!(!off.is_converged() && off.estimate_converged());
        let text = off.to_string();
        assert!(text.starts_with("converged_off_target: "), "{text}");
        assert!(text.contains("2.300e0 m") && text.contains("behind the camera"));
        let u = RunOutcome::Unconfirmed {
            unmeasured: 2,
            in_view: 1,
            frame: 41,
        };
        assert!(!u.is_converged() && !u.estimate_converged());
        assert!(
            u.to_string()
                .starts_with("unconfirmed: the predictions reached s* at frame 41")
        );
        let json = serde_json::to_value(&u).unwrap_or_default();
        assert_eq!(json["kind"], "unconfirmed");
        assert_eq!(json["unmeasured"], 2);
        let j = RunOutcome::JointLimit {
            joint: "elbow_joint".into(),
            position: 3.2,
            lower: -3.0,
            upper: 3.0,
        };
        assert!(j.to_string().contains("`elbow_joint`"));
        let json = serde_json::to_value(&j).unwrap_or_default();
        assert_eq!(json["kind"], "joint_limit");
        assert_eq!(json["joint"], "elbow_joint");
    }
}
