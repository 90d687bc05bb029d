//! The eye-to-hand rig: a static camera watching a target carried by the effector.

use crate::chain::Chain;
use crate::dls::Damping;
use crate::error::Result;
use crate::kinematics::JacobianFrame;
use crate::rig::{
    JointVelocityReport, RigData, check_out, effector_twist_to_joints, joints_to_effector_twist,
};
use vs_geom::{Pose, Twist, VelocityTwistMatrix};

/// A static camera at `bMc` (in the base frame) and a target carried by the
/// tip of the chain at `eMo` (the target in the effector frame).
///
/// The control law (15) gives the effector's body twist `e_v` (effector
/// frame) and `q_dot = eJe^+ e_v` (damped least squares, see [`Damping`]).
///
/// # Prediction: the equivalent camera twist
///
/// With the effector moving with body twist `e_v`, `bMe(t + dt) = bMe exp(dt e_v^)`
/// and the target seen by the camera moves as
/// `cMo(t + dt) = cMe exp(dt e_v^) eMo = exp(dt (cVe e_v)^) cMo`
/// (`cMe X cMe^-1 = exp((cVe x)^)` for `X = exp(x^)`). The predictor's model
/// moves its pose as `cMo <- exp(-dt v_c^) cMo` (a camera moving with `v_c`),
/// so the equivalent camera twist is exactly `v_c = -cVe e_v` (equal to
/// `-cVo oVe e_v`, since `cVo oVe = cVe`). [`EyeToHand::camera_twist`] returns
/// it, and the crate's tests check the sign against the forward kinematics.
/// `cVe = cMb bMe(q)` comes from the calibration (`bMc`) and the model (`eMo`
/// does not enter `cVe`, but it does enter `cMo`): with calibration errors the
/// prediction is imperfect, as in the paper.
///
/// ```
/// use vs_geom::{Pose, Twist};
/// use vs_robot::{BundledRobot, EyeToHand, RigData};
/// # fn main() -> Result<(), vs_robot::RobotError> {
/// let b_m_c = Pose::from_vector6(&[1.2, 0.0, 0.6, 0.0, -1.2, 0.0])?;
/// let e_m_o = Pose::from_vector6(&[0.0, 0.0, 0.05, 0.0, 0.0, 0.0])?;
/// let rig = EyeToHand::new(BundledRobot::Ur5.chain()?, b_m_c, e_m_o);
/// let mut data = RigData::new(&rig.chain);
/// let q = [0.1, -1.2, 1.3, -0.4, 1.5, 0.6];
/// let e_v = Twist::new([0.01, -0.02, 0.03], [0.05, 0.0, -0.1]);
/// let mut q_dot = [0.0; 6];
/// rig.joint_velocity(&mut data, &q, &e_v, &mut q_dot)?;
/// let v_c = rig.camera_twist(&mut data, &q, &q_dot)?;
/// let c_v_e = rig.c_v_e(&mut data, &q)?;
/// assert!((v_c.to_vector6() + c_v_e.apply(&e_v).to_vector6()).norm() < 1e-12);
/// # Ok(()) }
/// ```
#[derive(Clone, Debug)]
pub struct EyeToHand {
    /// The arm, base to effector (tip).
    pub chain: Chain,
    /// `bMc`: the static camera in the base frame.
    pub b_m_c: Pose,
    /// `eMo`: the target in the effector frame.
    pub e_m_o: Pose,
    /// Damped least squares parameters (default [`Damping::default`]).
    pub damping: Damping,
}

impl EyeToHand {
    /// A rig with the default damping.
    pub fn new(chain: Chain, b_m_c: Pose, e_m_o: Pose) -> Self {
        Self {
            chain,
            b_m_c,
            e_m_o,
            damping: Damping::default(),
        }
    }

    /// `cMe = bMc^-1 bMe(q)`, the effector seen by the camera.
    pub fn c_m_e(&self, data: &mut RigData, q: &[f64]) -> Result<Pose> {
        let b_m_e = self.chain.forward_kinematics(&mut data.chain, q)?;
        Ok(self.b_m_c.inv_mul(&b_m_e))
    }

    /// `cMo = bMc^-1 bMe(q) eMo`, the target pose seen by the static camera.
    pub fn c_m_o(&self, data: &mut RigData, q: &[f64]) -> Result<Pose> {
        Ok(self.c_m_e(data, q)? * self.e_m_o)
    }

    /// `cVe` at `q`, the twist matrix of `cMe`.
    pub fn c_v_e(&self, data: &mut RigData, q: &[f64]) -> Result<VelocityTwistMatrix> {
        Ok(VelocityTwistMatrix::from_pose(&self.c_m_e(data, q)?))
    }

    /// `q_dot = eJe^+ e_v` (damped least squares, then one velocity-limit
    /// factor for all joints); `e_v` is the effector's body twist in the
    /// effector frame, the output of (15). Writes `q_dot` (length `dof()`).
    pub fn joint_velocity(
        &self,
        data: &mut RigData,
        q: &[f64],
        e_v: &Twist,
        q_dot: &mut [f64],
    ) -> Result<JointVelocityReport> {
        e_v.check_finite()?;
        self.damping.validate()?;
        check_out(&self.chain, q_dot)?;
        self.chain
            .jacobian(&mut data.chain, q, JacobianFrame::Tip)?;
        effector_twist_to_joints(&self.chain, data, &self.damping, q, e_v, q_dot)
    }

    /// The equivalent camera twist (16) of the joint velocity `q_dot` applied
    /// at `q`: `v_c = -cVe e_v` with `e_v = eJe(q) q_dot`, so that
    /// `cMo(t + dt) = exp(-dt v_c^) cMo(t)` to first order (see the type's docs).
    pub fn camera_twist(&self, data: &mut RigData, q: &[f64], q_dot: &[f64]) -> Result<Twist> {
        self.chain
            .check_joint_vector("joint velocity q_dot", q_dot)?;
        let b_m_e = self
            .chain
            .jacobian(&mut data.chain, q, JacobianFrame::Tip)?;
        let e_v = joints_to_effector_twist(data, q_dot);
        let c_v_e = VelocityTwistMatrix::from_pose(&self.b_m_c.inv_mul(&b_m_e));
        Ok(c_v_e.apply(&e_v).scaled(-1.0))
    }
}
