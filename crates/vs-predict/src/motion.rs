//! The camera's motion over one frame period, as the prediction takes it.

use crate::error::{PredictError, Result};
use nalgebra::Vector6;
use vs_geom::{Pose, Twist};

/// How the camera moved between two frames: the input of
/// [`crate::Estimator::predict`].
///
/// Either form gives the camera's displacement `c0Mc1` (the camera at the end
/// of the period seen from the camera at its start), the target static:
///
/// - [`Motion::Twist`]: the camera twist `c_v` (camera frame, m/s and rad/s)
///   held over `tau` seconds, `c0Mc1 = exp(tau c_v^)` (what a velocity
///   controller commands, or a free-flying camera applies);
/// - [`Motion::Displacement`]: the measured `c0Mc1` itself (what a robot's
///   joint encoders report through its kinematics, `bMc(q0)^-1 bMc(q1)`), given
///   as it is: no logarithm, scale or exponential by the caller.
///
/// The pose paths move the pose model by it exactly,
/// `cMo <- c0Mc1^-1 cMo` (for a twist, `exp(-tau c_v^) cMo`); the image path
/// (4)(5) and the Euler form of (8) take one Euler step of `tau c_v`, which for
/// a displacement is `log(c0Mc1)`, formed once.
///
/// ```
/// use vs_geom::{Pose, Twist};
/// use vs_predict::Motion;
/// let c_v = Twist::new([0.0, 0.0, 0.1], [0.0, 0.05, 0.0]);
/// let commanded = Motion::Twist { c_v, tau: 0.04 };
/// let measured = Motion::Displacement { c0_m_c1: c_v.exp(0.04) };
/// let (dt, dr) = commanded.c0_m_c1().distance(&measured.c0_m_c1());
/// assert!(dt < 1e-15 && dr < 1e-15);
/// assert!(Motion::Twist { c_v, tau: 0.0 }.validate().is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// A camera twist held over one period.
    Twist {
        /// The camera twist, camera frame (m/s, rad/s).
        c_v: Twist,
        /// The period, seconds (finite, > 0).
        tau: f64,
    },
    /// The camera's measured displacement over the period.
    Displacement {
        /// `c0Mc1`: the camera at the end of the period in the camera frame
        /// at its start.
        c0_m_c1: Pose,
    },
}

impl Motion {
    /// Checks the motion: a finite twist ([`PredictError::NonFinite`] naming the
    /// component, linear then angular) and a finite period `tau > 0`
    /// ([`PredictError::BadPeriod`]), or a finite displacement
    /// ([`PredictError::NonFinite`] naming the component, translation then
    /// quaternion `i j k w`). The one place the period is checked.
    pub fn validate(&self) -> Result<()> {
        match self {
            Self::Twist { c_v, tau } => {
                if !(tau.is_finite() && *tau > 0.0) {
                    return Err(PredictError::BadPeriod { tau: *tau });
                }
                let v6 = c_v.to_vector6();
                match v6.iter().position(|x| !x.is_finite()) {
                    Some(index) => Err(PredictError::NonFinite {
                        what: "camera twist",
                        index,
                        value: v6[index],
                    }),
                    None => Ok(()),
                }
            }
            Self::Displacement { c0_m_c1 } => {
                let t = c0_m_c1.translation();
                let q = c0_m_c1.rotation().into_inner().coords;
                let comps = [t.x, t.y, t.z, q.x, q.y, q.z, q.w];
                match comps.iter().position(|v| !v.is_finite()) {
                    Some(index) => Err(PredictError::NonFinite {
                        what: "camera displacement c0Mc1 (translation, then quaternion i j k w)",
                        index,
                        value: comps[index],
                    }),
                    None => Ok(()),
                }
            }
        }
    }

    /// The displacement `c0Mc1` (`exp(tau c_v^)` for a twist).
    pub fn c0_m_c1(&self) -> Pose {
        match self {
            Self::Twist { c_v, tau } => c_v.exp(*tau),
            Self::Displacement { c0_m_c1 } => *c0_m_c1,
        }
    }

    /// The exact motion of a static target seen from the camera:
    /// `c1Mo = c0Mc1^-1 c0Mo` (`exp(-tau c_v^) c0Mo` for a twist).
    pub fn move_target(&self, c_m_o: &Pose) -> Pose {
        match self {
            Self::Twist { c_v, tau } => c_v.exp(-*tau) * *c_m_o,
            Self::Displacement { c0_m_c1 } => c0_m_c1.inv_mul(c_m_o),
        }
    }

    /// The constant camera twist that, held over `tau` seconds, gives this
    /// motion's displacement `c0Mc1 = exp(tau c_v^)`: `log(c0Mc1) / tau` for a
    /// displacement, and for a twist held over `tau_0` the twist scaled by
    /// `tau_0 / tau` (the twist itself, bit for bit, when `tau` is its
    /// period). The twist a frame's record and velocity noise read.
    ///
    /// `tau` is not checked: a `tau` that is zero or not finite gives a
    /// non-finite twist.
    ///
    /// ```
    /// use vs_geom::Twist;
    /// use vs_predict::Motion;
    /// let c_v = Twist::new([0.0, 0.0, 0.1], [0.0, 0.05, 0.0]);
    /// let measured = Motion::Displacement { c0_m_c1: c_v.exp(0.04) };
    /// let v = measured.twist_over(0.04).to_vector6() - c_v.to_vector6();
    /// assert!(v.norm() < 1e-15);
    /// // over its own period, a twist is itself (bit for bit)
    /// let own = Motion::Twist { c_v, tau: 0.04 }.twist_over(0.04).to_vector6();
    /// assert!(own.iter().zip(c_v.to_vector6().iter()).all(|(a, b)| a.to_bits() == b.to_bits()));
    /// ```
    pub fn twist_over(&self, tau: f64) -> Twist {
        match self {
            Self::Twist { c_v, tau: tau_0 } => c_v.scaled(*tau_0 / tau),
            Self::Displacement { c0_m_c1 } => Twist::log(c0_m_c1).scaled(1.0 / tau),
        }
    }

    /// A constant twist and the time it is held, `(c_v, tau)`, whose product
    /// `tau c_v` is the motion's logarithm: the twist itself, or
    /// `(log(c0Mc1), 1)` for a displacement (the Euler steps read the product
    /// only, so the unit time is exact and costs one multiplication by 1).
    pub(crate) fn held_twist(&self) -> (Twist, f64) {
        match self {
            Self::Twist { c_v, tau } => (*c_v, *tau),
            Self::Displacement { c0_m_c1 } => (Twist::log(c0_m_c1), 1.0),
        }
    }

    /// [`Self::held_twist`] as the 6-vector `(v, w)` the Euler steps read,
    /// with the checks of [`Self::validate`] (the same errors) made on it.
    pub(crate) fn checked_held_twist(&self) -> Result<(Vector6<f64>, f64)> {
        let (c_v, tau) = match self {
            Self::Twist { c_v, tau } => {
                if !(tau.is_finite() && *tau > 0.0) {
                    return Err(PredictError::BadPeriod { tau: *tau });
                }
                (*c_v, *tau)
            }
            Self::Displacement { .. } => {
                self.validate()?;
                self.held_twist()
            }
        };
        let v6 = c_v.to_vector6();
        // `x * 0` is 0 for a finite x and NaN otherwise: one test for the six
        if !v6.iter().fold(0.0, |a, x| a + x * 0.0).is_finite() {
            // a twist names its bad component; a finite displacement whose
            // logarithm is not finite is named as such
            self.validate()?;
            let index = v6.iter().position(|x| !x.is_finite()).unwrap_or(0);
            return Err(PredictError::NonFinite {
                what: "held twist log(c0Mc1)",
                index,
                value: v6[index],
            });
        }
        Ok((v6, tau))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The two forms of one motion agree: the exact target motion and the
        /// held twist's product (1e-12: an exponential and a logarithm of
        /// unit-size motions, each exact to a few ulps).
        #[test]
        fn twist_and_displacement_agree(v in prop::array::uniform6(-1.0..1.0f64), tau in 1e-3..0.5f64,
                                        x in prop::array::uniform6(-0.5..0.5f64)) {
            let c_v = Twist::new([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
            let c_m_o = Pose::from_vector6(&[x[0], x[1], 1.0 + x[2], x[3], x[4], x[5]]).expect("finite");
            let twist = Motion::Twist { c_v, tau };
            let disp = Motion::Displacement { c0_m_c1: c_v.exp(tau) };
            let (dt, dr) = twist.move_target(&c_m_o).distance(&disp.move_target(&c_m_o));
            prop_assert!(dt < 1e-12 && dr < 1e-12);
            let (a, ta) = twist.held_twist();
            let (b, tb) = disp.held_twist();
            prop_assert!((a.to_vector6() * ta - b.to_vector6() * tb).norm() < 1e-12);
        }
    }

    proptest! {
        /// The fused check of the image path gives the held twist's vector and
        /// the error of `validate`, component for component: a finite twist
        /// passes unchanged (compared exactly: a copy), one bad component or
        /// period is refused as `validate` refuses it.
        #[test]
        fn checked_held_twist_is_validate_and_held_twist(v in prop::array::uniform6(-1.0..1.0f64),
                                                         tau in 1e-3..0.5f64, bad in 0..7usize,
                                                         which in 0..3usize) {
            let value = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][which];
            let mut v = v;
            let mut tau = tau;
            if bad < 6 { v[bad] = value } else { tau = [0.0, -tau, value][which] }
            let motion = Motion::Twist { c_v: Twist::new([v[0], v[1], v[2]], [v[3], v[4], v[5]]), tau };
            match (motion.checked_held_twist(), motion.validate()) {
                (Err(a), Err(b)) => prop_assert_eq!(format!("{a}"), format!("{b}")),
                (a, b) => prop_assert!(false, "fused {a:?}, validate {b:?}"),
            }
        }

        /// A finite motion passes: the held twist's vector itself for a twist
        /// (bit for bit: a copy), the logarithm for a displacement.
        #[test]
        fn checked_held_twist_of_a_finite_motion(v in prop::array::uniform6(-1.0..1.0f64), tau in 1e-3..0.5f64) {
            let c_v = Twist::new([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
            for motion in [Motion::Twist { c_v, tau }, Motion::Displacement { c0_m_c1: c_v.exp(tau) }] {
                let (v6, t) = motion.checked_held_twist().expect("finite");
                let (held, t0) = motion.held_twist();
                let same = v6.iter().zip(held.to_vector6().iter()).all(|(a, b)| a.to_bits() == b.to_bits());
                prop_assert!(same && t.to_bits() == t0.to_bits());
            }
        }
    }

    proptest! {
        /// The twist over a period is the held twist rescaled: the twist itself
        /// over its own period (bit for bit), and for a displacement the
        /// logarithm over the period (1e-12: an exponential and a logarithm of
        /// unit-size motions, divided by the period).
        #[test]
        fn twist_over_a_period(v in prop::array::uniform6(-1.0..1.0f64), tau in 1e-3..0.5f64) {
            let c_v = Twist::new([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
            let own = Motion::Twist { c_v, tau }.twist_over(tau).to_vector6();
            prop_assert!(own.iter().zip(c_v.to_vector6().iter()).all(|(a, b)| a.to_bits() == b.to_bits()));
            let disp = Motion::Displacement { c0_m_c1: c_v.exp(tau) }.twist_over(tau);
            prop_assert!((disp.to_vector6() - c_v.to_vector6()).norm() < 1e-12);
            // the same displacement over twice the period: half the twist
            // (1e-15, though exact: tau / 2 tau is 0.5, and halving is exact)
            let half = Motion::Twist { c_v, tau }.twist_over(2.0 * tau);
            prop_assert!((half.to_vector6() * 2.0 - c_v.to_vector6()).norm() < 1e-15);
        }
    }

    #[test]
    fn bad_motions_are_named() {
        let c_v = Twist::new([0.0, f64::NAN, 0.0], [0.0; 3]);
        assert!(matches!(
            Motion::Twist { c_v, tau: 0.04 }.validate(),
            Err(PredictError::NonFinite { index: 1, .. })
        ));
        for tau in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                Motion::Twist {
                    c_v: Twist::zero(),
                    tau
                }
                .validate(),
                Err(PredictError::BadPeriod { .. })
            ));
        }
        let c0_m_c1 = Pose::from_parts(
            nalgebra::Vector3::new(0.0, 0.0, f64::INFINITY),
            nalgebra::UnitQuaternion::identity(),
        );
        assert!(matches!(
            Motion::Displacement { c0_m_c1 }.validate(),
            Err(PredictError::NonFinite { index: 2, .. })
        ));
        assert!(
            Motion::Displacement {
                c0_m_c1: Pose::identity()
            }
            .validate()
            .is_ok()
        );
    }
}
