//! The immutable serial chain: the joints on the base-to-tip path, with the
//! constant transforms between them folded, their axes and their limits.

use crate::compiled::FastChain;
use crate::error::{Result, RobotError};
use crate::joint::JointType;
use nalgebra::{Isometry3, Vector3};

/// A serial kinematic chain from a base link to a tip link (the model, in
/// Pinocchio's model/data split; its workspace is [`crate::ChainData`]).
///
/// Moving joint `i` contributes `bM_i = bM_{i-1} * pre_i * J_i(q_i)` where
/// `pre_i` is the constant transform from the previous joint frame (the base
/// for `i = 0`) to joint `i` at `q_i = 0`, with every fixed joint in between
/// folded in, and `J_i(q)` is a rotation by `q` about the unit axis `a_i` or a
/// translation `q a_i`, both expressed in joint frame `i`. The tip is
/// `bMe = bM_{n-1} * i_M_e` (constant). Joint frame `i` is the frame of the
/// link moved by joint `i` (its child link when the path walks the tree from
/// parent to child); its origin lies on the joint axis.
///
/// When the path goes up the tree (the base lies below the common ancestor of
/// base and tip, such as the UR5's `base` link, a child of `base_link`), a
/// joint is walked from child to parent: its motion is `J(q)^-1 = J(-q)`, so
/// its stored axis is the file's axis negated. Limits and `q` keep the file's
/// meaning.
///
/// Build it from a URDF with [`Chain::from_urdf_file`] or
/// [`Chain::from_urdf_str`] (module `urdf`).
#[derive(Clone, Debug)]
pub struct Chain {
    pub(crate) source_name: String,
    pub(crate) base_link: String,
    pub(crate) tip_link: String,
    pub(crate) names: Vec<String>,
    pub(crate) types: Vec<JointType>,
    /// `pre_i`: previous joint frame (or base) -> joint frame i at q_i = 0.
    pub(crate) pre: Vec<Isometry3<f64>>,
    /// Unit axis of joint i in joint frame i (negated for joints walked upward).
    pub(crate) axes: Vec<Vector3<f64>>,
    /// True for joints walked from child to parent.
    pub(crate) reversed: Vec<bool>,
    /// Last joint frame (or base when dof = 0) -> tip.
    pub(crate) last_m_tip: Isometry3<f64>,
    pub(crate) position_limits: Vec<Option<(f64, f64)>>,
    pub(crate) velocity_limits: Vec<f64>,
    /// The same joints, compiled for the hot loop.
    pub(crate) fast: FastChain,
}

/// One joint outside its position limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitViolation {
    /// Index of the joint in the chain (name: `chain.joint_names()[joint]`).
    pub joint: usize,
    /// The joint position given (rad or m).
    pub q: f64,
    /// The lower limit.
    pub lower: f64,
    /// The upper limit.
    pub upper: f64,
}

impl LimitViolation {
    /// How far outside the range `q` is (positive, rad or m).
    pub fn excess(&self) -> f64 {
        if self.q < self.lower {
            self.lower - self.q
        } else {
            self.q - self.upper
        }
    }
}

/// The result of a position-limit check: nothing is clamped, violations are
/// counted and the worst one (largest [`LimitViolation::excess`]) is kept.
/// [`Chain::limit_violations`] lists them all without allocating.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LimitReport {
    /// Number of joints outside their limits.
    pub violations: usize,
    /// The joint furthest outside its range, if any.
    pub worst: Option<LimitViolation>,
}

impl LimitReport {
    /// True when every joint is within its limits.
    pub fn is_within(&self) -> bool {
        self.violations == 0
    }
}

impl Chain {
    /// Number of moving joints `n` (the length of `q`).
    pub fn dof(&self) -> usize {
        self.names.len()
    }

    /// The moving joints' names, base to tip.
    pub fn joint_names(&self) -> &[String] {
        &self.names
    }

    /// The moving joints' types, base to tip.
    pub fn joint_types(&self) -> &[JointType] {
        &self.types
    }

    /// Unit axis of each moving joint in its own joint frame (for joints walked
    /// from child to parent, the file's axis negated).
    pub fn axes(&self) -> &[Vector3<f64>] {
        &self.axes
    }

    /// True for each joint walked from child to parent (see [`Chain`]).
    pub fn reversed(&self) -> &[bool] {
        &self.reversed
    }

    /// The base link's name.
    pub fn base_link(&self) -> &str {
        &self.base_link
    }

    /// The tip link's name.
    pub fn tip_link(&self) -> &str {
        &self.tip_link
    }

    /// The file the chain was read from (or `"<string>"`).
    pub fn source_name(&self) -> &str {
        &self.source_name
    }

    /// Position limits `(lower, upper)` per joint, rad or m. `None` for
    /// continuous joints (whatever the file declares) and for revolute or
    /// prismatic joints declaring none (an absent `<limit>`, which urdf-rs
    /// reads as `lower = upper = 0`, or URDF 1.2's omitted bounds, read as
    /// infinite). A single omitted side is kept as an infinite bound.
    pub fn position_limits(&self) -> &[Option<(f64, f64)>] {
        &self.position_limits
    }

    /// Velocity limits per joint, rad/s or m/s; `f64::INFINITY` where the file
    /// gives none (no `velocity` attribute, or a zero one).
    pub fn velocity_limits(&self) -> &[f64] {
        &self.velocity_limits
    }

    /// Checks `q` against the position limits. Never clamps: a `q` outside the
    /// limits is reported in the [`LimitReport`]; a `q` of the wrong length or
    /// with a non-finite entry is an `Err`.
    pub fn check_limits(&self, q: &[f64]) -> Result<LimitReport> {
        self.check_q(q)?;
        Ok(self.limit_report(q))
    }

    /// [`Chain::check_limits`] for a `q` already checked by [`Chain::check_q`].
    pub(crate) fn limit_report(&self, q: &[f64]) -> LimitReport {
        let mut report = LimitReport::default();
        for (joint, (lim, &q)) in self.position_limits.iter().zip(q).enumerate() {
            let Some((lower, upper)) = *lim else { continue };
            if q < lower || q > upper {
                let v = LimitViolation {
                    joint,
                    q,
                    lower,
                    upper,
                };
                report.violations += 1;
                if report.worst.is_none_or(|w| v.excess() > w.excess()) {
                    report.worst = Some(v);
                }
            }
        }
        report
    }

    /// Every joint of `q` outside its limits, base to tip (no allocation).
    /// Entries of `q` beyond `dof()` are ignored; NaN entries are not reported
    /// (use [`Chain::check_limits`], which rejects them).
    pub fn limit_violations<'a>(
        &'a self,
        q: &'a [f64],
    ) -> impl Iterator<Item = LimitViolation> + 'a {
        self.position_limits
            .iter()
            .zip(q)
            .enumerate()
            .filter_map(|(joint, (lim, &q))| {
                let (lower, upper) = (*lim)?;
                (q < lower || q > upper).then_some(LimitViolation {
                    joint,
                    q,
                    lower,
                    upper,
                })
            })
    }

    /// `Err` unless `q` has `dof()` finite entries.
    pub fn check_q(&self, q: &[f64]) -> Result<()> {
        self.check_joint_vector("joint position q", q)
    }

    /// `Err` unless `x` has `dof()` finite entries; `what` names it in the error.
    pub(crate) fn check_joint_vector(&self, what: &'static str, x: &[f64]) -> Result<()> {
        if x.len() != self.dof() {
            return Err(RobotError::DimensionMismatch {
                what,
                expected: self.dof(),
                got: x.len(),
            });
        }
        match x.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(index) => Err(RobotError::NonFiniteJoint {
                what,
                index,
                joint: self.names[index].clone(),
                value: x[index],
            }),
        }
    }
}
