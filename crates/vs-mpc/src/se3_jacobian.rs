//! The right Jacobian of the exponential map of SE(3): how the displacement
//! `exp(xi^)` of one horizon step answers a change of its twist.
//!
//! For `xi = (rho, phi)` (translation first, our twist order),
//!
//! `exp((xi + delta)^) = exp(xi^) exp((J_r(xi) delta)^) + O(|delta|^2)`,
//!
//! with `J_r(xi) = J_l(-xi)` and the left Jacobian in closed form (Barfoot and
//! Furgale, "Associating uncertainty with three-dimensional poses for use in
//! estimation problems", IEEE T-RO 2014, eqs (100)-(102)):
//!
//! `J_l = [J(phi), Q(rho, phi); 0, J(phi)]`,
//! `J(phi) = I + a [phi]x + b [phi]x^2`,
//!
//! ```text
//! Q = 1/2 [rho]x + b ([phi][rho] + [rho][phi] + [phi][rho][phi])
//!     + c ([phi]^2[rho] + [rho][phi]^2 - 3 [phi][rho][phi])
//!     + d ([phi][rho][phi]^2 + [phi]^2[rho][phi]),
//! ```
//!
//! `a = (1 - cos t)/t^2`, `b = (t - sin t)/t^3`, `c = (t^2 + 2 cos t - 2)/(2 t^4)`,
//! `d = (2 t - 3 sin t + t cos t)/(2 t^5)`, `t = |phi|` (all `[.]` are `[.]x`).
//! It equals the series `sum_n ad(xi)^n / (n+1)!`, against which it is tested.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Below this angle the coefficients are their Taylor series to `t^6`:
/// the closed forms lose up to `eps / t^5` to cancellation, the series'
/// truncation is below `t^8 / 10!` (3e-15 relative at the threshold 0.1, and
/// the terms it multiplies carry `t^2` to `t^4` more).
const SERIES_BELOW: f64 = 0.1;

/// The coefficients `(a, b, c, d)` of the module's formula at angle `t`.
fn coefficients(t: f64) -> (f64, f64, f64, f64) {
    if t < SERIES_BELOW {
        let t2 = t * t;
        let a = 0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0));
        let b = 1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0));
        let c = 1.0 / 24.0 - t2 / 720.0 * (1.0 - t2 / 56.0 * (1.0 - t2 / 90.0));
        // sum_{k>=2} (-1)^k (k - 1) t^(2k-4) / (2k+1)!
        let d = 1.0 / 120.0 - t2 / 2520.0 + t2 * t2 / 120_960.0 - t2 * t2 * t2 / 9_979_200.0;
        (a, b, c, d)
    } else {
        let (s, co) = t.sin_cos();
        let t2 = t * t;
        (
            (1.0 - co) / t2,
            (t - s) / (t2 * t),
            (t2 + 2.0 * co - 2.0) / (2.0 * t2 * t2),
            (2.0 * t - 3.0 * s + t * co) / (2.0 * t2 * t2 * t),
        )
    }
}

/// The left Jacobian `J_l(xi)` of SE(3) (module docs), `xi = (rho, phi)`.
pub fn left_jacobian(xi: &Vector6<f64>) -> Matrix6<f64> {
    let rho = Vector3::new(xi[0], xi[1], xi[2]);
    let phi = Vector3::new(xi[3], xi[4], xi[5]);
    let (a, b, c, d) = coefficients(phi.norm());
    let px: Matrix3<f64> = phi.cross_matrix();
    let rx: Matrix3<f64> = rho.cross_matrix();
    let px2 = px * px;
    let prp = px * rx * px;
    let j = Matrix3::identity() + px * a + px2 * b;
    let q = rx * 0.5
        + (px * rx + rx * px + prp) * b
        + (px2 * rx + rx * px2 - prp * 3.0) * c
        + (prp * px + px2 * rx * px) * d;
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&j);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&q);
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&j);
    out
}

/// The right Jacobian `J_r(xi) = J_l(-xi)` of SE(3):
/// `exp((xi + delta)^) = exp(xi^) exp((J_r(xi) delta)^)` to first order.
pub fn right_jacobian(xi: &Vector6<f64>) -> Matrix6<f64> {
    left_jacobian(&-xi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use vs_geom::{Pose, Twist};

    /// `ad(xi) = [[phi]x, [rho]x; 0, [phi]x]`.
    fn ad(xi: &Vector6<f64>) -> Matrix6<f64> {
        let rho = Vector3::new(xi[0], xi[1], xi[2]);
        let phi = Vector3::new(xi[3], xi[4], xi[5]);
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&phi.cross_matrix());
        m.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&rho.cross_matrix());
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&phi.cross_matrix());
        m
    }

    /// `sum_{n < 40} ad^n / (n+1)!` (converged to rounding for |xi| < 3).
    fn left_series(xi: &Vector6<f64>) -> Matrix6<f64> {
        let a = ad(xi);
        let mut term = Matrix6::identity();
        let mut sum = Matrix6::identity();
        for n in 1..40 {
            term = term * a / (n as f64 + 1.0);
            sum += term;
        }
        sum
    }

    /// The log of `exp(xi)^-1 exp(xi + delta)`, divided by `h`, is
    /// `J_r(xi) delta` to O(h).
    fn right_fd(xi: &Vector6<f64>, col: usize, h: f64) -> Vector6<f64> {
        let base = Twist::from_vector6(xi).exp(1.0);
        let mut plus = *xi;
        plus[col] += h;
        let mut minus = *xi;
        minus[col] -= h;
        let dp: Pose = base.inv_mul(&Twist::from_vector6(&plus).exp(1.0));
        let dm: Pose = base.inv_mul(&Twist::from_vector6(&minus).exp(1.0));
        (Twist::log(&dp).to_vector6() - Twist::log(&dm).to_vector6()) / (2.0 * h)
    }

    proptest! {
        /// The closed form equals the series on both sides of the series
        /// threshold (1e-13: the series sums 40 products of entries up to ~3).
        #[test]
        fn closed_form_equals_series(rho in prop::array::uniform3(-1.0..1.0f64),
                                     dir in prop::array::uniform3(-1.0..1.0f64),
                                     t in prop::sample::select(vec![0.0, 1e-8, 1e-4, 0.05, 0.0999, 0.1, 0.1001, 0.5, 1.5, 2.8])) {
            let d = Vector3::from(dir);
            prop_assume!(d.norm() > 1e-3);
            let phi = d.normalize() * t;
            let xi = Vector6::new(rho[0], rho[1], rho[2], phi.x, phi.y, phi.z);
            let diff = (left_jacobian(&xi) - left_series(&xi)).abs().max();
            prop_assert!(diff < 1e-13, "t = {t}: {diff}");
        }

        /// Against finite differences of the exponential (central, h = 1e-6:
        /// truncation ~h^2 |xi|, rounding ~eps/h ~ 1e-10; 1e-8 leaves margin).
        #[test]
        fn right_jacobian_is_the_derivative(x in prop::array::uniform6(-1.0..1.0f64)) {
            let xi = Vector6::from_column_slice(&x);
            let jr = right_jacobian(&xi);
            for col in 0..6 {
                let fd = right_fd(&xi, col, 1e-6);
                let err = (fd - jr.column(col)).norm();
                prop_assert!(err < 1e-8, "column {col}: {err}");
            }
        }
    }

    #[test]
    fn identity_at_zero() {
        let j = right_jacobian(&Vector6::zeros());
        assert!((j - Matrix6::identity()).abs().max() < 1e-15);
    }
}
