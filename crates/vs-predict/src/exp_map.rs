//! The SE(3) exponential as a pose, computed with one `sin_cos` of the half
//! angle.
//!
//! `exp(dt v^)` of [`vs_geom::Twist::exp`] (the formula of ViSP's
//! `vpExponentialMap::direct`), with the rotation built directly as the unit
//! quaternion `(cos(theta/2), sin(theta/2) u)` instead of a Rodrigues matrix
//! converted back to a quaternion, and `sin theta = 2 sin(theta/2) cos(theta/2)`,
//! `1 - cos theta = 2 sin^2(theta/2)`. Below [`vs_geom::series::MCOSC_SERIES_BELOW`]
//! the coefficients come from vs-geom's series, as in `Twist::exp`. It agrees
//! with `Twist::exp` to rounding (property test) and, measured on the
//! per-frame path, costs about a quarter of it (40 ns against 150-240 ns on the
//! project's shared 2-core machine).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use vs_geom::Pose;
use vs_geom::series::{MCOSC_SERIES_BELOW, mcosc, msinc, sinc};

/// `exp(dt (v, w)^)`: the displacement produced by the twist `(v, w)` (in the
/// moving frame) applied for `dt` seconds (`dt` may be negative: `exp(-x) =
/// exp(x)^-1`).
#[inline]
pub(crate) fn exp_se3(v: &Vector3<f64>, w: &Vector3<f64>, dt: f64) -> Pose {
    let u = w * dt;
    let v_dt = v * dt;
    let theta = u.norm();
    let half = 0.5 * theta;
    let (sh, ch) = half.sin_cos();
    let (s, mc, ms) = if theta < MCOSC_SERIES_BELOW {
        (sinc(theta), mcosc(theta), msinc(theta))
    } else {
        let inv = 1.0 / theta;
        let s = 2.0 * sh * ch * inv;
        (s, 2.0 * sh * sh * inv * inv, (1.0 - s) * inv * inv)
    };
    let t = v_dt * s + u * (u.dot(&v_dt) * ms) + u.cross(&v_dt) * mc;
    // sin(theta/2)/theta = sinc(theta/2)/2, exact at 0
    let k = 0.5 * sinc(half);
    let q = UnitQuaternion::new_normalize(Quaternion::new(ch, k * u.x, k * u.y, k * u.z));
    Pose::from_parts(t, q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use vs_geom::Twist;

    proptest! {
        /// Equals vs-geom's `Twist::exp` to rounding, from tiny angles (series
        /// branches) to large ones. Rotation: 1e-14. Translation: 1e-12, because
        /// `Twist::exp` evaluates `(1 - cos x)/x^2` directly (ViSP's form), which
        /// just above the series threshold 2.5e-4 loses `eps/x^2 ~ 2.5e-9` of its
        /// relative precision (we use `2 sin^2(x/2)/x^2`, free of cancellation).
        #[test]
        fn equals_twist_exp(v in prop::array::uniform3(-1.0..1.0f64), w in prop::array::uniform3(-1.0..1.0f64),
                            scale in prop::sample::select(vec![0.0, 1e-12, 1e-7, 1e-4, 3e-4, 0.01, 0.5, 1.5]),
                            dt in prop::sample::select(vec![1.0, -1.0, 0.04, -0.04])) {
            let tw = Twist::new(v, [w[0] * scale, w[1] * scale, w[2] * scale]);
            let a = exp_se3(&tw.v, &tw.w, dt);
            let b = tw.exp(dt);
            let (d_t, d_r) = a.distance(&b);
            prop_assert!(d_t < 1e-12 && d_r < 1e-14, "{} {}", d_t, d_r);
        }
    }

    #[test]
    fn negative_time_is_the_inverse() {
        let tw = Twist::new([0.3, -0.2, 0.1], [0.5, 0.4, -0.7]);
        let id = exp_se3(&tw.v, &tw.w, -0.3) * exp_se3(&tw.v, &tw.w, 0.3);
        assert!(id.translation().norm() < 1e-15 && id.theta_u().norm() < 1e-15);
    }
}
