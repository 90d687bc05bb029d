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

use crate::chain::{Chain, JointType};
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

/// Which coordinate axis a joint turns about (or slides along), for the
/// specialised products.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum AxisKind {
    X,
    Y,
    Z,
    /// Any other unit axis.
    General([f64; 3]),
}

/// How a joint's constant rotation and its motion combine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Motion {
    /// Rotational, with the constant rotation a rotation about the joint's
    /// own axis (the identity included), folded into the angle: the joint
    /// frame turns about the axis by `sign q + 2 half_offset`.
    FoldedRotation { half_offset: f64 },
    /// Rotational, with any other constant rotation `pre_q`.
    Rotation { pre_q: [f64; 4] },
    /// Prismatic, after the constant rotation `pre_q` (`None`: identity).
    Translation { pre_q: Option<[f64; 4]> },
}

/// A joint in the form the hot loop uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FastJoint {
    pre_t: [f64; 3],
    /// The half angle fed to `sin_cos` is `half_scale q + half_offset`
    /// (`sign / 2` and the folded offset; 0 and 0 for a prismatic joint).
    half_scale: f64,
    half_offset: f64,
    motion: Motion,
    axis: AxisKind,
    /// +1 or -1: the axis is `sign * e_k` for the coordinate kinds.
    sign: f64,
}

/// The compiled chain: joints and the constant tip transform.
#[derive(Clone, Debug, PartialEq, Default)]
pub(crate) struct FastChain {
    pub(crate) joints: Vec<FastJoint>,
    tip_q: [f64; 4],
    tip_t: [f64; 3],
}

fn quat_of(iso: &Isometry3<f64>) -> ([f64; 4], [f64; 3]) {
    let q = iso.rotation.quaternion();
    let t = iso.translation.vector;
    ([q.w, q.i, q.j, q.k], [t.x, t.y, t.z])
}

/// Folding tolerance: a constant rotation whose vector part is within this of
/// the joint axis's line is taken as a rotation about the axis (4 ulp; the
/// pose changes by as much, far below the 1e-9 of the DH tests).
const FOLD_TOLERANCE: f64 = 4.0 * f64::EPSILON;

/// The half angle `phi / 2` of `pre_q` as a rotation about the unit `u`, when
/// it is one (`pre_q = (cos(phi/2), sin(phi/2) u)`).
fn half_angle_about(pre_q: &[f64; 4], u: &[f64; 3]) -> Option<f64> {
    let v = [pre_q[1], pre_q[2], pre_q[3]];
    let along = v[0] * u[0] + v[1] * u[1] + v[2] * u[2];
    let off = [
        v[0] - along * u[0],
        v[1] - along * u[1],
        v[2] - along * u[2],
    ];
    let off = (off[0] * off[0] + off[1] * off[1] + off[2] * off[2]).sqrt();
    (off <= FOLD_TOLERANCE).then(|| along.atan2(pre_q[0]))
}

impl FastChain {
    pub(crate) fn compile(chain: &Chain) -> Self {
        let joints = (0..chain.dof())
            .map(|i| {
                let (pre_q, pre_t) = quat_of(&chain.pre[i]);
                let a = chain.axes[i];
                let (axis, sign) = if a.y == 0.0 && a.z == 0.0 {
                    (AxisKind::X, a.x.signum())
                } else if a.x == 0.0 && a.z == 0.0 {
                    (AxisKind::Y, a.y.signum())
                } else if a.x == 0.0 && a.y == 0.0 {
                    (AxisKind::Z, a.z.signum())
                } else {
                    (AxisKind::General([a.x, a.y, a.z]), 1.0)
                };
                // the axis the specialised product turns about (sign apart)
                let base_axis = match axis {
                    AxisKind::X => [1.0, 0.0, 0.0],
                    AxisKind::Y => [0.0, 1.0, 0.0],
                    AxisKind::Z => [0.0, 0.0, 1.0],
                    AxisKind::General(u) => u,
                };
                let motion = if chain.types[i] == JointType::Prismatic {
                    let identity =
                        pre_q[1..].iter().all(|v| v.abs() <= FOLD_TOLERANCE) && pre_q[0] > 0.0;
                    Motion::Translation {
                        pre_q: (!identity).then_some(pre_q),
                    }
                } else {
                    match half_angle_about(&pre_q, &base_axis) {
                        Some(half_offset) => Motion::FoldedRotation { half_offset },
                        None => Motion::Rotation { pre_q },
                    }
                };
                let (half_scale, half_offset) = match motion {
                    Motion::FoldedRotation { half_offset } => (0.5 * sign, half_offset),
                    Motion::Rotation { .. } => (0.5 * sign, 0.0),
                    Motion::Translation { .. } => (0.0, 0.0),
                };
                FastJoint {
                    pre_t,
                    half_scale,
                    half_offset,
                    motion,
                    axis,
                    sign,
                }
            })
            .collect();
        let (tip_q, tip_t) = quat_of(&chain.last_m_tip);
        Self {
            joints,
            tip_q,
            tip_t,
        }
    }
}

#[inline(always)]
fn qmul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// `q (x) (c, s e_k)` or `q (x) (c, s a)`.
#[inline(always)]
fn qmul_axis(a: &[f64; 4], axis: AxisKind, c: f64, s: f64) -> [f64; 4] {
    match axis {
        AxisKind::X => [
            a[0] * c - a[1] * s,
            a[1] * c + a[0] * s,
            a[2] * c + a[3] * s,
            a[3] * c - a[2] * s,
        ],
        AxisKind::Y => [
            a[0] * c - a[2] * s,
            a[1] * c - a[3] * s,
            a[2] * c + a[0] * s,
            a[3] * c + a[1] * s,
        ],
        AxisKind::Z => [
            a[0] * c - a[3] * s,
            a[1] * c + a[2] * s,
            a[2] * c - a[1] * s,
            a[3] * c + a[0] * s,
        ],
        AxisKind::General(u) => qmul(a, &[c, s * u[0], s * u[1], s * u[2]]),
    }
}

/// `R(q) v = v + w t + u x t`, `t = 2 u x v`.
#[inline(always)]
fn qrot(q: &[f64; 4], v: &[f64; 3]) -> [f64; 3] {
    let t = [
        2.0 * (q[2] * v[2] - q[3] * v[1]),
        2.0 * (q[3] * v[0] - q[1] * v[2]),
        2.0 * (q[1] * v[1] - q[2] * v[0]),
    ];
    [
        v[0] + q[0] * t[0] + (q[2] * t[2] - q[3] * t[1]),
        v[1] + q[0] * t[1] + (q[3] * t[0] - q[1] * t[2]),
        v[2] + q[0] * t[2] + (q[1] * t[1] - q[2] * t[0]),
    ]
}

/// The joint axis in the base: `R(q) a` (a column of R for the coordinate kinds).
#[inline(always)]
fn axis_in_base(q: &[f64; 4], j: &FastJoint) -> [f64; 3] {
    let [w, x, y, z] = *q;
    let col = match j.axis {
        AxisKind::X => [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + w * z),
            2.0 * (x * z - w * y),
        ],
        AxisKind::Y => [
            2.0 * (x * y - w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z + w * x),
        ],
        AxisKind::Z => [
            2.0 * (x * z + w * y),
            2.0 * (y * z - w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
        AxisKind::General(u) => return qrot(q, &u),
    };
    [j.sign * col[0], j.sign * col[1], j.sign * col[2]]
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
