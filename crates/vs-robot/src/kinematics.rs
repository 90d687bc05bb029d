//! Forward kinematics and the geometric Jacobian of the tip.
//!
//! The hot loop works on plain arrays. At load time each joint is compiled:
//! a constant rotation about the joint's own axis (the identity included, as
//! for every UR5 joint) is folded into the angle as an offset, so that the
//! joint costs one axis-specialised product (8 multiplications for a
//! coordinate axis) instead of a full quaternion product plus that one; any
//! other constant rotation keeps its product. Per call, the half angles of
//! up to eight joints go through one branch-free `sin_cos` evaluated two
//! lanes at a time; then per joint one rotation of the constant translation
//! (skipped for the first joint, which starts from the base), the joint's
//! product, and its axis in the base read from the quaternion without
//! forming the matrix. The Jacobian's columns come from the axes and origins
//! so computed. Quaternions are `[w, x, y, z]`.

use crate::chain::Chain;
use crate::compiled::{Motion, axis_in_base, qmul, qmul_axis, qrot};
use crate::data::ChainData;
use crate::error::{Result, RobotError};
use crate::trig::{LANES, sin_cos_lanes};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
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

fn pose(q: &[f64; 4], t: &[f64; 3]) -> Pose {
    Pose::from_isometry(Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3])),
    ))
}

#[inline(always)]
fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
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

    /// The FK loop: joint frames (as poses), their axes in the base, the tip.
    fn fk_into(&self, data: &mut ChainData, q: &[f64]) -> ([f64; 4], [f64; 3]) {
        let mut r = [1.0, 0.0, 0.0, 0.0];
        let mut t = [0.0; 3];
        let joints = &self.fast.joints;
        let mut first = true;
        let mut frames = data
            .joint_frames
            .iter_mut()
            .zip(data.axes_b.iter_mut())
            .zip(data.origins_b.iter_mut());
        for (block, q_block) in joints.chunks(LANES).zip(q.chunks(LANES)) {
            // the half angles of up to eight joints, then their sines and
            // cosines together (vectorised; the library beyond 1e5 rad)
            let mut half = [0.0; LANES];
            for ((h, j), &qi) in half.iter_mut().zip(block).zip(q_block) {
                *h = j.half_scale * qi + j.half_offset;
            }
            let (sin, cos) = if half.iter().all(|h| h.abs() <= 1e5) {
                sin_cos_lanes(&half)
            } else {
                let mut sc = ([0.0; LANES], [0.0; LANES]);
                for (k, h) in half.iter().enumerate() {
                    (sc.0[k], sc.1[k]) = h.sin_cos();
                }
                sc
            };
            for (((j, &qi), (s, c)), ((frame, axis_b), origin_b)) in block
                .iter()
                .zip(q_block)
                .zip(sin.iter().zip(&cos))
                .zip(&mut frames)
            {
                if first {
                    // the base frame: no rotation yet
                    t = j.pre_t;
                    first = false;
                } else {
                    let d = qrot(&r, &j.pre_t);
                    t = [t[0] + d[0], t[1] + d[1], t[2] + d[2]];
                }
                let z;
                match j.motion {
                    Motion::FoldedRotation { .. } => {
                        r = qmul_axis(&r, j.axis, *c, *s);
                        z = axis_in_base(&r, j);
                    }
                    Motion::Rotation { pre_q } => {
                        r = qmul_axis(&qmul(&r, &pre_q), j.axis, *c, *s);
                        z = axis_in_base(&r, j);
                    }
                    Motion::Translation { pre_q } => {
                        if let Some(pre_q) = pre_q {
                            r = qmul(&r, &pre_q);
                        }
                        z = axis_in_base(&r, j);
                        t = [t[0] + qi * z[0], t[1] + qi * z[1], t[2] + qi * z[2]];
                    }
                }
                *axis_b = z;
                *origin_b = t;
                *frame = pose(&r, &t);
            }
        }
        let d = qrot(&r, &self.fast.tip_t);
        let t_e = [t[0] + d[0], t[1] + d[1], t[2] + d[2]];
        let r_e = qmul(&r, &self.fast.tip_q);
        data.b_m_e = pose(&r_e, &t_e);
        (r_e, t_e)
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
        self.fk_into(data, q);
        Ok(data.b_m_e)
    }

    /// Forward kinematics, then the 6 x n geometric Jacobian of the tip in
    /// `frame`, linear rows first, written into `data.jacobian()`; returns `bMe`
    /// (and fills `data.joint_frames()` as [`Chain::forward_kinematics`] does).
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
        self.check_q(q)?;
        self.check_data(data)?;
        let (r_e, p_e) = self.fk_into(data, q);
        // bRe^T rows = bRe columns
        let [w, x, y, z] = r_e;
        let rt = [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y + w * z),
                2.0 * (x * z - w * y),
            ],
            [
                2.0 * (x * y - w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z + w * x),
            ],
            [
                2.0 * (x * z + w * y),
                2.0 * (y * z - w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ];
        let rot = |v: [f64; 3]| -> [f64; 3] {
            [
                rt[0][0] * v[0] + rt[0][1] * v[1] + rt[0][2] * v[2],
                rt[1][0] * v[0] + rt[1][1] * v[1] + rt[1][2] * v[2],
                rt[2][0] * v[0] + rt[2][1] * v[1] + rt[2][2] * v[2],
            ]
        };
        let cols = data.jacobian.as_mut_slice().chunks_exact_mut(6);
        for (((col, j), z), p) in cols
            .zip(&self.fast.joints)
            .zip(&data.axes_b)
            .zip(&data.origins_b)
        {
            let (mut lin, mut ang) = if let Motion::Translation { .. } = j.motion {
                (*z, [0.0; 3])
            } else {
                (cross(z, &[p_e[0] - p[0], p_e[1] - p[1], p_e[2] - p[2]]), *z)
            };
            if frame == JacobianFrame::Tip {
                lin = rot(lin);
                ang = rot(ang);
            }
            col[..3].copy_from_slice(&lin);
            col[3..].copy_from_slice(&ang);
        }
        Ok(data.b_m_e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BundledRobot;

    /// The UR5's constant rotations are all about the next joint's axis (or
    /// none): every joint is folded; the Panda's are about x for z axes: none is.
    #[test]
    fn constant_rotations_about_the_axis_are_folded() -> Result<()> {
        let ur5 = BundledRobot::Ur5.chain()?;
        let folded = |c: &Chain| {
            c.fast
                .joints
                .iter()
                .filter(|j| matches!(j.motion, Motion::FoldedRotation { .. }))
                .count()
        };
        assert_eq!(folded(&ur5), 6);
        // shoulder_lift and wrist_1: Ry(pi/2) before a y axis, half offset pi/4
        for k in [1, 3] {
            let Motion::FoldedRotation { half_offset } = ur5.fast.joints[k].motion else {
                unreachable!("checked above")
            };
            assert!((half_offset - std::f64::consts::FRAC_PI_4).abs() < 1e-11);
        }
        let panda = BundledRobot::Panda.chain()?;
        assert_eq!(folded(&panda), 1); // joint 1 only (no constant rotation)
        Ok(())
    }
}
