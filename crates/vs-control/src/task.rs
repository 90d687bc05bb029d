//! Tasks (desired features and depths), the stop rule of a task sequence,
//! and the per-frame status it reports.

use crate::error::{ControlError, Result, check_finite};
use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use vs_geom::{ImagePoint, MIN_DEPTH, Pose, project_points};

/// One servoing task: the desired features `s*` and their depths `Z*` at the
/// desired pose (metres), one entry per feature, in the order of the frame's
/// inputs.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// `s*`, normalized coordinates.
    pub s_star: Vec<ImagePoint>,
    /// `Z*`, metres (each > [`MIN_DEPTH`]).
    pub z_star: Vec<f64>,
}

impl Task {
    /// The task of reaching the desired pose `c_m_o_star` (cMo*) of a target
    /// made of `o_points` (object frame, metres): `s*` and `Z*` by projection.
    ///
    /// ```
    /// use nalgebra::Point3;
    /// use vs_control::Task;
    /// use vs_geom::Pose;
    /// # fn main() -> Result<(), vs_control::ControlError> {
    /// let o_points = [Point3::new(-0.05, -0.05, 0.0), Point3::new(0.05, 0.05, 0.0)];
    /// let c_m_o_star = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0])?;
    /// let task = Task::from_pose(&c_m_o_star, &o_points)?;
    /// assert!((task.s_star[1].x - 0.1).abs() < 1e-15 && (task.z_star[0] - 0.5).abs() < 1e-15);
    /// # Ok(()) }
    /// ```
    pub fn from_pose(c_m_o_star: &Pose, o_points: &[Point3<f64>]) -> Result<Self> {
        let mut s_star = vec![ImagePoint::default(); o_points.len()];
        let mut z_star = vec![0.0; o_points.len()];
        project_points(c_m_o_star, o_points, &mut s_star, &mut z_star)?;
        Ok(Self { s_star, z_star })
    }

    /// Number of features.
    pub fn len(&self) -> usize {
        self.s_star.len()
    }

    /// True when the task has no feature.
    pub fn is_empty(&self) -> bool {
        self.s_star.is_empty()
    }

    /// Checks the task (index `task` in its sequence) against `n` features:
    /// sizes, finite values, depths above [`MIN_DEPTH`].
    pub(crate) fn validate(&self, task: usize, n: usize) -> Result<()> {
        if self.s_star.is_empty() {
            return Err(ControlError::EmptyTask { task });
        }
        for (what, got) in [("s_star", self.s_star.len()), ("z_star", self.z_star.len())] {
            if got != n {
                return Err(ControlError::TaskSizeMismatch {
                    task,
                    what,
                    expected: n,
                    got,
                });
            }
        }
        for (i, p) in self.s_star.iter().enumerate() {
            check_finite("s_star", &[p.x, p.y]).map_err(|_| ControlError::NonFinite {
                what: "s_star",
                index: i,
                value: if p.x.is_finite() { p.y } else { p.x },
            })?;
        }
        check_finite("z_star", &self.z_star)?;
        if let Some(index) = self.z_star.iter().position(|&z| z <= MIN_DEPTH) {
            return Err(ControlError::DepthTooSmall {
                what: "z_star",
                index,
                z: self.z_star[index],
                min: MIN_DEPTH,
            });
        }
        Ok(())
    }
}

/// When a task is done, and when the run stops.
///
/// A task is done when `||e|| < eps` for `frames` frames in a row (`||e||` is
/// [`crate::ControlOutput::error_norm`]; with `require_measured`, only frames
/// whose features are all measured count); the sequence then moves to the
/// next task, or finishes with [`StopOutcome::Converged`] after the last one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StopRule {
    /// Convergence threshold on `||s - s*||_2` (normalized coordinates, > 0).
    /// Default 1e-5 (about 0.01 pixel at px = 800, over all features).
    pub eps: f64,
    /// Consecutive frames below `eps` needed (>= 1). Default 5.
    pub frames: usize,
    /// Frames of the whole sequence (all tasks together): the frame numbered
    /// `max_iterations` (counting from 1) ends the run with
    /// [`StopOutcome::IterationLimit`] unless it converged (>= 1). Default 10000.
    pub max_iterations: usize,
    /// `||e||` above this ends the run with [`StopOutcome::Diverged`]
    /// (normalized coordinates, > `eps`; infinity disables it). Default 10
    /// (8000 pixels at px = 800: features far outside any image).
    pub diverge_above: f64,
    /// When true, a frame counts towards convergence only if every feature of
    /// the frame is measured (none predicted): a servo on predicted features
    /// (10)(11) whose model is still wrong reaches the *model's* `s*`, and
    /// converging there would stop the camera at a wrong pose before the
    /// measurements return. A frame with a predicted feature resets the count,
    /// as a frame above `eps` does. Default false (any frame counts).
    pub require_measured: bool,
}

impl Default for StopRule {
    fn default() -> Self {
        Self {
            eps: 1e-5,
            frames: 5,
            max_iterations: 10_000,
            diverge_above: 10.0,
            require_measured: false,
        }
    }
}

impl StopRule {
    /// Checks the domains given in the fields' docs.
    pub fn validate(&self) -> Result<()> {
        if !(self.eps.is_finite() && self.eps > 0.0) {
            return Err(ControlError::InvalidParameter {
                what: "stop.eps",
                value: self.eps,
                reason: "must be finite and > 0",
            });
        }
        if !(self.diverge_above > self.eps) {
            return Err(ControlError::InvalidParameter {
                what: "stop.diverge_above",
                value: self.diverge_above,
                reason: "must exceed stop.eps",
            });
        }
        for (what, value) in [
            ("stop.frames", self.frames),
            ("stop.max_iterations", self.max_iterations),
        ] {
            if value == 0 {
                return Err(ControlError::InvalidParameter {
                    what,
                    value: 0.0,
                    reason: "must be >= 1",
                });
            }
        }
        Ok(())
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopOutcome {
    /// The last task converged (`||e|| < eps` for `frames` frames in a row).
    Converged,
    /// `max_iterations` frames went by without convergence.
    IterationLimit,
    /// `||e||` exceeded `diverge_above`.
    Diverged,
    /// Fewer than `min_points` features were usable (measured for `Drop`,
    /// non-zero weight for `Weight`).
    TooFewFeatures,
}

/// The state of the sequence after a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The current task goes on.
    Running,
    /// Task `from` converged at this frame; the frame's twist already serves
    /// task `to`.
    TaskSwitched {
        /// The task that converged.
        from: usize,
        /// The task now served.
        to: usize,
    },
    /// The run stopped: the twist is zero, and it stays zero (with the same
    /// outcome) until [`crate::IbvsData::reset`] or [`crate::IbvsData::resume`].
    Finished(StopOutcome),
}

impl Status {
    /// True for [`Status::Finished`].
    pub fn is_finished(&self) -> bool {
        matches!(self, Status::Finished(_))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn task_validation_names_the_fault() {
        let ok = Task {
            s_star: vec![ImagePoint::new(0.1, 0.0); 3],
            z_star: vec![0.5; 3],
        };
        assert!(ok.validate(0, 3).is_ok());
        assert!(matches!(
            ok.validate(2, 4),
            Err(ControlError::TaskSizeMismatch {
                task: 2,
                what: "s_star",
                ..
            })
        ));
        let mut bad = ok.clone();
        bad.z_star[1] = 0.0;
        assert!(matches!(
            bad.validate(0, 3),
            Err(ControlError::DepthTooSmall { index: 1, .. })
        ));
        let mut bad = ok.clone();
        bad.s_star[2].y = f64::NAN;
        assert!(matches!(
            bad.validate(0, 3),
            Err(ControlError::NonFinite {
                what: "s_star",
                index: 2,
                ..
            })
        ));
        assert!(matches!(
            Task::default().validate(1, 0),
            Err(ControlError::EmptyTask { task: 1 })
        ));
    }

    #[test]
    fn stop_rule_validation() {
        assert!(StopRule::default().validate().is_ok());
        for s in [
            StopRule {
                eps: 0.0,
                ..Default::default()
            },
            StopRule {
                frames: 0,
                ..Default::default()
            },
            StopRule {
                max_iterations: 0,
                ..Default::default()
            },
            StopRule {
                diverge_above: 1e-6,
                ..Default::default()
            },
        ] {
            assert!(s.validate().is_err(), "{s:?}");
        }
    }
}
