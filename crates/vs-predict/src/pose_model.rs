//! Prediction in the pose, eq (8): the pose model `cMo_m` moved by the camera
//! twist over one frame period.
//!
//! The paper's (8), `x_m <- x_m + tau L_x v`, mixes frames as printed: its `L_x`
//! holds `oRc`, which is the rate of the camera position in the *object* frame,
//! while `x` is said to be the pose of the object in the camera frame. The
//! consistent reading (checked against finite differences of the exact motion in
//! `vs-geom`) integrates the 6-vector of `oMc`:
//!
//! `d/dt (o t_c) = oRc v`, `d/dt theta u(oRc) = L_omega(theta u(cRo)) w`,
//!
//! which is [`PoseIntegrator::Euler`]. [`PoseIntegrator::Exact`] is the exact
//! motion for a twist held constant over the period: the camera is displaced by
//! `c_k M c_k+1 = exp(tau c_v^)`, so `c_k+1 M o = exp(-tau c_v^) c_k M o`.

use crate::error::{PredictError, Result};
use crate::motion::Motion;
use crate::scheme::PoseIntegrator;
use nalgebra::Vector6;
use vs_geom::{Pose, o_m_c_rate};

/// Eq (8): the pose model after one frame period's camera motion (target
/// static).
///
/// - [`PoseIntegrator::Exact`]: `cMo <- c0Mc1^-1 cMo` ([`Motion::move_target`];
///   `exp(-tau c_v^) cMo` for a twist);
/// - [`PoseIntegrator::Euler`]: `x = (o t_c, theta u(oRc))` of `oMc`,
///   `x <- x + [oRc, 0; 0, L_omega(theta u(cRo))] tau c_v`, then
///   `cMo = oMc(x)^-1`, with `tau c_v = log(c0Mc1)` for a displacement.
///
/// The motion is not checked here (see [`Motion::validate`], which
/// [`crate::Estimator::predict`] calls); the only error is a non-finite result
/// of the Euler update.
///
/// ```
/// use vs_geom::{Pose, Twist};
/// use vs_predict::{Motion, PoseIntegrator, integrate_pose};
/// # fn main() -> Result<(), vs_predict::PredictError> {
/// let c_m_o = Pose::from_vector6(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]).unwrap();
/// // the camera moves 0.1 m/s towards the target for 0.5 s
/// let c_v = Twist::new([0.0, 0.0, 0.1], [0.0; 3]);
/// let next = integrate_pose(&c_m_o, &Motion::Twist { c_v, tau: 0.5 }, PoseIntegrator::Exact)?;
/// assert!((next.translation().z - 0.95).abs() < 1e-15);
/// # Ok(()) }
/// ```
pub fn integrate_pose(c_m_o: &Pose, motion: &Motion, integrator: PoseIntegrator) -> Result<Pose> {
    match integrator {
        PoseIntegrator::Exact => Ok(motion.move_target(c_m_o)),
        PoseIntegrator::Euler => {
            let (c_v, tau) = motion.held_twist();
            let rate = o_m_c_rate(c_m_o, &c_v);
            // the 6-vector of oMc: (o t_c, theta u(oRc)), theta u(oRc) = -theta u(cRo)
            let o_t_c = c_m_o
                .inverse_transform_point(&nalgebra::Point3::origin())
                .coords;
            let tu = -c_m_o.theta_u();
            let x = Vector6::new(o_t_c.x, o_t_c.y, o_t_c.z, tu.x, tu.y, tu.z) + rate * tau;
            let o_m_c = Pose::from_vector(&x)
                .map_err(|e| PredictError::geom("pose prediction (8), Euler update", e))?;
            Ok(o_m_c.inverse())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use vs_geom::Twist;

    fn integrate(c_m_o: &Pose, c_v: &Twist, tau: f64, integrator: PoseIntegrator) -> Result<Pose> {
        integrate_pose(c_m_o, &Motion::Twist { c_v: *c_v, tau }, integrator)
    }

    fn pose(x: [f64; 6]) -> Pose {
        Pose::from_vector6(&x).expect("finite")
    }

    proptest! {
        /// One Euler step against the exact motion: both are first-order
        /// consistent, so they differ by O(tau^2). tau = 1e-4, twists up to 1 and
        /// poses of a few metres: the second derivative of the 6-vector is below
        /// ~10, so the difference is below ~5e-8; 1e-6 leaves margin.
        #[test]
        fn euler_step_is_first_order(x in prop::array::uniform6(-1.0..1.0f64),
                                     v in prop::array::uniform6(-1.0..1.0f64)) {
            let c_m_o = pose([x[0], x[1], 1.0 + x[2], x[3], x[4], x[5]]);
            let c_v = Twist::new([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
            let tau = 1e-4;
            let exact = integrate(&c_m_o, &c_v, tau, PoseIntegrator::Exact).expect("ok");
            let euler = integrate(&c_m_o, &c_v, tau, PoseIntegrator::Euler).expect("ok");
            let (dt, dr) = exact.distance(&euler);
            prop_assert!(dt < 1e-6 && dr < 1e-6, "{dt} {dr}");
            // the exact step rotates by exactly tau |w| (a conjugate keeps the
            // angle; 1e-12 is rounding on angles of order 1e-4)
            let (_, mr) = c_m_o.distance(&exact);
            prop_assert!((mr - tau * c_v.w.norm()).abs() < 1e-12);
        }

        /// The exact integrator is the exact motion: the camera moved in a fixed
        /// world frame, wMc <- wMc exp(tau v^), sees the target at
        /// cMo = (wMc)^-1 wMo (1e-13: a handful of compositions of unit-size
        /// poses).
        #[test]
        fn exact_is_the_camera_motion(x in prop::array::uniform6(-1.0..1.0f64),
                                      w in prop::array::uniform6(-1.0..1.0f64),
                                      v in prop::array::uniform6(-2.0..2.0f64)) {
            let c_m_o = pose([x[0], x[1], 1.0 + x[2], x[3], x[4], x[5]]);
            let w_m_c = pose(w);
            let w_m_o = w_m_c * c_m_o;
            let c_v = Twist::new([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
            let tau = 0.04;
            let w_m_c1 = w_m_c * c_v.exp(tau);
            let truth = w_m_c1.inverse() * w_m_o;
            let pred = integrate(&c_m_o, &c_v, tau, PoseIntegrator::Exact).expect("ok");
            let (dt, dr) = truth.distance(&pred);
            prop_assert!(dt < 1e-13 && dr < 1e-13);
        }
    }

    /// The literal (8) (L_x applied to the 6-vector of cMo) moves the pose the
    /// wrong way: our Euler update must not be it.
    #[test]
    fn literal_reading_is_wrong_ours_is_right() {
        let c_m_o = pose([-0.072, -0.035, 1.21, -0.35, 0.34, 0.050]);
        let c_v = Twist::new([0.05, -0.02, 0.1], [0.1, 0.2, -0.3]);
        let tau = 1e-3;
        let exact = integrate(&c_m_o, &c_v, tau, PoseIntegrator::Exact).expect("ok");
        let ours = integrate(&c_m_o, &c_v, tau, PoseIntegrator::Euler).expect("ok");
        let literal = Pose::from_vector(
            &(c_m_o.to_vector6() + vs_geom::l_x_o_m_c(&c_m_o) * c_v.to_vector6() * tau),
        )
        .expect("finite");
        let (dt_ours, _) = exact.distance(&ours);
        let (dt_lit, _) = exact.distance(&literal);
        // ours: O(tau^2) ~ 1e-7; literal: O(tau) ~ 1e-4
        assert!(dt_ours < 1e-6, "{dt_ours}");
        assert!(dt_lit > 1e-5, "{dt_lit}");
    }
}
