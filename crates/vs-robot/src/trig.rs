//! `sin` and `cos` together, branch-free, for the kinematics' hot loop.
//!
//! Forward kinematics evaluates the half angles of up to [`LANES`] joints at
//! once; what this buys over `f64::sin_cos` per joint is the `trig` group of
//! `benches/rig.rs` (and `rig/fk_ur5` against a build on the library's
//! `sin_cos`, in `docs/performance-log.md`).
//!
//! ```
//! use vs_robot::trig::{LANES, sin_cos_lanes};
//! let x: [f64; LANES] = core::array::from_fn(|i| 0.7 * i as f64 - 2.0);
//! let (s, c) = sin_cos_lanes(&x);
//! for i in 0..LANES {
//!     // within 2 ulp of the library (tested bit for bit against the scalar form)
//!     assert!((s[i] - x[i].sin()).abs() < 1e-15 && (c[i] - x[i].cos()).abs() < 1e-15);
//! }
//! ```
//!
//! Cody-Waite reduction by pi/2 (fdlibm's two-part constant, exact products
//! for `|k| < 2^20`) and fdlibm's minimax kernels on `[-pi/4, pi/4]`; the
//! quadrant picks signs and order. Within 2 ulp of `f64::sin_cos` over
//! `|x| <= 1e5` (tested); beyond that, and for non-finite input, the caller
//! uses `f64::sin_cos`. [`sin_cos_lanes`] takes eight arguments without a
//! branch or a call, so that the compiler evaluates them two by two in SIMD
//! registers.

// The constants are fdlibm's, digit for digit as published.
#![allow(clippy::excessive_precision)]

use std::f64::consts::FRAC_2_PI;

const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00; // first 33 bits of pi/2
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11; // pi/2 - PIO2_1
const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52: adding it rounds to an integer

const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `(sin x, cos x)`, one argument: the scalar form of [`sin_cos_lanes`],
/// kept as the reference its tests compare with bit for bit.
#[cfg(test)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if !(x.abs() <= 1e5) {
        return x.sin_cos();
    }
    let k = (x * FRAC_2_PI + ROUND) - ROUND;
    let r = (x - k * PIO2_1) - k * PIO2_1T;
    let z = r * r;
    let s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let c = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let n = (k as i64) & 3;
    let (s, c) = if n & 1 == 0 { (s, c) } else { (c, s) };
    let s = if n & 2 == 0 { s } else { -s };
    let c = if (n + 1) & 2 == 0 { c } else { -c };
    (s, c)
}

/// Lanes of [`sin_cos_lanes`].
pub const LANES: usize = 8;

/// `(sin x_i, cos x_i)` for eight arguments at once, each within
/// `|x_i| <= 1e5` (the caller checks; `f64::sin_cos` handles the rest). The
/// same reduction and kernels as the scalar `sin_cos` (the tests' reference),
/// written without a branch or a
/// float-to-integer conversion (the quadrant is read from the low bits of
/// the rounded `x 2/pi + 1.5 2^52`, the signs are applied to the sign bit)
/// so that the compiler evaluates the lanes two by two in SIMD registers.
/// Bit for bit equal to the scalar `sin_cos` (tested).
#[inline(always)]
pub fn sin_cos_lanes(x: &[f64; LANES]) -> ([f64; LANES], [f64; LANES]) {
    let mut sin = [0.0; LANES];
    let mut cos = [0.0; LANES];
    for i in 0..LANES {
        let x = x[i];
        let kr = x * FRAC_2_PI + ROUND;
        // kr = 1.5 2^52 + k exactly: its low mantissa bits are k mod 4
        let n = kr.to_bits();
        let k = kr - ROUND;
        let r = (x - k * PIO2_1) - k * PIO2_1T;
        let z = r * r;
        let s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
        let c = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
        // odd quadrant: swap (as a bit mask, all ones when odd)
        let swap = (n & 1).wrapping_neg();
        let (sb, cb) = (s.to_bits(), c.to_bits());
        let s_sel = (sb & !swap) | (cb & swap);
        let c_sel = (cb & !swap) | (sb & swap);
        // quadrants 2, 3 negate the sine; 1, 2 the cosine
        let s_neg = (n & 2) << 62;
        let c_neg = (n.wrapping_add(1) & 2) << 62;
        sin[i] = f64::from_bits(s_sel ^ s_neg);
        cos[i] = f64::from_bits(c_sel ^ c_neg);
    }
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    /// Against the library over random angles: 2 ulp relative to the value,
    /// or 2.5e-16 absolute near the zeros (where relative error is
    /// meaningless for an argument carrying its own rounding).
    #[test]
    fn matches_std() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut worst: f64 = 0.0;
        for i in 0..1_000_000 {
            let range = [4.0, 10.0, 1e3, 1e5][i % 4];
            let x: f64 = rng.random_range(-range..range);
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            for (a, b) in [(s, s0), (c, c0)] {
                let ok = ulps(a, b) <= 2.0 || (a - b).abs() <= 2.5e-16;
                assert!(ok, "x = {x}: {a} vs {b}");
                worst = worst.max((a - b).abs());
            }
        }
        assert!(worst < 2.5e-16, "{worst:e}");
    }

    /// The lanes give the scalar function's results bit for bit (signs of
    /// zeros included), over the quadrants and the whole reduced range.
    #[test]
    fn lanes_match_scalar_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for i in 0..100_000 {
            let range = [4.0, 10.0, 1e3, 1e5][i % 4];
            let mut x = [0.0; LANES];
            for v in &mut x {
                *v = rng.random_range(-range..range);
            }
            if i == 0 {
                x = [
                    0.0,
                    -0.0,
                    1e-300,
                    -1e5,
                    1e5,
                    std::f64::consts::PI,
                    -3.0,
                    2.0,
                ];
            }
            let (s, c) = sin_cos_lanes(&x);
            for k in 0..LANES {
                let (s1, c1) = sin_cos(x[k]);
                assert_eq!(s[k].to_bits(), s1.to_bits(), "sin {}", x[k]);
                assert_eq!(c[k].to_bits(), c1.to_bits(), "cos {}", x[k]);
            }
        }
    }

    #[test]
    fn special_values() {
        for x in [
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
            -std::f64::consts::PI,
            1e5,
            1e6,
            1e300,
        ] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!(
                (s - s0).abs() <= 2.5e-16 && (c - c0).abs() <= 2.5e-16,
                "{x}"
            );
        }
        assert!(sin_cos(f64::NAN).0.is_nan());
        assert!(sin_cos(f64::INFINITY).1.is_nan());
    }
}
