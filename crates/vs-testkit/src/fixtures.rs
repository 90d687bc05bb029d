//! The fixtures the tests and benches share: the paper's target and poses,
//! and deterministic N-point targets.
//!
//! ```
//! use vs_testkit::fixtures;
//! let square = fixtures::square();
//! let c_m_o = fixtures::x_true();
//! // the square is in front of the camera at the paper's initial pose
//! assert!(square.iter().all(|p| c_m_o.transform_point(p).z > 1.0));
//! assert_eq!(fixtures::target(64).len(), 64);
//! assert_eq!(fixtures::target(4), square.to_vec());
//! ```

use nalgebra::Point3;
use vs_geom::Pose;

/// The paper's eye-in-hand target: a 10 cm square in the plane `oZ = 0`,
/// object frame, metres.
pub fn square() -> [Point3<f64>; 4] {
    [
        Point3::new(-0.05, -0.05, 0.0),
        Point3::new(0.05, -0.05, 0.0),
        Point3::new(0.05, 0.05, 0.0),
        Point3::new(-0.05, 0.05, 0.0),
    ]
}

/// The paper's true initial pose `x(t0)` as the 6-vector of `cMo`
/// (translation in metres, then theta-u in radians).
pub const X_TRUE: [f64; 6] = [-0.072, -0.035, 1.21, -0.35, 0.34, 0.050];

/// The paper's wrong initial model `x_m(t0)` (6-vector of `cMo_m`).
pub const X_WRONG: [f64; 6] = [0.0, 0.0, 2.0, 0.0, 0.0, 0.79];

/// The paper's desired pose: target centred, parallel to the image plane,
/// `Z* = 0.5 m` (6-vector of `cMo*`).
pub const X_DESIRED: [f64; 6] = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0];

/// The pose of a finite 6-vector.
fn pose(x: &[f64; 6]) -> Pose {
    match Pose::from_vector6(x) {
        Ok(p) => p,
        // the constants above are finite: unreachable
        Err(e) => panic!("fixture pose {x:?}: {e}"),
    }
}

/// `cMo` at the paper's true initial pose ([`X_TRUE`]).
pub fn x_true() -> Pose {
    pose(&X_TRUE)
}

/// `cMo_m` at the paper's wrong initial model ([`X_WRONG`]).
pub fn x_wrong() -> Pose {
    pose(&X_WRONG)
}

/// `cMo*` at the paper's desired pose ([`X_DESIRED`]).
pub fn x_desired() -> Pose {
    pose(&X_DESIRED)
}

/// A deterministic target of `n` points: for `n = 4` the paper's
/// [`square`], otherwise a non-planar cloud in a 0.3 x 0.3 x 0.1 m box
/// centred on the object origin (a fixed linear congruential sequence
/// seeded by `n`: reproducible without a random-number crate).
pub fn target(n: usize) -> Vec<Point3<f64>> {
    if n == 4 {
        return square().to_vec();
    }
    let mut state = 0x2545_f491_4f6c_dd1d_u64 ^ n as u64;
    let mut next = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    (0..n)
        .map(|_| Point3::new(0.3 * next(), 0.3 * next(), 0.1 * next()))
        .collect()
}

/// The poses of the per-frame benches and of the zero-allocation test: the
/// truth `cMo`, a model 1 cm / 0.02 rad off it, and the desired `cMo*`, for
/// a [`target`] about 1 m in front of the camera.
pub fn frame_poses() -> (Pose, Pose, Pose) {
    (
        pose(&[0.01, -0.02, 1.0, 0.1, -0.1, 0.05]),
        pose(&[0.02, -0.02, 1.0, 0.1, -0.08, 0.05]),
        pose(&[0.0, 0.0, 0.8, 0.0, 0.0, 0.0]),
    )
}
