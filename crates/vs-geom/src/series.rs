//! Scalar functions of an angle with their small-angle series.
//!
//! The thresholds are those of ViSP 3.5 (`vpMath::sinc`, `vpMath::mcosc`,
//! `vpMath::msinc`), so that the exponential map of [`crate::Twist`] agrees with
//! ViSP's `vpExponentialMap::direct` to rounding error.

/// Below this angle `sin(x)/x` is evaluated by its series (ViSP's threshold).
pub const SINC_SERIES_BELOW: f64 = 1e-8;
/// Below this angle `(1 - cos x)/x^2` and `(1 - sin x/x)/x^2` use their series
/// (ViSP's threshold).
pub const MCOSC_SERIES_BELOW: f64 = 2.5e-4;

/// `sinc(x) = sin(x)/x`, with `sinc(0) = 1`.
///
/// Below [`SINC_SERIES_BELOW`] the series `1 - x^2/6` is used (its first omitted
/// term, `x^4/120`, is below 1e-33 there).
#[inline]
pub fn sinc(x: f64) -> f64 {
    if x.abs() < SINC_SERIES_BELOW {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

/// `(sinc(x), cos(x))` by their series `1 - x^2/6 + x^4/120` and
/// `1 - x^2/2 + x^4/24`, for `|x| <` [`MCOSC_SERIES_BELOW`] (no libm call).
/// There the first omitted terms, `x^6/5040` and `x^6/720`, are below 1e-25,
/// far below the rounding of the leading 1: both values are those of
/// `sin(x)/x` and `cos(x)` to rounding. Larger `|x|` is the caller's error
/// (the series is then simply less accurate).
#[inline]
pub fn sinc_cos_small(x: f64) -> (f64, f64) {
    let x2 = x * x;
    (
        1.0 - x2 * (1.0 / 6.0 - x2 / 120.0),
        1.0 - x2 * (0.5 - x2 / 24.0),
    )
}

/// `mcosc(x) = (1 - cos x)/x^2`, with `mcosc(0) = 1/2`.
///
/// Below [`MCOSC_SERIES_BELOW`] the series `1/2 - x^2/24` is used (omitted term
/// `x^4/720 < 6e-18`, below the rounding of the direct formula there).
#[inline]
pub fn mcosc(x: f64) -> f64 {
    if x.abs() < MCOSC_SERIES_BELOW {
        0.5 - x * x / 24.0
    } else {
        (1.0 - x.cos()) / x / x
    }
}

/// `msinc(x) = (1 - sin(x)/x)/x^2`, with `msinc(0) = 1/6`.
///
/// Below [`MCOSC_SERIES_BELOW`] the series `1/6 - x^2/120` is used.
#[inline]
pub fn msinc(x: f64) -> f64 {
    if x.abs() < MCOSC_SERIES_BELOW {
        1.0 / 6.0 - x * x / 120.0
    } else {
        (1.0 - x.sin() / x) / x / x
    }
}

/// `c(theta) = (1 - sinc(theta) / sinc^2(theta/2)) / theta^2`
/// `= (1 - theta sin(theta) / (2 (1 - cos theta))) / theta^2`, the coefficient of
/// `[theta u]x^2` in `L_omega` (and in the inverse left Jacobian of SO(3), which is
/// the same matrix); `c(0) = 1/12`.
///
/// Below 0.1 rad the series `1/12 + theta^2/720 + theta^4/30240 + theta^6/1209600`
/// is used (first omitted term `theta^8/47900160 < 3e-16`); above, the direct form
/// written with `1 - cos(theta) = 2 sin^2(theta/2)` (no cancellation there), whose
/// remaining cancellation in `1 - ratio` costs about `eps/theta^2 < 3e-14`.
#[inline]
pub fn l_omega_coeff(theta: f64) -> f64 {
    if theta.abs() < 0.1 {
        let t2 = theta * theta;
        1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0 + t2 / 1209600.0))
    } else {
        let h = (0.5 * theta).sin();
        (1.0 - theta * theta.sin() / (4.0 * h * h)) / (theta * theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each function is continuous across its series threshold: the two branches
    /// agree there to the rounding of the direct formula, which loses about
    /// `eps / x^2` (1.8e-9 at x = 2.5e-4 for the cosine form).
    #[test]
    fn branches_meet_at_thresholds() {
        let x = MCOSC_SERIES_BELOW;
        assert!((mcosc(x * (1.0 - 1e-12)) - mcosc(x * (1.0 + 1e-12))).abs() < 5e-9);
        assert!((msinc(x * (1.0 - 1e-12)) - msinc(x * (1.0 + 1e-12))).abs() < 5e-9);
        let x = SINC_SERIES_BELOW;
        assert!((sinc(x * (1.0 - 1e-12)) - sinc(x * (1.0 + 1e-12))).abs() < 1e-15);
        assert!((sinc(0.0) - 1.0).abs() < 1e-16);
        assert!((mcosc(0.0) - 0.5).abs() < 1e-16);
        assert!((msinc(0.0) - 1.0 / 6.0).abs() < 1e-16);
    }

    /// The L_omega coefficient equals its definition with sinc(theta/2), and is
    /// continuous at the series switch (1e-13: the direct form's cancellation
    /// there, eps/theta^2 = 2e-14, with margin).
    #[test]
    fn l_omega_coeff_definition() {
        for &t in &[0.05_f64, 0.2, 0.5, 2.0, 3.1] {
            let h = (t / 2.0).sin() / (t / 2.0);
            let direct = (1.0 - (t.sin() / t) / (h * h)) / (t * t);
            assert!(
                (l_omega_coeff(t) - direct).abs() < 1e-12 * direct.abs().max(1.0),
                "{t}: {} vs {direct}",
                l_omega_coeff(t)
            );
        }
        let a = l_omega_coeff(0.1 * (1.0 - 1e-12));
        let b = l_omega_coeff(0.1 * (1.0 + 1e-12));
        assert!((a - b).abs() < 1e-13);
    }

    /// The small-angle pair equals `sin(x)/x` and `cos(x)` to rounding up to
    /// its threshold (2e-16: a few ulps of values near 1; at the threshold the
    /// omitted terms are below 1e-25).
    #[test]
    fn small_angle_pair_matches_definitions() {
        for &x in &[
            1e-12_f64,
            1e-8,
            1e-6,
            1e-5,
            1e-4,
            2e-4,
            MCOSC_SERIES_BELOW * 0.999,
        ] {
            for x in [x, -x] {
                let (s, c) = sinc_cos_small(x);
                assert!((s - x.sin() / x).abs() < 2e-16, "{x}: {s}");
                assert!((c - x.cos()).abs() < 2e-16, "{x}: {c}");
            }
        }
        // the limits at 0, where sin(x)/x cannot be evaluated
        let (s0, c0) = sinc_cos_small(0.0);
        assert!((s0 - 1.0).abs() < 1e-16 && (c0 - 1.0).abs() < 1e-16);
    }

    /// Away from zero they equal their definitions.
    #[test]
    fn match_definitions() {
        for &x in &[0.3_f64, 1.0, 2.5, 3.1] {
            assert!((sinc(x) - x.sin() / x).abs() < 1e-15);
            assert!((mcosc(x) - (1.0 - x.cos()) / (x * x)).abs() < 1e-15);
            assert!((msinc(x) - (1.0 - x.sin() / x) / (x * x)).abs() < 1e-15);
        }
    }
}
