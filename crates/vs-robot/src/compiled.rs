//! The chain compiled for the hot loop of the forward kinematics: per joint,
//! the constant translation, the half-angle scale and offset fed to `sin_cos`,
//! the axis kind (a coordinate axis gets a specialised product) and how the
//! constant rotation combines with the motion (folded into the angle when it
//! is a rotation about the joint's own axis); and the quaternion products
//! that read it. Quaternions are `[w, x, y, z]`.

use crate::joint::JointType;
use nalgebra::{Isometry3, Vector3};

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
    pub(crate) pre_t: [f64; 3],
    /// The half angle fed to `sin_cos` is `half_scale q + half_offset`
    /// (`sign / 2` and the folded offset; 0 and 0 for a prismatic joint).
    pub(crate) half_scale: f64,
    pub(crate) half_offset: f64,
    pub(crate) motion: Motion,
    pub(crate) axis: AxisKind,
    /// +1 or -1: the axis is `sign * e_k` for the coordinate kinds.
    pub(crate) sign: f64,
}

/// The compiled chain: joints and the constant tip transform.
#[derive(Clone, Debug, PartialEq, Default)]
pub(crate) struct FastChain {
    pub(crate) joints: Vec<FastJoint>,
    pub(crate) tip_q: [f64; 4],
    pub(crate) tip_t: [f64; 3],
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
    /// Compiles the joints of types `types`, constant transforms `pre` and
    /// axes `axes` (one per joint, as [`crate::Chain`] stores them) and the
    /// constant tip transform `last_m_tip`.
    pub(crate) fn compile(
        types: &[JointType],
        pre: &[Isometry3<f64>],
        axes: &[Vector3<f64>],
        last_m_tip: &Isometry3<f64>,
    ) -> Self {
        let joints = types
            .iter()
            .zip(pre)
            .zip(axes)
            .map(|((&joint_type, pre), &a)| {
                let (pre_q, pre_t) = quat_of(pre);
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
                let motion = if joint_type == JointType::Prismatic {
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
        let (tip_q, tip_t) = quat_of(last_m_tip);
        Self {
            joints,
            tip_q,
            tip_t,
        }
    }
}

#[inline(always)]
pub(crate) fn qmul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// `q (x) (c, s e_k)` or `q (x) (c, s a)`.
#[inline(always)]
pub(crate) fn qmul_axis(a: &[f64; 4], axis: AxisKind, c: f64, s: f64) -> [f64; 4] {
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
pub(crate) fn qrot(q: &[f64; 4], v: &[f64; 3]) -> [f64; 3] {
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
pub(crate) fn axis_in_base(q: &[f64; 4], j: &FastJoint) -> [f64; 3] {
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
