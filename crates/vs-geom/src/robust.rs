//! M-estimator weights with a scale from the median absolute deviation, as
//! ViSP's `vpRobust`.
//!
//! For residuals `r_i` (i = 1..n) the scale is
//!
//! `med = median(r)`, `sigma = max(1.4826 * median(|r_i - med|), sigma_min)`
//!
//! (1.4826 makes the MAD a consistent estimate of the standard deviation of a
//! normal distribution; `sigma_min` keeps the scale from collapsing once the
//! residuals reach the noise level, ViSP's `m_mad_min`). With `u_i = |r_i - med|`
//! the weights are
//!
//! - Tukey's biweight, `c = 4.6851 sigma`: `w_i = (1 - (u_i / c)^2)^2` for
//!   `u_i <= c`, else 0;
//! - Huber's, `c = 1.2107 sigma`: `w_i = 1` for `u_i <= c`, else `c / u_i`
//!
//! (ViSP's constants). The median is ViSP's lower median, the element of rank
//! `ceil(n / 2) - 1`, selected by `select_nth_unstable` on a scratch copy sized
//! once: computing weights allocates nothing.

use crate::error::{GeomError, Result};

/// The normal-consistency factor of the median absolute deviation.
pub const MAD_TO_SIGMA: f64 = 1.4826;
/// Tukey's constant (95 % efficiency at the normal distribution), times sigma.
pub const TUKEY_C: f64 = 4.6851;
/// Huber's constant as ViSP uses it, times sigma.
pub const HUBER_C: f64 = 1.2107;
/// ViSP's default floor of the scale (`vpRobust::m_mad_min`): 0.0017, about
/// one pixel in normalized coordinates for a focal length of 600 px.
pub const DEFAULT_MIN_SCALE: f64 = 0.0017;

/// The influence function of an M-estimator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MEstimator {
    /// Tukey's biweight: residuals beyond `4.6851 sigma` get weight 0.
    Tukey,
    /// Huber's: weight 1 up to `1.2107 sigma`, then decreasing as `c / u`.
    Huber,
}

impl MEstimator {
    /// The weight of a centred residual `u >= 0` at scale `sigma > 0`.
    pub fn weight(self, u: f64, sigma: f64) -> f64 {
        match self {
            Self::Tukey => {
                let c = TUKEY_C * sigma;
                let q = u / c;
                let q2 = q * q;
                if q2 > 1.0 {
                    0.0
                } else {
                    (1.0 - q2) * (1.0 - q2)
                }
            }
            Self::Huber => {
                let c = HUBER_C * sigma;
                if u > c { c / u } else { 1.0 }
            }
        }
    }
}

/// Scratch for M-estimator weights over up to `capacity` residuals (the model
/// of `vpRobust` with its buffers sized once).
#[derive(Clone, Debug)]
pub struct RobustWeights {
    scratch: Vec<f64>,
    min_scale: f64,
    scale: f64,
}

impl RobustWeights {
    /// Scratch for up to `capacity` residuals, with ViSP's floor of the scale
    /// ([`DEFAULT_MIN_SCALE`]).
    pub fn new(capacity: usize) -> Self {
        Self {
            scratch: vec![0.0; capacity],
            min_scale: DEFAULT_MIN_SCALE,
            scale: 0.0,
        }
    }

    /// Replaces the floor of the scale (positive and finite, in the unit of the
    /// residuals).
    pub fn with_min_scale(mut self, min_scale: f64) -> Result<Self> {
        if !(min_scale.is_finite() && min_scale > 0.0) {
            return Err(GeomError::NonFinite {
                what: "minimum robust scale (must be positive and finite)",
                index: 0,
                value: min_scale,
            });
        }
        self.min_scale = min_scale;
        Ok(self)
    }

    /// The number of residuals the scratch holds.
    pub fn capacity(&self) -> usize {
        self.scratch.len()
    }

    /// The floor of the scale.
    pub fn min_scale(&self) -> f64 {
        self.min_scale
    }

    /// The scale `sigma` of the last call of [`Self::weights`] (0 before).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Writes into `weights` the weights of `residuals` (same length, at most
    /// [`Self::capacity`]) and returns the scale `sigma` (see the module docs).
    /// No allocation.
    ///
    /// # Errors
    ///
    /// An empty input ([`GeomError::EmptyFeatureSet`]), lengths that differ or
    /// exceed the capacity ([`GeomError::DimensionMismatch`]), a non-finite
    /// residual ([`GeomError::NonFinite`]). On error `weights` is unchanged.
    pub fn weights(
        &mut self,
        estimator: MEstimator,
        residuals: &[f64],
        weights: &mut [f64],
    ) -> Result<f64> {
        let n = residuals.len();
        if n == 0 {
            return Err(GeomError::EmptyFeatureSet);
        }
        check_lengths!(n, [("robust weights", weights.len())])?;
        if n > self.scratch.len() {
            return Err(GeomError::DimensionMismatch {
                what: "robust residuals (more than the scratch was sized for)",
                expected: self.scratch.len(),
                got: n,
            });
        }
        crate::error::check_finite("robust residual", residuals)?;
        let k = n.div_ceil(2) - 1;
        let buf = &mut self.scratch[..n];
        buf.copy_from_slice(residuals);
        let med = *buf.select_nth_unstable_by(k, f64::total_cmp).1;
        for v in buf.iter_mut() {
            *v = (*v - med).abs();
        }
        let mad = *buf.select_nth_unstable_by(k, f64::total_cmp).1;
        let sigma = (MAD_TO_SIGMA * mad).max(self.min_scale);
        for (w, r) in weights.iter_mut().zip(residuals) {
            *w = estimator.weight((r - med).abs(), sigma);
        }
        self.scale = sigma;
        Ok(sigma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// ViSP's lower median and MAD on a small example worked by hand:
    /// r = (1, 2, 3, 4, 100): med = 3 (rank ceil(5/2) - 1 = 2), |r - med| =
    /// (2, 1, 0, 1, 97), MAD = 1, sigma = 1.4826; Tukey's c = 6.946: 100 gets 0.
    #[test]
    fn tukey_by_hand() {
        let mut rw = RobustWeights::new(8);
        let r = [1.0, 2.0, 3.0, 4.0, 100.0];
        let mut w = [0.0; 5];
        let sigma = rw.weights(MEstimator::Tukey, &r, &mut w).expect("ok");
        assert!((sigma - 1.4826).abs() < 1e-15);
        let c = TUKEY_C * 1.4826;
        let expect = |u: f64| (1.0 - (u / c) * (u / c)).powi(2);
        for (wi, u) in w.iter().zip([2.0, 1.0, 0.0, 1.0]) {
            assert!((wi - expect(u)).abs() < 1e-15);
        }
        assert_eq!(w[4].to_bits(), 0.0f64.to_bits());
        // the even case takes the lower median: (1, 2, 3, 4) -> 2
        let mut w4 = [0.0; 4];
        rw.weights(MEstimator::Huber, &r[..4], &mut w4).expect("ok");
        // |r - 2| = (1, 0, 1, 2): lower median 1, sigma = 1.4826, c = 1.795;
        // 2 > c: weight c / 2
        let c = HUBER_C * 1.4826;
        assert!((w4[3] - c / 2.0).abs() < 1e-15);
        assert!((w4[0] - 1.0).abs() < 1e-15);
    }

    /// Identical residuals: MAD 0, the scale is the floor and every weight 1.
    #[test]
    fn floor_of_the_scale() {
        let mut rw = RobustWeights::new(4).with_min_scale(0.01).expect("ok");
        let mut w = [0.0; 4];
        let sigma = rw
            .weights(MEstimator::Tukey, &[0.5; 4], &mut w)
            .expect("ok");
        assert!((sigma - 0.01).abs() < 1e-18);
        assert!(w.iter().all(|&x| (x - 1.0).abs() < 1e-15));
        assert!(rw.with_min_scale(0.0).is_err());
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut rw = RobustWeights::new(3);
        let mut w = [7.0; 3];
        assert_eq!(
            rw.weights(MEstimator::Tukey, &[], &mut []),
            Err(GeomError::EmptyFeatureSet)
        );
        assert!(matches!(
            rw.weights(MEstimator::Tukey, &[1.0, f64::NAN, 2.0], &mut w),
            Err(GeomError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            rw.weights(MEstimator::Tukey, &[1.0; 2], &mut w),
            Err(GeomError::DimensionMismatch { .. })
        ));
        let mut w4 = [0.0; 4];
        assert!(matches!(
            rw.weights(MEstimator::Huber, &[1.0; 4], &mut w4),
            Err(GeomError::DimensionMismatch { got: 4, .. })
        ));
        assert!(w.iter().all(|&x| (x - 7.0).abs() < 1e-15));
    }

    proptest! {
        /// Weights lie in [0, 1], do not increase with the centred residual,
        /// and the median residual gets weight 1; gross outliers (beyond
        /// Tukey's c) get 0 with Tukey and c/u with Huber.
        #[test]
        fn weights_are_monotone(r in prop::collection::vec(-1.0..1.0f64, 1..40),
                                out in 10.0..100.0f64) {
            let mut r = r;
            r.push(out);
            let n = r.len();
            let mut rw = RobustWeights::new(n);
            for est in [MEstimator::Tukey, MEstimator::Huber] {
                let mut w = vec![0.0; n];
                let sigma = rw.weights(est, &r, &mut w).expect("ok");
                prop_assert!(sigma >= DEFAULT_MIN_SCALE);
                let mut sorted = r.clone();
                sorted.sort_by(f64::total_cmp);
                let med = sorted[n.div_ceil(2) - 1];
                let mut pairs: Vec<(f64, f64)> =
                    r.iter().map(|x| (x - med).abs()).zip(w.iter().copied()).collect();
                pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
                for p in pairs.windows(2) {
                    prop_assert!(p[1].1 <= p[0].1 + 1e-15);
                }
                prop_assert!(w.iter().all(|&x| (0.0..=1.0).contains(&x)));
                prop_assert!((pairs[0].1 - 1.0).abs() < 1e-12);
                let u = (out - med).abs();
                let wo = w[n - 1];
                match est {
                    MEstimator::Tukey if u > TUKEY_C * sigma => prop_assert!(wo.abs() < 1e-300),
                    MEstimator::Huber if u > HUBER_C * sigma =>
                        prop_assert!((wo - HUBER_C * sigma / u).abs() < 1e-12),
                    _ => {}
                }
            }
        }
    }
}
