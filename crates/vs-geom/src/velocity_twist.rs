//! The velocity twist matrix `aVb`, which changes the frame of a twist.

use crate::pose::Pose;
use crate::twist::Twist;
use nalgebra::{Matrix3, Matrix6, Vector3};

/// The velocity twist matrix `aVb = [aRb, [a t_b]x aRb; 0, aRb]`, built from `aMb`:
/// it maps a twist of a rigid body expressed in frame b (at b's origin) to the
/// same motion expressed in frame a (at a's origin), `a_v = aVb * b_v`.
///
/// Stored as `(aRb, a t_b)`; [`Self::apply`] uses the structure (no 6 x 6
/// product) and [`Self::to_matrix`] gives the matrix.
///
/// ```
/// use vs_geom::{Pose, Twist, VelocityTwistMatrix};
/// # fn main() -> Result<(), vs_geom::GeomError> {
/// let e_m_c = Pose::from_vector6(&[0.0, 0.0, 0.1, 0.0, 0.0, 1.0])?;
/// let e_v_c = VelocityTwistMatrix::from_pose(&e_m_c);
/// let c_v = Twist::new([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
/// let e_v = e_v_c.apply(&c_v);
/// // a rotation about the camera axis, which lies on the effector's z axis
/// assert!(e_v.v.norm() < 1e-15 && (e_v.w.z - 1.0).abs() < 1e-15);
/// // the inverse maps back
/// let back = e_v_c.inverse().apply(&e_v);
/// assert!((back.to_vector6() - c_v.to_vector6()).norm() < 1e-15);
/// # Ok(()) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityTwistMatrix {
    /// `aRb`.
    pub r: Matrix3<f64>,
    /// `a t_b`.
    pub t: Vector3<f64>,
}

impl VelocityTwistMatrix {
    /// The identity.
    pub fn identity() -> Self {
        Self {
            r: Matrix3::identity(),
            t: Vector3::zeros(),
        }
    }

    /// `aVb` from `aMb`.
    pub fn from_pose(a_m_b: &Pose) -> Self {
        Self {
            r: a_m_b.rotation_matrix(),
            t: a_m_b.translation(),
        }
    }

    /// `a_v = aVb * b_v = (aRb v + a t_b x (aRb w), aRb w)`.
    #[inline]
    pub fn apply(&self, b_v: &Twist) -> Twist {
        let w = self.r * b_v.w;
        Twist {
            v: self.r * b_v.v + self.t.cross(&w),
            w,
        }
    }

    /// The inverse `bVa = [aRb^T, -aRb^T [a t_b]x; 0, aRb^T]`.
    #[must_use]
    pub fn inverse(&self) -> Self {
        let rt = self.r.transpose();
        Self {
            r: rt,
            t: -(rt * self.t),
        }
    }

    /// The 6 x 6 matrix.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.r);
        m.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(self.t.cross_matrix() * self.r));
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.r);
        m
    }
}

impl core::ops::Mul for VelocityTwistMatrix {
    type Output = VelocityTwistMatrix;
    /// `aVc = aVb * bVc`.
    fn mul(self, b_v_c: VelocityTwistMatrix) -> VelocityTwistMatrix {
        VelocityTwistMatrix {
            r: self.r * b_v_c.r,
            t: self.r * b_v_c.t + self.t,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn pose(x: [f64; 6]) -> Pose {
        Pose::from_vector6(&x).expect("finite")
    }

    /// The twist matrix transports velocities of points: a body with twist b_v
    /// (in b) moves a point with a-velocity equal to the one computed from a_v.
    #[test]
    fn transports_point_velocity() {
        let a_m_b = pose([0.3, -0.1, 0.5, 0.2, -0.7, 1.1]);
        let b_v = Twist::new([0.1, 0.2, -0.3], [0.4, -0.5, 0.6]);
        let a_v = VelocityTwistMatrix::from_pose(&a_m_b).apply(&b_v);
        // the body moves: aMb(t) = aMb * exp(t b_v) = exp(t a_v) * aMb
        let h = 0.37;
        let lhs = a_m_b * b_v.exp(h);
        let rhs = a_v.exp(h) * a_m_b;
        let (dt, dr) = lhs.distance(&rhs);
        assert!(dt < 1e-14 && dr < 1e-14);
    }

    proptest! {
        /// aVb * bVc = aVc, inverse(aVb) = bVa, and the matrix form agrees
        /// (1e-12: products of entries of size up to ~5).
        #[test]
        fn identities(a in prop::array::uniform6(-2.0..2.0f64), b in prop::array::uniform6(-2.0..2.0f64)) {
            let a_m_b = pose(a);
            let b_m_c = pose(b);
            let a_v_b = VelocityTwistMatrix::from_pose(&a_m_b);
            let b_v_c = VelocityTwistMatrix::from_pose(&b_m_c);
            let a_v_c = VelocityTwistMatrix::from_pose(&(a_m_b * b_m_c));
            prop_assert!(((a_v_b * b_v_c).to_matrix() - a_v_c.to_matrix()).norm() < 1e-12);
            prop_assert!((a_v_b.inverse().to_matrix() - VelocityTwistMatrix::from_pose(&a_m_b.inverse()).to_matrix()).norm() < 1e-12);
            prop_assert!((a_v_b.to_matrix() * a_v_b.inverse().to_matrix() - Matrix6::identity()).norm() < 1e-12);
            let tw = Twist::new([a[3], b[0], b[1]], [b[2], a[0], a[1]]);
            prop_assert!((a_v_b.to_matrix() * tw.to_vector6() - a_v_b.apply(&tw).to_vector6()).norm() < 1e-12);
        }
    }
}
