//! The eye-in-hand rig: a camera carried by the effector.

use crate::chain::Chain;
use crate::dls::Damping;
use crate::error::Result;
use crate::kinematics::JacobianFrame;
use crate::rig::{
    JointVelocityReport, RigData, check_out, effector_twist_to_joints, joints_to_effector_twist,
};
use vs_geom::{Pose, Twist, VelocityTwistMatrix};

/// A camera rigidly mounted on the tip of a chain at `eMc` (the camera in the
/// effector frame).
///
/// The control law (14) gives the camera twist `c_v` (camera frame); the
/// effector must then move with the body twist `e_v = eVc c_v`, and
/// `q_dot = eJe^+ eVc c_v` (damped least squares, see [`Damping`]).
///
/// For calibration errors build two rigs on the same chain: one with the true
/// `eMc` for the world, one with a perturbed `eMc` (see
/// [`crate::perturb_pose`]) for the controller and the predictor.
///
/// ```
/// use vs_geom::{Pose, Twist};
/// use vs_robot::{BundledRobot, EyeInHand, RigData};
/// # fn main() -> Result<(), vs_robot::RobotError> {
/// let e_m_c = Pose::from_vector6(&[0.0, 0.0, 0.05, 0.0, 0.0, 0.0])?;
/// let rig = EyeInHand::new(BundledRobot::Ur5.chain()?, e_m_c);
/// let mut data = RigData::new(&rig.chain);
/// let q = [0.1, -1.2, 1.3, -0.4, 1.5, 0.6];
/// let c_v = Twist::new([0.01, -0.02, 0.03], [0.05, 0.0, -0.1]);
/// let mut q_dot = [0.0; 6];
/// let report = rig.joint_velocity(&mut data, &q, &c_v, &mut q_dot)?;
/// assert!(!report.damped && report.scale == 1.0);
/// // the reverse map gives back the camera twist
/// let back = rig.camera_twist(&mut data, &q, &q_dot)?;
/// assert!((back.to_vector6() - c_v.to_vector6()).norm() < 1e-12);
/// # Ok(()) }
/// ```
#[derive(Clone, Debug)]
pub struct EyeInHand {
    /// The arm, base to effector (tip).
    pub chain: Chain,
    /// `eMc`: the camera in the effector frame.
    pub e_m_c: Pose,
    /// Damped least squares parameters (default [`Damping::default`]).
    pub damping: Damping,
}

impl EyeInHand {
    /// A rig with the default damping.
    pub fn new(chain: Chain, e_m_c: Pose) -> Self {
        Self {
            chain,
            e_m_c,
            damping: Damping::default(),
        }
    }

    /// `bMc = bMe(q) eMc`, the camera pose in the base.
    pub fn b_m_c(&self, data: &mut RigData, q: &[f64]) -> Result<Pose> {
        Ok(self.chain.forward_kinematics(&mut data.chain, q)? * self.e_m_c)
    }

    /// `q_dot = eJe^+ eVc c_v` (damped least squares, then one velocity-limit
    /// factor for all joints). `c_v` is the camera twist in the camera frame
    /// (the output of (14)); writes `q_dot` (length `dof()`). The report gives
    /// the factor, the damping and the position limits at `q`.
    pub fn joint_velocity(
        &self,
        data: &mut RigData,
        q: &[f64],
        c_v: &Twist,
        q_dot: &mut [f64],
    ) -> Result<JointVelocityReport> {
        c_v.check_finite()?;
        self.damping.validate()?;
        check_out(&self.chain, q_dot)?;
        self.chain
            .jacobian(&mut data.chain, q, JacobianFrame::Tip)?;
        let e_v = VelocityTwistMatrix::from_pose(&self.e_m_c).apply(c_v);
        effector_twist_to_joints(&self.chain, data, &self.damping, q, &e_v, q_dot)
    }

    /// The reverse map, (16) for the eye-in-hand case: the camera twist that
    /// the joint velocity `q_dot` applied at `q` produces,
    /// `c_v = cVe eJe(q) q_dot`: `bMc(t + dt) = bMc(t) exp(dt c_v^)` to first
    /// order. Feed this, not the commanded twist, to the predictor: it
    /// includes the damping and the velocity-limit scaling.
    pub fn camera_twist(&self, data: &mut RigData, q: &[f64], q_dot: &[f64]) -> Result<Twist> {
        self.chain
            .check_joint_vector("joint velocity q_dot", q_dot)?;
        self.chain
            .jacobian(&mut data.chain, q, JacobianFrame::Tip)?;
        let e_v = joints_to_effector_twist(data, q_dot);
        Ok(VelocityTwistMatrix::from_pose(&self.e_m_c)
            .inverse()
            .apply(&e_v))
    }
}
