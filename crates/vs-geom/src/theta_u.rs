//! The theta-u (axis-angle) representation of rotations.
//!
//! A rotation by `theta` about the unit axis `u` is stored as the 3-vector
//! `theta * u`, with `theta` in `[0, pi]`. The representation is singular only at
//! `theta = 2k*pi` (k != 0), which never occurs since `theta <= pi`.
//!
//! # Precision
//!
//! Conversions go through the unit quaternion `q = (cos(theta/2), sin(theta/2) u)`:
//!
//! - to theta-u: `theta = 2 atan2(|q_v|, q_w)` after choosing the sign `q_w >= 0`,
//!   then `theta u = (theta / |q_v|) q_v`. `atan2` keeps full relative precision at
//!   both ends: near 0 the ratio `theta/|q_v|` is taken from its series, and near pi
//!   the axis is `q_v / |q_v|` with `|q_v|` close to 1, so no division by a small
//!   number and no loss of the axis (unlike `acos((trace - 1)/2)` with
//!   `(R - R^T)/(2 sin theta)`, which loses about half the digits near 0 and all of
//!   the axis near pi);
//! - from a rotation matrix, the quaternion comes from nalgebra's
//!   `UnitQuaternion::from_rotation_matrix` (Shepperd's method, which picks the
//!   largest of the four candidate pivots and so stays accurate near pi).
//!
//! # Exactly at pi
//!
//! A rotation by pi about `u` equals the rotation by pi about `-u`. When the
//! quaternion's scalar part is zero to rounding (`|q_w| <= 1e-15`, that is
//! `|theta - pi| <= 2e-15`), [`theta_u_from_quaternion`] returns the vector whose
//! largest-magnitude component is positive, so that the result is a function of the
//! rotation, not of the sign of the quaternion that happens to represent it.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

/// Below this `|q_v|` the ratio `theta/|q_v|` is taken from its series.
const SMALL_VECTOR_PART: f64 = 1e-6;
/// `|q_w|` at or below this is treated as a rotation by exactly pi.
const AT_PI_SCALAR_PART: f64 = 1e-15;

/// Theta-u vector of a unit quaternion, with `theta` in `[0, pi]`.
///
/// ```
/// use nalgebra::{UnitQuaternion, Vector3};
/// let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.1, -0.2, 0.3));
/// let tu = vs_geom::theta_u_from_quaternion(&q);
/// assert!((tu - Vector3::new(0.1, -0.2, 0.3)).norm() < 1e-15);
/// ```
pub fn theta_u_from_quaternion(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = q.quaternion();
    let (mut w, mut v) = (q.w, q.imag());
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let n = v.norm();
    if n < SMALL_VECTOR_PART {
        // theta/n = 2 atan(n/w)/n = (2/w) (1 - n^2/(3 w^2) + ...); omitted term
        // (2/w) n^4/(5 w^4) < 1e-24 relative here.
        let w2 = w * w;
        return v * (2.0 / w * (1.0 - n * n / (3.0 * w2)));
    }
    let theta = 2.0 * n.atan2(w);
    let mut tu = v * (theta / n);
    if w <= AT_PI_SCALAR_PART {
        let imax = tu.iamax();
        if tu[imax] < 0.0 {
            tu = -tu;
        }
    }
    tu
}

/// Unit quaternion of a theta-u vector (exact for every angle; small angles use
/// the series of `sin(theta/2)/theta`).
///
/// ```
/// use nalgebra::Vector3;
/// let q = vs_geom::quaternion_from_theta_u(&Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
/// assert!((q.angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
/// ```
pub fn quaternion_from_theta_u(theta_u: &Vector3<f64>) -> UnitQuaternion<f64> {
    let theta = theta_u.norm();
    let half = 0.5 * theta;
    // sin(theta/2)/theta = sinc(theta/2)/2
    let k = 0.5 * crate::series::sinc(half);
    let q = Quaternion::new(half.cos(), k * theta_u.x, k * theta_u.y, k * theta_u.z);
    UnitQuaternion::new_normalize(q)
}

/// Theta-u vector of a rotation matrix (see the module docs for the method).
///
/// ```
/// use nalgebra::{Rotation3, Vector3};
/// let r = Rotation3::from_scaled_axis(Vector3::new(3.0, 0.0, 0.0));
/// let tu = vs_geom::theta_u_from_rotation(&r);
/// assert!((tu.x - 3.0).abs() < 1e-14);
/// ```
pub fn theta_u_from_rotation(r: &Rotation3<f64>) -> Vector3<f64> {
    theta_u_from_quaternion(&UnitQuaternion::from_rotation_matrix(r))
}

/// Rotation matrix of a theta-u vector, by Rodrigues' formula
/// `R = I + sinc(theta) [theta u]x + mcosc(theta) [theta u]x^2`
/// (the form ViSP's `vpRotationMatrix(vpThetaUVector)` uses).
pub fn rotation_from_theta_u(theta_u: &Vector3<f64>) -> Rotation3<f64> {
    let theta = theta_u.norm();
    let k = theta_u.cross_matrix();
    let m =
        Matrix3::identity() + k * crate::series::sinc(theta) + k * k * crate::series::mcosc(theta);
    Rotation3::from_matrix_unchecked(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn axis(a: f64, b: f64) -> Vector3<f64> {
        Vector3::new(a.sin() * b.cos(), a.sin() * b.sin(), a.cos())
    }

    /// Round trips at the angles where implementations usually fail. The
    /// quaternion path keeps relative precision, so the theta-u vector comes back
    /// to a few ulps of its norm: 4 eps * max(theta, tiny) is allowed.
    #[test]
    fn round_trip_at_special_angles() {
        let u = axis(0.7, 2.1);
        for &theta in &[0.0, 1e-12, 1e-6, 1.0, PI - 1e-9] {
            let tu = u * theta;
            let back_q = theta_u_from_quaternion(&quaternion_from_theta_u(&tu));
            let back_r = theta_u_from_rotation(&rotation_from_theta_u(&tu));
            let tol = 8.0 * f64::EPSILON * theta.max(1e-300);
            assert!(
                (back_q - tu).norm() <= tol,
                "quaternion, theta {theta}: {back_q:?}"
            );
            // The matrix path: Rodrigues then Shepperd lose about eps per entry.
            assert!(
                (back_r - tu).norm() <= 4e-15_f64.max(tol),
                "matrix, theta {theta}: {back_r:?}"
            );
        }
    }

    /// Exactly pi: the axis sign is canonical (largest component positive), and
    /// both signs of the axis give the same vector.
    #[test]
    fn exactly_pi_is_canonical() {
        let u = axis(0.7, 2.1);
        let a = theta_u_from_rotation(&rotation_from_theta_u(&(u * PI)));
        let b = theta_u_from_rotation(&rotation_from_theta_u(&(-u * PI)));
        assert!((a - b).norm() < 1e-14, "{a:?} vs {b:?}");
        assert!(a[a.iamax()] > 0.0);
        assert!((a.norm() - PI).abs() < 1e-14);
        // the rotation is unchanged
        let ra = rotation_from_theta_u(&a);
        let ru = rotation_from_theta_u(&(u * PI));
        assert!((ra.matrix() - ru.matrix()).norm() < 1e-14);
    }

    /// Rodrigues' matrix equals nalgebra's rotation.
    #[test]
    fn rodrigues_matches_nalgebra() {
        let tu = Vector3::new(0.3, -1.2, 0.8);
        let r = rotation_from_theta_u(&tu);
        let r_na = Rotation3::from_scaled_axis(tu);
        assert!((r.matrix() - r_na.matrix()).norm() < 1e-15);
    }

    proptest! {
        /// Random rotations: theta-u -> R -> theta-u is the identity for theta in
        /// [0, pi - 1e-6] (away from the pi ambiguity), to 1e-14 (a few eps on
        /// entries of size 1).
        #[test]
        fn round_trip_random(a in 0.0..PI, b in -PI..PI, theta in 0.0..(PI - 1e-6)) {
            let tu = axis(a, b) * theta;
            let back = theta_u_from_rotation(&rotation_from_theta_u(&tu));
            prop_assert!((back - tu).norm() < 1e-14);
        }

        /// The returned angle is always in [0, pi].
        #[test]
        fn angle_in_range(x in -10.0..10.0f64, y in -10.0..10.0f64, z in -10.0..10.0f64) {
            let q = UnitQuaternion::from_scaled_axis(Vector3::new(x, y, z));
            let tu = theta_u_from_quaternion(&q);
            prop_assert!(tu.norm() <= PI + 1e-15);
            let q2 = quaternion_from_theta_u(&tu);
            prop_assert!(q.angle_to(&q2) < 1e-12);
        }
    }
}
