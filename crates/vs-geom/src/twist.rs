//! Velocity twists `v = (v, w)` and the exponential and logarithm of SE(3).

use crate::error::{GeomError, Result, check_finite};
use crate::pose::Pose;
use crate::series::{MCOSC_SERIES_BELOW, SmallAngle, l_omega_coeff};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3, Vector6};

/// A velocity twist, linear part first: `v = (v, w)`, in m/s and rad/s.
///
/// The frame in which it is expressed is part of the variable's name
/// (`c_v` for the camera velocity in the camera frame, `e_v` for the end effector
/// in its own frame).
///
/// ```
/// use vs_geom::Twist;
/// let c_v = Twist::new([0.1, 0.0, 0.0], [0.0, 0.0, 0.5]);
/// // camera displacement over 40 ms: cMc' = exp(tau v^)
/// let c_m_cn = c_v.exp(0.04);
/// assert!((c_m_cn.theta_u().z - 0.02).abs() < 1e-15);
/// // the logarithm undoes it
/// let back = Twist::log(&c_m_cn);
/// assert!((back.to_vector6() - c_v.to_vector6() * 0.04).norm() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub v: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub w: Vector3<f64>,
}

impl Twist {
    /// A twist from its linear and angular parts.
    pub fn new(v: [f64; 3], w: [f64; 3]) -> Self {
        Self {
            v: Vector3::from(v),
            w: Vector3::from(w),
        }
    }

    /// The zero twist.
    pub fn zero() -> Self {
        Self::default()
    }

    /// From the 6-vector `(vx, vy, vz, wx, wy, wz)`.
    pub fn from_vector6(x: &Vector6<f64>) -> Self {
        Self {
            v: Vector3::new(x[0], x[1], x[2]),
            w: Vector3::new(x[3], x[4], x[5]),
        }
    }

    /// The 6-vector `(vx, vy, vz, wx, wy, wz)`.
    pub fn to_vector6(&self) -> Vector6<f64> {
        Vector6::new(self.v.x, self.v.y, self.v.z, self.w.x, self.w.y, self.w.z)
    }

    /// `Err(NonFinite)` naming the first non-finite component (0..6).
    pub fn check_finite(&self) -> Result<()> {
        check_finite(
            "twist",
            &[self.v.x, self.v.y, self.v.z, self.w.x, self.w.y, self.w.z],
        )
    }

    /// The twist multiplied by a scalar.
    #[must_use]
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            v: self.v * k,
            w: self.w * k,
        }
    }

    /// Saturates the twist by one factor so that its direction is kept:
    /// `k = min(1, v_max/|v_i|, w_max/|w_i|)` over the six components, as ViSP's
    /// `vpRobot::saturateVelocities` does (per-axis limits, one common factor).
    ///
    /// Returns the saturated twist and `k` (1 when nothing saturated). Limits are
    /// in m/s and rad/s; a non-positive or non-finite limit disables its part.
    ///
    /// ```
    /// use vs_geom::Twist;
    /// let (t, k) = Twist::new([2.0, 0.0, 0.0], [0.0, 0.0, 0.1]).saturated(1.0, std::f64::consts::FRAC_PI_2);
    /// assert!((k - 0.5).abs() < 1e-15 && (t.w.z - 0.05).abs() < 1e-15);
    /// ```
    pub fn saturated(&self, v_max: f64, w_max: f64) -> (Self, f64) {
        // min over the components above their limit of limit / |x_i| is the
        // limit over the largest |x_i| of the part
        let factor = |x: &Vector3<f64>, max: f64| {
            let largest = x.x.abs().max(x.y.abs()).max(x.z.abs());
            if max > 0.0 && max.is_finite() && largest > max {
                max / largest
            } else {
                1.0
            }
        };
        let k = factor(&self.v, v_max).min(factor(&self.w, w_max));
        (self.scaled(k), k)
    }

    /// The exponential map: the displacement `exp(dt * v^)` produced by applying
    /// this twist (expressed in the moving frame) for `dt` seconds (`dt` may be
    /// negative: `exp(-x) = exp(x)^-1`).
    ///
    /// For a camera twist `c_v` this is `c_k M c_k+1`; the formula of ViSP's
    /// `vpExponentialMap::direct(v, dt)`:
    /// `R = exp([u]x)`, `t = (sinc(theta) I + msinc(theta) u u^T + mcosc(theta) [u]x) v dt`
    /// with `u = w dt`, `theta = |u|` and the series of [`crate::series`] below
    /// their thresholds.
    ///
    /// Computed with one `sin_cos` of the half angle: the rotation is built
    /// directly as the unit quaternion `(cos(theta/2), sin(theta/2) u/theta)`
    /// (no Rodrigues matrix converted back), and above the series threshold
    /// `sin theta = 2 sin(theta/2) cos(theta/2)`, `1 - cos theta = 2 sin^2(theta/2)`
    /// (free of the cancellation of `1 - cos theta` at small angles). Below
    /// `MCOSC_SERIES_BELOW` (2.5e-4 rad, the per-frame rotations of a
    /// control loop) every function of the angle is its series in `theta^2`
    /// ([`SmallAngle`]): no trigonometric function, no square root. The
    /// quaternion, of norm 1 to a few ulps by construction, is brought to 1 by
    /// one Newton step of `1/|q|` (`q (3 - |q|^2)/2`, no square root or
    /// division). It agrees with the matrix form to rounding (tested against
    /// it).
    #[inline]
    pub fn exp(&self, dt: f64) -> Pose {
        let u = self.w * dt;
        let v_dt = self.v * dt;
        let theta_sq = u.norm_squared();
        // (sinc, mcosc, msinc)(theta), cos(theta/2) and sin(theta/2)/theta
        let (s, mc, ms, ch, k) = if theta_sq < MCOSC_SERIES_BELOW * MCOSC_SERIES_BELOW {
            let full = SmallAngle::from_sq(theta_sq);
            let half = SmallAngle::from_sq(0.25 * theta_sq);
            // sin(theta/2)/theta = sinc(theta/2)/2
            (full.sinc, full.mcosc, full.msinc, half.cos, 0.5 * half.sinc)
        } else {
            let theta = theta_sq.sqrt();
            let (sh, ch) = (0.5 * theta).sin_cos();
            let inv = 1.0 / theta;
            let s = 2.0 * sh * ch * inv;
            (
                s,
                2.0 * sh * sh * inv * inv,
                (1.0 - s) * inv * inv,
                ch,
                sh * inv,
            )
        };
        let t = v_dt * s + u * (u.dot(&v_dt) * ms) + u.cross(&v_dt) * mc;
        let q = Quaternion::new(ch, k * u.x, k * u.y, k * u.z);
        let q = UnitQuaternion::new_unchecked(q * (1.5 - 0.5 * q.norm_squared()));
        Pose::from_parts(t, q)
    }

    /// The logarithm of SE(3): the twist `v` such that `exp(1 * v^) = aMb`, with
    /// the rotation angle in `[0, pi]`.
    ///
    /// `w = theta u(aRb)`, `v = V^-1 t` with
    /// `V^-1 = I - [w]x / 2 + c(theta) [w]x^2`,
    /// `c(theta)` = [`crate::series::l_omega_coeff`].
    pub fn log(a_m_b: &Pose) -> Self {
        let w = a_m_b.theta_u();
        let t = a_m_b.translation();
        let theta = w.norm();
        let c = l_omega_coeff(theta);
        let wx: Matrix3<f64> = w.cross_matrix();
        let v = t - wx * t * 0.5 + wx * (wx * t) * c;
        Self { v, w }
    }

    /// Checks that a frame period is a positive finite number of seconds.
    pub fn check_period(tau: f64) -> Result<()> {
        if tau.is_finite() && tau > 0.0 {
            Ok(())
        } else {
            Err(GeomError::NonFinite {
                what: "frame period (must be finite and > 0)",
                index: 0,
                value: tau,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::series::{mcosc, msinc, sinc};
    use crate::theta_u::rotation_from_theta_u;
    use proptest::prelude::*;

    /// The test oracle: ViSP's `vpExponentialMap::direct` written as ViSP does,
    /// a Rodrigues rotation matrix (converted to a quaternion) and the
    /// coefficients `sinc`, `mcosc`, `msinc` evaluated directly.
    fn exp_visp_form(tw: &Twist, dt: f64) -> Pose {
        let u = tw.w * dt;
        let v_dt = tw.v * dt;
        let theta = u.norm();
        let (s, mc, ms) = (sinc(theta), mcosc(theta), msinc(theta));
        let t = v_dt * s + u * (u.dot(&v_dt) * ms) + u.cross(&v_dt) * mc;
        let r = rotation_from_theta_u(&u);
        Pose::from_parts(t, UnitQuaternion::from_rotation_matrix(&r))
    }

    /// Exactly at the angles where the branches switch, and around them.
    #[test]
    fn exp_equals_visp_form_at_thresholds() {
        use crate::series::SINC_SERIES_BELOW;
        for theta in [
            0.0,
            0.5 * SINC_SERIES_BELOW,
            SINC_SERIES_BELOW,
            2.0 * SINC_SERIES_BELOW,
            0.999 * MCOSC_SERIES_BELOW,
            MCOSC_SERIES_BELOW,
            1.001 * MCOSC_SERIES_BELOW,
            0.1,
            1.0,
            3.0,
            std::f64::consts::PI,
        ] {
            let tw = Twist::new([0.3, -0.2, 0.1], [0.6 * theta, -0.48 * theta, 0.64 * theta]);
            let (dt, dr) = tw.exp(1.0).distance(&exp_visp_form(&tw, 1.0));
            // see `exp_equals_visp_form` for the bounds
            assert!(dt < 1e-12 && dr < 1e-14, "theta = {theta}: {dt} {dr}");
        }
    }

    proptest! {
        /// The half-angle quaternion form equals ViSP's matrix form to rounding,
        /// from tiny angles (series branches) to large ones. Rotation: 1e-14
        /// (a few ulps of angles up to ~2.6 rad). Translation: 1e-12, because the
        /// oracle evaluates `(1 - cos x)/x^2` directly, which just above the
        /// series threshold 2.5e-4 loses `eps/x^2 ~ 3.6e-9` of its relative
        /// precision on a term of size `|v| x ~ 4e-4` (we use `2 sin^2(x/2)/x^2`,
        /// free of cancellation).
        #[test]
        fn exp_equals_visp_form(v in prop::array::uniform3(-1.0..1.0f64), w in prop::array::uniform3(-1.0..1.0f64),
                                scale in prop::sample::select(vec![0.0, 1e-12, 1e-9, 1e-7, 1e-4, 3e-4, 0.01, 0.5, 1.5]),
                                dt in prop::sample::select(vec![1.0, -1.0, 0.04, -0.04])) {
            let tw = Twist::new(v, [w[0] * scale, w[1] * scale, w[2] * scale]);
            let (d_t, d_r) = tw.exp(dt).distance(&exp_visp_form(&tw, dt));
            prop_assert!(d_t < 1e-12 && d_r < 1e-14, "{} {}", d_t, d_r);
        }
    }

    proptest! {
        /// The quaternion of the exponential is unit to rounding (2.5e-16: a
        /// few ulps of 1) on both branches, where the Newton step takes the
        /// place of a normalisation.
        #[test]
        fn exp_quaternion_is_unit(w in prop::array::uniform3(-1.0..1.0f64),
                                  scale in prop::sample::select(vec![0.0, 1e-9, 1e-4, 2.4e-4, 2.6e-4, 0.01, 0.5, 1.5, 3.0])) {
            let tw = Twist::new([0.1, 0.2, 0.3], [w[0] * scale, w[1] * scale, w[2] * scale]);
            let q = tw.exp(1.0).rotation().into_inner();
            prop_assert!((q.norm() - 1.0).abs() < 2.5e-16, "{}", q.norm() - 1.0);
        }
    }

    #[test]
    fn negative_time_is_the_inverse() {
        let tw = Twist::new([0.3, -0.2, 0.1], [0.5, 0.4, -0.7]);
        let id = tw.exp(-0.3) * tw.exp(0.3);
        assert!(id.translation().norm() < 1e-15 && id.theta_u().norm() < 1e-15);
    }

    /// The exponential satisfies d/dt exp(t v^) = exp(t v^) v^ at t = 0:
    /// a first-order check against the point velocity v + w x p (1e-7: central
    /// difference with h = 1e-5 has error ~h^2).
    #[test]
    fn exp_derivative_at_zero() {
        let tw = Twist::new([0.3, -0.2, 0.1], [0.5, 0.4, -0.7]);
        let p = nalgebra::Point3::new(0.2, -0.1, 0.9);
        let h = 1e-5;
        let fd = (tw.exp(h).transform_point(&p) - tw.exp(-h).transform_point(&p)) / (2.0 * h);
        let expected = tw.v + tw.w.cross(&p.coords);
        assert!((fd - expected).norm() < 1e-7);
    }

    /// exp(v) = exp(v/2) * exp(v/2) (one-parameter subgroup): exact motion.
    #[test]
    fn exp_is_a_one_parameter_group() {
        let tw = Twist::new([0.3, -0.2, 0.1], [1.5, 0.4, -0.7]);
        let a = tw.exp(1.0);
        let b = tw.exp(0.5) * tw.exp(0.5);
        let (dt, dr) = a.distance(&b);
        assert!(dt < 1e-15 && dr < 1e-15);
    }

    #[test]
    fn log_exp_round_trip_small_and_large() {
        for &s in &[0.0, 1e-12, 1e-6, 1e-3, 0.5, 2.0, 3.1] {
            let tw = Twist::new([0.3, -0.2, 0.1], [0.6 * s, -0.48 * s, 0.64 * s]);
            let back = Twist::log(&tw.exp(1.0));
            assert!(
                (back.to_vector6() - tw.to_vector6()).norm() < 1e-13,
                "s = {s}"
            );
        }
    }

    #[test]
    fn saturation_keeps_direction() {
        let tw = Twist::new([0.5, -3.0, 0.1], [4.0, 0.0, 0.2]);
        let (s, k) = tw.saturated(1.0, std::f64::consts::FRAC_PI_2);
        assert!(k < 1.0);
        assert!(s.v.y.abs() <= 1.0 + 1e-15 && s.w.x.abs() <= std::f64::consts::FRAC_PI_2 + 1e-15);
        let a = s.to_vector6().normalize();
        let b = tw.to_vector6().normalize();
        assert!((a - b).norm() < 1e-15);
    }

    #[test]
    fn bad_period() {
        assert!(Twist::check_period(0.0).is_err());
        assert!(Twist::check_period(-1.0).is_err());
        assert!(Twist::check_period(f64::NAN).is_err());
        assert!(Twist::check_period(0.04).is_ok());
    }

    proptest! {
        /// log(exp(v)) = v for rotation angles below pi (1e-12: the rotation
        /// round trip through a quaternion and V^-1 with |t| up to ~5 m).
        #[test]
        fn log_exp(v in prop::array::uniform3(-2.0..2.0f64), w in prop::array::uniform3(-1.7..1.7f64)) {
            let tw = Twist::new(v, w);
            prop_assume!(tw.w.norm() < 3.0);
            let back = Twist::log(&tw.exp(1.0));
            prop_assert!((back.to_vector6() - tw.to_vector6()).norm() < 1e-12);
        }

        /// exp(log(M)) = M.
        #[test]
        fn exp_log(x in prop::array::uniform6(-2.0..2.0f64)) {
            let m = Pose::from_vector6(&x).expect("finite");
            let back = Twist::log(&m).exp(1.0);
            let (dt, dr) = m.distance(&back);
            prop_assert!(dt < 1e-12 && dr < 1e-12);
        }
    }
}
