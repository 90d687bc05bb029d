//! Shared helpers of the integration tests.
#![allow(dead_code)]
// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vs_geom::{Pose, Twist};
use vs_robot::Chain;

/// A seeded generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A random configuration inside the position limits ([-pi, pi] where a joint
/// has none).
pub fn random_q(chain: &Chain, rng: &mut ChaCha8Rng) -> Vec<f64> {
    chain
        .position_limits()
        .iter()
        .map(|lim| {
            let (lo, hi) = lim.unwrap_or((-std::f64::consts::PI, std::f64::consts::PI));
            let (lo, hi) = (lo.max(-std::f64::consts::PI), hi.min(std::f64::consts::PI));
            rng.random_range(lo..hi)
        })
        .collect()
}

/// A random twist with components in [-1, 1].
pub fn random_twist(rng: &mut ChaCha8Rng) -> Twist {
    let mut a = [0.0; 6];
    for v in &mut a {
        *v = rng.random_range(-1.0..1.0);
    }
    Twist::new([a[0], a[1], a[2]], [a[3], a[4], a[5]])
}

/// `q + h * dq`.
pub fn step(q: &[f64], dq: &[f64], h: f64) -> Vec<f64> {
    q.iter().zip(dq).map(|(a, b)| a + h * b).collect()
}

/// The 6-vector of `log(a^-1 b)` (the body displacement from a to b).
pub fn body_log(a: &Pose, b: &Pose) -> nalgebra::Vector6<f64> {
    Twist::log(&a.inv_mul(b)).to_vector6()
}

/// The 6-vector of `log(b a^-1)` (the displacement from a to b in the fixed frame).
pub fn spatial_log(a: &Pose, b: &Pose) -> nalgebra::Vector6<f64> {
    Twist::log(&(*b * a.inverse())).to_vector6()
}
