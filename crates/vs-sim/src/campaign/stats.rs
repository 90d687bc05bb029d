//! The statistics of the aggregate table: the Wilson score interval of a
//! success rate, quantiles by linear interpolation, and the exact two-sided
//! sign (binomial, p = 1/2) test behind the paired McNemar comparison.

/// The two-sided 95 % standard normal quantile, `Phi^-1(0.975)`.
pub const Z_95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval of a proportion `successes / n` at the normal
/// quantile `z`:
/// `(p + z^2/2n +- z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)`.
/// It stays inside `[0, 1]` and is not degenerate at 0 or n successes (unlike
/// the normal interval). `n = 0` gives the uninformative `[0, 1]`.
pub fn wilson_interval(successes: usize, n: usize, z: f64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let nf = n as f64;
    let p = successes.min(n) as f64 / nf;
    let z2 = z * z;
    let denom = 1.0 + z2 / nf;
    let centre = (p + z2 / (2.0 * nf)) / denom;
    let half = z / denom * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    // the interval contains p exactly in real arithmetic; at 0 or n successes
    // rounding could leave p a few ulps outside, so the bounds are clamped to it
    [
        (centre - half).max(0.0).min(p),
        (centre + half).min(1.0).max(p),
    ]
}

/// The `q` quantile (`q` in `[0, 1]`) of `sorted` (ascending, finite or not),
/// by linear interpolation between order statistics (Hyndman and Fan's type 7,
/// the default of R and numpy): `h = (n - 1) q`,
/// `x[floor h] + (h - floor h) (x[floor h + 1] - x[floor h])`. `None` when
/// empty.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    let frac = h - lo as f64;
    if frac > 0.0 {
        Some(sorted[lo] + frac * (sorted[hi] - sorted[lo]))
    } else {
        Some(sorted[lo])
    }
}

/// Sorts values for [`quantile`]: NaN last (an unbounded error counts as the
/// worst), total order otherwise.
pub fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(|a, b| match (a.is_nan(), b.is_nan()) {
        (true, true) => core::cmp::Ordering::Equal,
        (true, false) => core::cmp::Ordering::Greater,
        (false, true) => core::cmp::Ordering::Less,
        (false, false) => a.total_cmp(b),
    });
    v
}

/// The exact two-sided p-value of `k` successes in `n` fair trials:
/// `min(1, 2 P(X <= min(k, n - k)))`, `X ~ Binomial(n, 1/2)`. With `k` the
/// pairs only the first strategy won and `n` the discordant pairs, this is the
/// exact McNemar test. `n = 0` gives 1. The probabilities are summed in log
/// space (`ln C(n, j) - n ln 2`), exact to rounding for any `n`.
pub fn binomial_two_sided_p(k: usize, n: usize) -> f64 {
    if n == 0 {
        return 1.0;
    }
    let m = k.min(n.saturating_sub(k));
    let ln2 = core::f64::consts::LN_2;
    // ln C(n, j) by the recurrence C(n, j+1) = C(n, j) (n - j) / (j + 1)
    let mut ln_c = 0.0;
    let mut terms = Vec::with_capacity(m + 1);
    for j in 0..=m {
        if j > 0 {
            ln_c += ((n - j + 1) as f64).ln() - (j as f64).ln();
        }
        terms.push(ln_c - n as f64 * ln2);
    }
    let max = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let tail = max.exp() * terms.iter().map(|t| (t - max).exp()).sum::<f64>();
    (2.0 * tail).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn wilson_matches_published_values() {
        // Newcombe (1998), Table I: 81/263 gives 0.2553 to 0.3662 and 15/148
        // gives 0.0624 to 0.1605 (values printed to 4 decimals: tolerance 5e-5).
        let [lo, hi] = wilson_interval(81, 263, Z_95);
        assert!(
            (lo - 0.2553).abs() < 5e-5 && (hi - 0.3662).abs() < 5e-5,
            "{lo} {hi}"
        );
        let [lo, hi] = wilson_interval(15, 148, Z_95);
        assert!(
            (lo - 0.0624).abs() < 5e-5 && (hi - 0.1605).abs() < 5e-5,
            "{lo} {hi}"
        );
        // 0/10: the lower bound is 0, the upper z^2/(n + z^2) = 0.2775
        let [lo, hi] = wilson_interval(0, 10, Z_95);
        assert!(lo.abs() < 1e-15);
        assert!((hi - Z_95 * Z_95 / (10.0 + Z_95 * Z_95)).abs() < 1e-15);
        assert_eq!(wilson_interval(0, 0, Z_95), [0.0, 1.0]);
    }

    #[test]
    fn quantile_type_7() {
        // numpy.quantile([1, 2, 3, 4], [0.5, 0.9]) = [2.5, 3.7]
        let v = [1.0, 2.0, 3.0, 4.0];
        assert!((quantile(&v, 0.5).unwrap_or(f64::NAN) - 2.5).abs() < 1e-15);
        assert!((quantile(&v, 0.9).unwrap_or(f64::NAN) - 3.7).abs() < 1e-15);
        assert_eq!(quantile(&[], 0.5), None);
        let s = sorted(vec![f64::NAN, 3.0, 1.0]);
        assert!((s[0] - 1.0).abs() < 1e-15 && s[2].is_nan());
        // the median of [1, 3, inf-like NaN] is 3: a NaN counts as the worst
        assert!((quantile(&s, 0.5).unwrap_or(f64::NAN) - 3.0).abs() < 1e-15);
    }

    #[test]
    fn binomial_matches_exact_sums() {
        // n = 10, k = 2: 2 (1 + 10 + 45) / 1024 = 0.109375, exact in binary
        // up to the rounding of exp/ln (tolerance 1e-14)
        assert!((binomial_two_sided_p(2, 10) - 112.0 / 1024.0).abs() < 1e-14);
        assert!((binomial_two_sided_p(8, 10) - 112.0 / 1024.0).abs() < 1e-14);
        assert!((binomial_two_sided_p(0, 20) - 2.0 / 1_048_576.0).abs() < 1e-20);
        assert!((binomial_two_sided_p(5, 10) - 1.0).abs() < 1e-15);
        assert!((binomial_two_sided_p(0, 0) - 1.0).abs() < 1e-15);
        // large n does not underflow to 0 or overflow: 0 of 2000 is 2^-1999,
        // below f64's range: the p-value underflows to 0 but is never NaN
        assert!(binomial_two_sided_p(0, 2000).is_finite());
        let p = binomial_two_sided_p(900, 2000);
        // normal approximation: z = (900.5 - 1000) / sqrt(500) = -4.45,
        // 2 Phi(-4.45) = 8.6e-6 (the approximation is good to ~10 %)
        assert!(p > 7e-6 && p < 1e-5, "{p}");
    }

    proptest! {
        #[test]
        fn wilson_contains_the_estimate(n in 1usize..5000, frac in 0.0f64..=1.0) {
            let k = ((n as f64) * frac).round() as usize;
            let [lo, hi] = wilson_interval(k, n, Z_95);
            let p = k as f64 / n as f64;
            prop_assert!(0.0 <= lo && lo <= p + 1e-12 && p <= hi + 1e-12 && hi <= 1.0);
            // symmetric: k successes and n - k failures mirror each other
            let [lo2, hi2] = wilson_interval(n - k, n, Z_95);
            prop_assert!((lo - (1.0 - hi2)).abs() < 1e-12 && (hi - (1.0 - lo2)).abs() < 1e-12);
        }

        #[test]
        fn quantile_is_monotone_and_bounded(mut v in proptest::collection::vec(-1e6f64..1e6, 1..50),
                                            a in 0.0f64..=1.0, b in 0.0f64..=1.0) {
            v = sorted(v);
            let (qa, qb) = (quantile(&v, a.min(b)), quantile(&v, a.max(b)));
            let (qa, qb) = (qa.unwrap_or(f64::NAN), qb.unwrap_or(f64::NAN));
            prop_assert!(qa <= qb);
            prop_assert!(v[0] <= qa && qb <= v[v.len() - 1]);
        }

        #[test]
        fn binomial_p_is_symmetric_and_a_probability(n in 1usize..3000, frac in 0.0f64..=1.0) {
            let k = ((n as f64) * frac).round() as usize;
            let p = binomial_two_sided_p(k, n);
            prop_assert!((0.0..=1.0).contains(&p));
            prop_assert!((p - binomial_two_sided_p(n - k, n)).abs() < 1e-12);
            // further from n/2 is never more probable
            if k > 0 && 2 * k <= n {
                prop_assert!(binomial_two_sided_p(k - 1, n) <= p * (1.0 + 1e-12));
            }
        }
    }
}
