//! Forward kinematics and the geometric Jacobian of the tip.

use crate::chain::{Chain, JointType};
use crate::data::ChainData;
use crate::error::{Result, RobotError};
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion};
use vs_geom::Pose;

/// The frame in which [`Chain::jacobian`] expresses the tip's twist.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JacobianFrame {
    /// Base-aligned axes at the tip (Pinocchio's `LOCAL_WORLD_ALIGNED`):
    /// `(b p_e_dot, b w_e) = bJe q_dot`, the tip origin's velocity and the
    /// angular velocity, both in base coordinates.
    Base,
    /// The tip frame (Pinocchio's `LOCAL`): `e_v = eJe q_dot`, the body twist
    /// of the tip in its own frame, `eJe = diag(bRe^T, bRe^T) bJe`; this is the
    /// twist that `bMe(t + dt) = bMe exp(dt e_v^)` integrates.
    Tip,
}

impl Chain {
    fn check_data(&self, data: &ChainData) -> Result<()> {
        if data.dof() != self.dof() {
            return Err(RobotError::DimensionMismatch {
                what: "ChainData (built for another chain)",
                expected: self.dof(),
                got: data.dof(),
            });
        }
        Ok(())
    }

    /// Forward kinematics: fills `data.joint_frames()` and returns `bMe`, the
    /// tip in the base, `bMe = prod_i (pre_i J_i(q_i)) * i_M_e` (see [`Chain`]).
    ///
    /// `q` must have `dof()` finite entries; limits are not checked here (see
    /// [`Chain::check_limits`]). No allocation.
    ///
    /// ```
    /// use vs_robot::{BundledRobot, ChainData};
    /// # fn main() -> Result<(), vs_robot::RobotError> {
    /// let ur5 = BundledRobot::Ur5.chain()?;
    /// let mut data = ChainData::new(&ur5);
    /// let b_m_e = ur5.forward_kinematics(&mut data, &[0.0; 6])?;
    /// // arm stretched along +x of base_link: |a2 + a3| = 0.81725 m, d4 + d6 = 0.19145 m
    /// assert!((b_m_e.translation().x - 0.81725).abs() < 1e-9);
    /// assert!((b_m_e.translation().y - 0.19145).abs() < 1e-9);
    /// # Ok(()) }
    /// ```
    pub fn forward_kinematics(&self, data: &mut ChainData, q: &[f64]) -> Result<Pose> {
        self.check_q(q)?;
        self.check_data(data)?;
        let mut t = Isometry3::identity();
        for i in 0..self.dof() {
            t *= self.pre[i];
            match self.types[i] {
                JointType::Revolute | JointType::Continuous => {
                    t.rotation *=
                        UnitQuaternion::from_axis_angle(&Unit::new_unchecked(self.axes[i]), q[i]);
                }
                JointType::Prismatic => {
                    t *= Translation3::from(self.axes[i] * q[i]);
                }
            }
            data.joint_frames[i] = Pose::from_isometry(t);
        }
        data.b_m_e = Pose::from_isometry(t * self.last_m_tip);
        Ok(data.b_m_e)
    }

    /// Forward kinematics, then the 6 x n geometric Jacobian of the tip in
    /// `frame`, linear rows first, written into `data.jacobian()`; returns `bMe`.
    ///
    /// Column i, in base-aligned axes, with `z_i = bR_i a_i` and `p_i` the
    /// origin of joint frame i: `(z_i x (p_e - p_i), z_i)` for a rotational
    /// joint, `(z_i, 0)` for a prismatic one. In the tip frame both halves are
    /// rotated by `bRe^T`. No allocation.
    ///
    /// ```
    /// use vs_robot::{BundledRobot, ChainData, JacobianFrame};
    /// # fn main() -> Result<(), vs_robot::RobotError> {
    /// let ur5 = BundledRobot::Ur5.chain()?;
    /// let mut data = ChainData::new(&ur5);
    /// let q = [0.1, -1.2, 1.3, -0.4, 1.5, 0.6];
    /// ur5.jacobian(&mut data, &q, JacobianFrame::Base)?;
    /// // the first joint turns about the base z axis
    /// let j = data.jacobian();
    /// assert!((j[(5, 0)] - 1.0).abs() < 1e-12 && j[(3, 0)].abs() < 1e-12);
    /// # Ok(()) }
    /// ```
    pub fn jacobian(&self, data: &mut ChainData, q: &[f64], frame: JacobianFrame) -> Result<Pose> {
        let b_m_e = self.forward_kinematics(data, q)?;
        let p_e = b_m_e.iso.translation.vector;
        let r_e_t = b_m_e
            .iso
            .rotation
            .inverse()
            .to_rotation_matrix()
            .into_inner();
        for i in 0..self.dof() {
            let f = &data.joint_frames[i].iso;
            let z = f.rotation * self.axes[i];
            let (mut lin, mut ang) = if self.types[i].is_rotational() {
                (z.cross(&(p_e - f.translation.vector)), z)
            } else {
                (z, nalgebra::Vector3::zeros())
            };
            if frame == JacobianFrame::Tip {
                lin = r_e_t * lin;
                ang = r_e_t * ang;
            }
            let mut col = data.jacobian.column_mut(i);
            col.fixed_rows_mut::<3>(0).copy_from(&lin);
            col.fixed_rows_mut::<3>(3).copy_from(&ang);
        }
        Ok(b_m_e)
    }
}
