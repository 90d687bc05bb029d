//! The gain `lambda` of the laws (14)(15): constant, or adaptive as ViSP's
//! `vpAdaptiveGain`.

use crate::error::{ControlError, Result};
use serde::{Deserialize, Serialize};

/// The gain `lambda` (1/s) of the laws (14)(15).
///
/// - `Constant(l)`: `lambda(x) = l`.
/// - `Adaptive { at_zero: l0, at_infinity: linf, slope_at_zero: l0' }`: ViSP's
///   `vpAdaptiveGain`,
///
///   `lambda(x) = (l0 - linf) exp(-l0' x / (l0 - linf)) + linf`,
///
///   so that `lambda(0) = l0`, `lambda(inf) = linf` and `lambda'(0) = -l0'`
///   (`slope_at_zero` is the magnitude of the slope, which is negative: the
///   gain is high near convergence and low far from it).
///
/// The argument `x` is the infinity norm of the (weighted) feature error of the
/// frame, `x = max_i |w_i e_i|` over the rows used by the law, as in ViSP where
/// `vpServo::computeControlLaw` calls `lambda(error)` and `vpAdaptiveGain`
/// evaluates `value(x.infinityNorm())`. Its unit is that of the features
/// (normalized coordinates).
///
/// ```
/// use vs_control::Gain;
/// let g = Gain::Adaptive { at_zero: 4.0, at_infinity: 0.4, slope_at_zero: 30.0 };
/// assert!((g.value(0.0) - 4.0).abs() < 1e-15);
/// assert!((g.value(1e3) - 0.4).abs() < 1e-12);
/// assert!((Gain::Constant(0.5).value(7.0) - 0.5).abs() < 1e-15);
/// ```
///
/// Unknown keys inside `adaptive` (`slope_at_zer = 30.0`) are refused.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Gain {
    /// A constant gain, 1/s (finite, > 0).
    Constant(f64),
    /// ViSP's adaptive gain.
    Adaptive {
        /// `lambda(0)`, 1/s (finite, > 0, >= `at_infinity`).
        at_zero: f64,
        /// `lambda(inf)`, 1/s (finite, > 0).
        at_infinity: f64,
        /// `-lambda'(0)`, 1/s per unit of error (finite, > 0).
        slope_at_zero: f64,
    },
}

impl Default for Gain {
    /// `Constant(0.5)`.
    fn default() -> Self {
        Gain::Constant(0.5)
    }
}

impl Gain {
    /// Checks the domains given in the variants' docs.
    pub fn validate(&self) -> Result<()> {
        let positive = |what: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(ControlError::InvalidParameter {
                    what,
                    value,
                    reason: "must be finite and > 0",
                })
            }
        };
        match *self {
            Gain::Constant(l) => positive("gain (constant)", l),
            Gain::Adaptive {
                at_zero,
                at_infinity,
                slope_at_zero,
            } => {
                positive("gain.at_zero", at_zero)?;
                positive("gain.at_infinity", at_infinity)?;
                positive("gain.slope_at_zero", slope_at_zero)?;
                if at_zero < at_infinity {
                    return Err(ControlError::InvalidParameter {
                        what: "gain.at_zero",
                        value: at_zero,
                        reason: "must be >= gain.at_infinity (the adaptive gain decreases)",
                    });
                }
                Ok(())
            }
        }
    }

    /// `lambda(x)`, 1/s, for an error measure `x >= 0` (see the type's docs).
    ///
    /// An adaptive gain with `at_zero == at_infinity` is the constant
    /// `at_zero` (the exponent's `0/0` is not evaluated).
    #[inline]
    pub fn value(&self, x: f64) -> f64 {
        match *self {
            Gain::Constant(l) => l,
            Gain::Adaptive {
                at_zero,
                at_infinity,
                slope_at_zero,
            } => {
                let a = at_zero - at_infinity;
                if a > 0.0 {
                    a * (-slope_at_zero * x / a).exp() + at_infinity
                } else {
                    at_zero
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const G: Gain = Gain::Adaptive {
        at_zero: 4.0,
        at_infinity: 0.4,
        slope_at_zero: 30.0,
    };

    /// The three values that define the adaptive gain: lambda(0), lambda(inf)
    /// and the slope at 0 by a one-sided difference (h = 1e-7: truncation
    /// h |lambda''(0)| / 2 = h l0'^2 / (2 (l0 - linf)) ~ 1.3e-5, rounding
    /// eps l0 / h ~ 1e-8; tolerance 1e-4 of the slope of 30).
    #[test]
    fn adaptive_matches_its_formula() {
        assert!((G.value(0.0) - 4.0).abs() < 1e-15);
        assert!((G.value(1e6) - 0.4).abs() < 1e-15);
        let h = 1e-7;
        let slope = (G.value(h) - G.value(0.0)) / h;
        assert!((slope + 30.0).abs() < 1e-4 * 30.0, "slope {slope}");
        // an interior point against the formula written out
        let x = 0.05;
        let expected = 3.6 * (-30.0 * x / 3.6_f64).exp() + 0.4;
        assert!((G.value(x) - expected).abs() < 1e-15);
    }

    #[test]
    fn degenerate_adaptive_is_constant() {
        let g = Gain::Adaptive {
            at_zero: 1.0,
            at_infinity: 1.0,
            slope_at_zero: 3.0,
        };
        assert!(g.validate().is_ok());
        assert!((g.value(0.3) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn bad_gains_are_errors() {
        for g in [
            Gain::Constant(0.0),
            Gain::Constant(f64::NAN),
            Gain::Adaptive {
                at_zero: 0.1,
                at_infinity: 0.4,
                slope_at_zero: 1.0,
            },
            Gain::Adaptive {
                at_zero: 1.0,
                at_infinity: 0.4,
                slope_at_zero: -1.0,
            },
        ] {
            assert!(
                matches!(g.validate(), Err(ControlError::InvalidParameter { .. })),
                "{g:?}"
            );
        }
    }

    proptest! {
        /// The adaptive gain decreases from l0 to linf and stays between them.
        #[test]
        fn adaptive_is_monotone_and_bounded(l0 in 0.1..10.0f64, r in 0.01..1.0f64, s in 0.1..100.0f64,
                                            x in 0.0..10.0f64, dx in 1e-6..1.0f64) {
            let g = Gain::Adaptive { at_zero: l0, at_infinity: r * l0, slope_at_zero: s };
            prop_assert!(g.validate().is_ok());
            let (a, b) = (g.value(x), g.value(x + dx));
            prop_assert!(b <= a + 1e-15);
            prop_assert!(a <= l0 + 1e-15 && a >= r * l0 - 1e-15);
        }
    }
}
