//! The visibility weight of the `Weight` policy.
//!
//! After N. Garcia-Aracil, E. Malis, R. Aracil-Santonja, C. Perez-Vidal,
//! "Continuous visual servoing despite the changes of visibility in image
//! features", IEEE Trans. on Robotics 21(6), 2005, pp. 1214-1220
//! (doi:10.1109/TRO.2005.855995), the paper's reference [18]: each feature gets
//! a weight `w_i` in `[0, 1]` that is 1 well inside the image and falls smoothly
//! to 0 at the border, and the law is `v = -lambda (W L)^+ W e`, so that a
//! feature leaving the image fades out of the law instead of being cut.

use vs_geom::{CameraIntrinsics, ImagePoint, ImageWindow};

/// The weight of a feature at `s`, from its pixel distance `d` to the nearest
/// border of `window` (the L-infinity distance of
/// [`ImageWindow::border_distance`], positive inside):
///
/// `w = 0` for `d <= 0`, `w = 1` for `d >= b`, and in between the cubic
/// `w = 3 t^2 - 2 t^3`, `t = d / b`, with `b` = `border` pixels.
///
/// `w` is C1 in the feature's position: the cubic meets 0 and 1 with zero slope,
/// and its largest slope is `1.5 / b` per pixel. (The 2005 paper builds its
/// weights from a smooth function of the same kind; the cubic is our choice.)
///
/// ```
/// use vs_control::visibility_weight;
/// use vs_geom::{CameraIntrinsics, ImagePoint};
/// let cam = CameraIntrinsics::default(); // 640 x 480, px = 800, centre (320, 240)
/// let w = cam.full_window();
/// assert!((visibility_weight(&w, &cam, 20.0, &ImagePoint::new(0.0, 0.0)) - 1.0).abs() < 1e-15);
/// // 10 px from the right border (u = 630): half way through the band
/// let s = ImagePoint::new(310.0 / 800.0, 0.0);
/// assert!((visibility_weight(&w, &cam, 20.0, &s) - 0.5).abs() < 1e-12);
/// assert!(visibility_weight(&w, &cam, 20.0, &ImagePoint::new(0.5, 0.0)) < 1e-300);
/// ```
#[inline]
pub fn visibility_weight(
    window: &ImageWindow,
    camera: &CameraIntrinsics,
    border: f64,
    s: &ImagePoint,
) -> f64 {
    let d = window.border_distance(&camera.to_pixel(s));
    if !(d > 0.0) {
        0.0
    } else if d >= border {
        1.0
    } else {
        let t = d / border;
        t * t * (3.0 - 2.0 * t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// C1 at both ends of the band by one-sided differences: the slope inside
    /// the band tends to 0 at d = 0 and d = b (h = 1e-6 px: the slope of the
    /// cubic at distance h from an end is 6 h / b^2 ~ 1.5e-8; tolerance 1e-6).
    #[test]
    fn weight_is_c1_at_both_ends() {
        let cam = CameraIntrinsics::default();
        let win = cam.full_window();
        let b = 20.0;
        let at =
            |d: f64| visibility_weight(&win, &cam, b, &ImagePoint::new((320.0 - d) / 800.0, 0.0));
        let h = 1e-6;
        for d0 in [0.0, b] {
            let left = (at(d0) - at(d0 - h)) / h;
            let right = (at(d0 + h) - at(d0)) / h;
            assert!(
                left.abs() < 1e-6 && right.abs() < 1e-6,
                "d0 {d0}: {left} {right}"
            );
        }
        // largest slope 1.5 / b at mid-band
        let mid = (at(b / 2.0 + h) - at(b / 2.0 - h)) / (2.0 * h);
        assert!((mid - 1.5 / b).abs() < 1e-6);
    }

    proptest! {
        /// The weight is in [0, 1] and Lipschitz with constant 1.5 / b in the
        /// pixel position (border distance is 1-Lipschitz in u and v).
        #[test]
        fn bounded_and_lipschitz(x in -0.5..0.5f64, y in -0.4..0.4f64,
                                 dx in -0.01..0.01f64, dy in -0.01..0.01f64, b in 1.0..50.0f64) {
            let cam = CameraIntrinsics::default();
            let win = cam.full_window();
            let w0 = visibility_weight(&win, &cam, b, &ImagePoint::new(x, y));
            let w1 = visibility_weight(&win, &cam, b, &ImagePoint::new(x + dx, y + dy));
            prop_assert!((0.0..=1.0).contains(&w0));
            let dpx = 800.0 * dx.abs().max(dy.abs());
            prop_assert!((w1 - w0).abs() <= 1.5 / b * dpx + 1e-12);
        }
    }
}
