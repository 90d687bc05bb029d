//! Prediction in the image, eqs (4)(5): Euler steps of a feature and its depth.

use crate::workspace::Projection;
use nalgebra::Vector6;
use vs_geom::ImagePoint;
use vs_geom::kernels::{Xyz, XyzMut};

/// Eqs (4)(5) of the paper for one feature: one Euler step of length `tau` of
/// the feature `s` and its depth `Z` under the camera twist `c_v` (camera frame,
/// target static),
///
/// `s <- s + tau L_s(s, Z) c_v`, `Z <- Z + tau L_Z(s, Z) c_v`,
///
/// with `L_s` of eq (3) and `L_Z` of eq (7). No pose and no 3D model are
/// involved; the error is first order in `tau` (it vanishes only for constant
/// feature rates). Nothing is checked here: see [`crate::Estimator::predict`].
///
/// ```
/// use nalgebra::Vector6;
/// use vs_geom::ImagePoint;
/// use vs_predict::image_step;
/// // the camera moves towards the point at 0.1 m/s for 10 ms
/// let c_v = Vector6::new(0.0, 0.0, 0.1, 0.0, 0.0, 0.0);
/// let (s, z) = image_step(&ImagePoint::new(0.1, 0.0), 1.0, &c_v, 0.01);
/// assert!((z - 0.999).abs() < 1e-15 && (s.x - 0.1001).abs() < 1e-15);
/// ```
#[inline]
pub fn image_step(s: &ImagePoint, z: f64, c_v: &Vector6<f64>, tau: f64) -> (ImagePoint, f64) {
    // tau L_s c_v and tau L_Z c_v written out (eqs (3)(7)), with tau folded
    // into the twist and one division
    let (vx, vy, vz) = (tau * c_v[0], tau * c_v[1], tau * c_v[2]);
    let (wx, wy, wz) = (tau * c_v[3], tau * c_v[4], tau * c_v[5]);
    let (x, y) = (s.x, s.y);
    let iz = 1.0 / z;
    let xy = x * y;
    let dx = (x * vz - vx) * iz + xy * wx - (1.0 + x * x) * wy + y * wz;
    let dy = (y * vz - vy) * iz + (1.0 + y * y) * wx - xy * wy - x * wz;
    let dz = -vz + z * (x * wy - y * wx);
    (ImagePoint::new(x + dx, y + dy), z + dz)
}

/// Below this many features, (4)(5) is a plain loop: for a few points the
/// vectorised kernel's call and lane reductions outweigh the points
/// (measured in docs/performance-log.md).
const KERNEL_FROM: usize = 8;

/// Eqs (4)(5) over all features: `out` receives one Euler step of every
/// `(x_i, y_i, z_i)` (`crate::fused::euler_step`, vectorised, from
/// `KERNEL_FROM` features; [`image_step`] in a loop below). Returns the index
/// of the first feature whose predicted depth is not above `min_depth` or
/// whose prediction is not finite (searched only when the step's check fails).
pub(crate) fn image_step_all(
    x: &[f64],
    y: &[f64],
    z: &[f64],
    out: &mut Projection,
    c_v: &Vector6<f64>,
    tau: f64,
    min_depth: f64,
) -> Result<(), usize> {
    let n = x.len().min(y.len()).min(z.len()).min(out.x.len());
    let (ox, oy, oz) = (&mut out.x[..n], &mut out.y[..n], &mut out.z[..n]);
    let ok = if n < KERNEL_FROM {
        let mut ok = true;
        for i in 0..n {
            let (s, zi) = image_step(&ImagePoint::new(x[i], y[i]), z[i], c_v, tau);
            (ox[i], oy[i], oz[i]) = (s.x, s.y, zi);
            // without a branch (`&`, not `&&`)
            ok &= (zi > min_depth) & zi.is_finite() & s.x.is_finite() & s.y.is_finite();
        }
        ok
    } else {
        let features = Xyz::truncated([&x[..n], &y[..n], &z[..n]]);
        let out = XyzMut::truncated([ox, oy, oz]);
        crate::fused::euler_step(features, &(*c_v).into(), tau, out, min_depth) == Ok(true)
    };
    if ok {
        return Ok(());
    }
    let bad = (0..n).find(|&i| {
        !(oz[i] > min_depth && oz[i].is_finite() && ox[i].is_finite() && oy[i].is_finite())
    });
    Err(bad.unwrap_or(0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;
    use proptest::prelude::*;
    use vs_geom::{Pose, Twist, project_point};

    proptest! {
        /// One step against the exact motion: the error of an Euler step is
        /// O(tau^2). With tau = 1e-4, |v| <= 0.5 and Z >= 0.5 the second
        /// derivative of (s, Z) is below ~20, so the error is below 20 tau^2 / 2
        /// = 1e-7; 1e-6 leaves margin.
        #[test]
        fn one_step_matches_exact_motion_to_second_order(
            x in prop::array::uniform6(-0.4..0.4f64), p in prop::array::uniform3(-0.1..0.1f64),
            v in prop::array::uniform6(-0.5..0.5f64)) {
            let c_m_o = Pose::from_vector6(&[x[0] * 0.2, x[1] * 0.2, 1.0 + x[2], x[3], x[4], x[5]]).expect("finite");
            let o_p = Point3::new(p[0], p[1], p[2]);
            let c_v = Twist::new([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
            let tau = 1e-4;
            let (s0, z0) = project_point(&c_m_o, &o_p, 0).expect("in front");
            let (s1, z1) = project_point(&(c_v.exp(tau).inverse() * c_m_o), &o_p, 0).expect("in front");
            let (sp, zp) = image_step(&s0, z0, &c_v.to_vector6(), tau);
            prop_assert!((sp.x - s1.x).abs() < 1e-6 && (sp.y - s1.y).abs() < 1e-6);
            prop_assert!((zp - z1).abs() < 1e-6);
            // and the step is not the identity: the rate is right to first order
            // (the O(tau) motion is recovered to O(tau^2) relative).
            let moved = ((s1.x - s0.x).powi(2) + (s1.y - s0.y).powi(2) + (z1 - z0).powi(2)).sqrt();
            let pred = ((sp.x - s0.x).powi(2) + (sp.y - s0.y).powi(2) + (zp - z0).powi(2)).sqrt();
            prop_assert!((moved - pred).abs() <= 1e-6 + 1e-3 * moved);
        }
    }

    proptest! {
        /// The written-out step equals `s + tau L_s c_v`, `Z + tau L_Z c_v`
        /// with vs-geom's matrices (3)(7) (1e-14: the same products summed in
        /// another order, on values of order 1).
        #[test]
        fn equals_the_interaction_matrices(x in -0.5..0.5f64, y in -0.5..0.5f64, z in 0.2..3.0f64,
                                           v in prop::array::uniform6(-1.0..1.0f64), tau in 1e-4..0.1f64) {
            let c_v = Vector6::from_column_slice(&v);
            let s = ImagePoint::new(x, y);
            let ds = vs_geom::point_interaction(&s, z) * c_v * tau;
            let dz = vs_geom::depth_interaction(&s, z) * c_v * tau;
            let (sp, zp) = image_step(&s, z, &c_v, tau);
            prop_assert!((sp.x - (x + ds[0])).abs() < 1e-14 && (sp.y - (y + ds[1])).abs() < 1e-14);
            prop_assert!((zp - (z + dz[0])).abs() < 1e-14);
        }
    }

    #[test]
    fn all_features_reports_the_depth_crossing() {
        let (x, y, z) = ([0.0, 0.0], [0.0, 0.0], [1.0, 0.001]);
        let mut out = Projection::new(2);
        // moving 0.1 m/s forward for 0.1 s crosses the second point
        let c_v = Vector6::new(0.0, 0.0, 0.1, 0.0, 0.0, 0.0);
        assert_eq!(
            image_step_all(&x, &y, &z, &mut out, &c_v, 0.1, 1e-6),
            Err(1)
        );
        let c_v = Vector6::new(0.0, 0.0, -0.1, 0.0, 0.0, 0.0);
        assert_eq!(
            image_step_all(&x, &y, &z, &mut out, &c_v, 0.1, 1e-6),
            Ok(())
        );
        assert!((out.z[1] - 0.011).abs() < 1e-15);
        // a NaN anywhere is found, at its index
        let y = [0.0, f64::NAN];
        assert_eq!(
            image_step_all(&x, &y, &z, &mut out, &c_v, 0.1, 1e-6),
            Err(1)
        );
    }

    proptest! {
        /// The array form is `image_step` applied to every feature (1e-15:
        /// the same terms, fused multiply-adds in the vectorised form, on
        /// values of order 1).
        #[test]
        fn all_features_equal_one_by_one(pts in prop::collection::vec((-0.5..0.5f64, -0.5..0.5f64, 0.5..3.0f64), 0..20),
                                         v in prop::array::uniform6(-1.0..1.0f64)) {
            let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
            let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
            let z: Vec<f64> = pts.iter().map(|p| p.2).collect();
            let c_v = Vector6::from_column_slice(&v);
            let mut out = Projection::new(pts.len());
            prop_assert_eq!(image_step_all(&x, &y, &z, &mut out, &c_v, 1e-3, 1e-6), Ok(()));
            for i in 0..pts.len() {
                let (s, zi) = image_step(&ImagePoint::new(x[i], y[i]), z[i], &c_v, 1e-3);
                prop_assert!((out.x[i] - s.x).abs() <= 1e-15 && (out.y[i] - s.y).abs() <= 1e-15);
                prop_assert!((out.z[i] - zi).abs() <= 1e-15);
            }
        }
    }
}
