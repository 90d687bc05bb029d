//! How far the small-angle exponential of SE(3) is from the exact one, and how
//! far ViSP's `vpExponentialMap::direct` is: ViSP replaces `(1 - cos x)/x^2`
//! and `(1 - sin(x)/x)/x^2` by the constants 1/2 and 1/6 below 2.5e-4 rad
//! (`vpMath::mcosc`, `vpMath::msinc`), this crate keeps the next term of each
//! series (`vs_geom::series::SmallAngle`), so the two differ by about
//! `theta^3 |v| / 24`, far above rounding, and this crate is the more exact.

#![allow(clippy::unwrap_used)]

use nalgebra::{Matrix4, Vector3};
use vs_geom::Twist;
use vs_geom::series::MCOSC_SERIES_BELOW;

/// The exact exponential by its matrix Taylor series `sum_k (tau xi^)^k / k!`,
/// a different algorithm with no angle threshold. For `|tau xi^| <= 1` with
/// `|w| < 1e-3` the series is summed to 25 terms (truncation below 1e-25) and
/// is exact to the rounding of its entries (about 1e-16 for entries of size 1).
fn exp_taylor(v: Vector3<f64>, w: Vector3<f64>) -> Matrix4<f64> {
    let mut x = Matrix4::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(&w.cross_matrix());
    x.fixed_view_mut::<3, 1>(0, 3).copy_from(&v);
    let mut term = Matrix4::identity();
    let mut sum = Matrix4::identity();
    for k in 1..25 {
        term = term * x / k as f64;
        sum += term;
    }
    sum
}

/// ViSP 3.5's translation, `dt = (sinc I + msinc u u^T + mcosc [u]x) v`, with
/// its constants below 2.5e-4 rad.
fn visp_translation(v: Vector3<f64>, u: Vector3<f64>) -> Vector3<f64> {
    let theta = u.norm();
    let (s, mc, ms) = if theta < MCOSC_SERIES_BELOW {
        let s = if theta < 1e-8 {
            1.0
        } else {
            theta.sin() / theta
        };
        (s, 0.5, 1.0 / 6.0)
    } else {
        (
            theta.sin() / theta,
            (1.0 - theta.cos()) / (theta * theta),
            (1.0 - theta.sin() / theta) / (theta * theta),
        )
    };
    v * s + u * (u.dot(&v) * ms) + u.cross(&v) * mc
}

/// Below the 2.5e-4 rad switch, with a unit translation: this crate is within
/// 1e-15 of the exact exponential on every entry (it measures 2.2e-16, the
/// rounding of entries of size 1, and ViSP's form 4.1e-13); ViSP's constants leave out
/// `theta^2/24 * theta |v|`, 6.5e-13 at the switch, so the test also asserts
/// ViSP's form is off by more than 1e-13 there: the two do not agree "to
/// rounding".
#[test]
fn small_angle_exponential_is_exact_to_rounding_visp_is_not() {
    let mut ours_worst = 0.0_f64;
    let mut visp_worst = 0.0_f64;
    for (k, theta) in [1e-5_f64, 1e-4, 2e-4, 2.4e-4, 0.999 * MCOSC_SERIES_BELOW]
        .into_iter()
        .enumerate()
    {
        let axis = Vector3::new(0.3, -0.5, 0.8 + 0.1 * k as f64).normalize();
        let u = axis * theta;
        let v = Vector3::new(0.6, 0.7, -0.2 - 0.05 * k as f64).normalize();
        let exact = exp_taylor(v, u);
        let ours = Twist::new([v.x, v.y, v.z], [u.x, u.y, u.z])
            .exp(1.0)
            .to_homogeneous();
        let e_ours = (ours - exact).abs().max();
        let t_visp = visp_translation(v, u);
        let e_visp = (t_visp - exact.fixed_view::<3, 1>(0, 3)).abs().max();
        ours_worst = ours_worst.max(e_ours);
        visp_worst = visp_worst.max(e_visp);
    }
    eprintln!("worst |exp - exact|: ours {ours_worst:.2e}, ViSP's form {visp_worst:.2e}");
    // 1e-15: a few ulps of entries of size 1 (measured 2.2e-16)
    assert!(ours_worst < 1e-15, "ours {ours_worst:e}");
    assert!(visp_worst > 1e-13, "ViSP {visp_worst:e}");
}
