//! Scalar functions of an angle with their small-angle series.
//!
//! The thresholds are those of ViSP 3.5 (`vpMath::sinc`, `vpMath::mcosc`,
//! `vpMath::msinc`), but not the values below them: ViSP returns the
//! constants 1/2 and 1/6 for `mcosc` and `msinc` below 2.5e-4 rad, this module
//! keeps the next term of each series (`- x^2/24`, `- x^2/120`). So the
//! exponential map of [`crate::Twist`] does not agree with ViSP's
//! `vpExponentialMap::direct` to rounding there: it is within 2.2e-16 of the
//! exact exponential (measured, unit translation), ViSP's form 4.1e-13 off
//! just below the switch (its omitted terms are about `theta^3 |v| / 24`)
//! (`tests/exp_accuracy.rs` measures both against a Taylor-series
//! exponential). Above the thresholds both evaluate the same closed forms.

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

/// The functions of a small angle `x` that the exponential map needs, from
/// `x^2` alone (every one is even in `x`: no square root is taken), for
/// `|x| <` [`MCOSC_SERIES_BELOW`] (no libm call):
///
/// - `sinc(x) = 1 - x^2/6 + x^4/120` and `cos(x) = 1 - x^2/2 + x^4/24`: the
///   first omitted terms, `x^6/5040` and `x^6/720`, are below 1e-25, far below
///   the rounding of the leading 1, so both are `sin(x)/x` and `cos(x)` to
///   rounding;
/// - `mcosc(x) = 1/2 - x^2/24` and `msinc(x) = 1/6 - x^2/120` (ViSP stops at
///   the constants 1/2 and 1/6; the omitted terms here, `x^4/720 < 6e-18` and
///   `x^4/5040`, are below rounding).
///
/// Larger `|x|` is the caller's error (the series is then simply less
/// accurate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmallAngle {
    /// `sin(x)/x`.
    pub sinc: f64,
    /// `cos(x)`.
    pub cos: f64,
    /// `(1 - cos x)/x^2`.
    pub mcosc: f64,
    /// `(1 - sin(x)/x)/x^2`.
    pub msinc: f64,
}

impl SmallAngle {
    /// The series at `x^2 = x2`.
    #[inline]
    pub fn from_sq(x2: f64) -> Self {
        Self {
            sinc: 1.0 - x2 * (1.0 / 6.0 - x2 / 120.0),
            cos: 1.0 - x2 * (0.5 - x2 / 24.0),
            mcosc: 0.5 - x2 / 24.0,
            msinc: 1.0 / 6.0 - x2 / 120.0,
        }
    }
}

/// `mcosc(x) = (1 - cos x)/x^2`, with `mcosc(0) = 1/2`.
///
/// Below [`MCOSC_SERIES_BELOW`] the series `1/2 - x^2/24` is used (omitted term
/// `x^4/720 < 6e-18`, below the rounding of the direct formula there).
#[inline]
pub fn mcosc(x: f64) -> f64 {
    if x.abs() < MCOSC_SERIES_BELOW {
        SmallAngle::from_sq(x * x).mcosc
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
        SmallAngle::from_sq(x * x).msinc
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

    /// The small-angle `sinc` and `cos` equal `sin(x)/x` and `cos(x)` to
    /// rounding up to the threshold (2e-16: a few ulps of values near 1; at
    /// the threshold the omitted terms are below 1e-25); `mcosc` and `msinc`
    /// equal their definitions evaluated in long form (the direct formulas
    /// lose `eps/x^2` to cancellation, so the reference is the next terms of
    /// the series: `x^4/720` and `x^4/5040`, 1e-16 relative covers them).
    #[test]
    fn small_angle_matches_definitions() {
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
                let a = SmallAngle::from_sq(x * x);
                assert!((a.sinc - x.sin() / x).abs() < 2e-16, "{x}: {}", a.sinc);
                assert!((a.cos - x.cos()).abs() < 2e-16, "{x}: {}", a.cos);
                let x2 = x * x;
                let mcosc = 0.5 - x2 / 24.0 + x2 * x2 / 720.0;
                let msinc = 1.0 / 6.0 - x2 / 120.0 + x2 * x2 / 5040.0;
                assert!((a.mcosc - mcosc).abs() < 1e-16 * mcosc, "{x}: {}", a.mcosc);
                assert!((a.msinc - msinc).abs() < 1e-16 * msinc, "{x}: {}", a.msinc);
            }
        }
        // the limits at 0, where sin(x)/x cannot be evaluated
        let a = SmallAngle::from_sq(0.0);
        assert!((a.sinc - 1.0).abs() < 1e-16 && (a.cos - 1.0).abs() < 1e-16);
        assert!((a.mcosc - 0.5).abs() < 1e-16 && (a.msinc - 1.0 / 6.0).abs() < 1e-16);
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
