//! What the two rigs share: their workspace and the report of a joint-velocity map.

use crate::chain::{Chain, LimitReport};
use crate::data::ChainData;
use crate::dls::{Damping, DlsWorkspace, dls_solve, scale_to_velocity_limits};
use crate::error::{Result, RobotError};
use vs_geom::Twist;

/// The workspace of a rig ([`crate::EyeInHand`], [`crate::EyeToHand`]): the
/// chain's [`ChainData`] (joint frames, Jacobian) and the damped least
/// squares' [`DlsWorkspace`] (the rest of it works on stack arrays). Sized once by [`RigData::new`]: the rig
/// maps allocate nothing.
#[derive(Clone, Debug)]
pub struct RigData {
    /// The chain's workspace; after a rig call it holds the joint frames at `q`
    /// and the tip-frame Jacobian `eJe`.
    pub chain: ChainData,
    /// The damped least squares' scratch (warm start of the singular value).
    pub dls: DlsWorkspace,
}

impl RigData {
    /// A workspace for a rig on `chain`.
    pub fn new(chain: &Chain) -> Self {
        Self {
            chain: ChainData::new(chain),
            dls: DlsWorkspace::new(),
        }
    }
}

/// What a rig's `joint_velocity` did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointVelocityReport {
    /// The velocity-limit factor applied to the whole `q_dot` (1 = none), so
    /// that the direction is kept.
    pub scale: f64,
    /// True when the damped least squares damped (`damping > 0`).
    pub damped: bool,
    /// The smallest singular value of `eJe` (of its `min(6, n)` singular
    /// values): the distance to a singularity that drives the damping.
    pub min_singular_value: f64,
    /// The damping factor `mu` used (see [`Damping`]).
    pub damping: f64,
    /// Position limits at the `q` given: reported, never clamped.
    pub limits: LimitReport,
}

/// `q_dot = eJe^+ e_v` (damped), then velocity-limit scaling; `data.chain`
/// must hold the tip-frame Jacobian at `q` (which that call checked).
pub(crate) fn effector_twist_to_joints(
    chain: &Chain,
    data: &mut RigData,
    damping: &Damping,
    q: &[f64],
    e_v: &Twist,
    q_dot: &mut [f64],
) -> Result<JointVelocityReport> {
    let limits = chain.limit_report(q);
    let info = dls_solve(
        &mut data.dls,
        &data.chain.jacobian,
        &e_v.to_vector6(),
        damping,
        q_dot,
    )?;
    let scale = scale_to_velocity_limits(q_dot, chain.velocity_limits());
    Ok(JointVelocityReport {
        scale,
        damped: info.damping > 0.0,
        min_singular_value: info.min_singular_value,
        damping: info.damping,
        limits,
    })
}

/// `e_v = eJe q_dot` from the tip-frame Jacobian held by `data`.
pub(crate) fn joints_to_effector_twist(data: &RigData, q_dot: &[f64]) -> Twist {
    let j = &data.chain.jacobian;
    let mut x = nalgebra::Vector6::zeros();
    for (c, qd) in q_dot.iter().enumerate() {
        x += j.fixed_view::<6, 1>(0, c) * *qd;
    }
    Twist::from_vector6(&x)
}

/// Checks an output slice's length.
pub(crate) fn check_out(chain: &Chain, q_dot: &[f64]) -> Result<()> {
    if q_dot.len() != chain.dof() {
        return Err(RobotError::DimensionMismatch {
            what: "joint velocity output q_dot",
            expected: chain.dof(),
            got: q_dot.len(),
        });
    }
    Ok(())
}
