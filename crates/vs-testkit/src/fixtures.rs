//! The fixtures the tests and benches share: the paper's target and poses,
//! its experiment B's window, and deterministic N-point targets.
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
use vs_geom::{CameraIntrinsics, ImagePoint, ImageWindow, Pose, project_points};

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

/// The half-size of the paper's reduced field of view in experiment B,
/// normalized coordinates (the window +-0.12 about the principal point).
pub const B_WINDOW_HALF: f64 = 0.12;

/// The paper's experiment B as the predictive controller's benches and
/// examples set it up: the [`square`], the default intrinsics, the window
/// [`B_WINDOW_HALF`], the desired features at [`X_DESIRED`] and the start
/// [`x_true`].
#[derive(Clone, Debug)]
pub struct PaperB {
    /// The target's points, object frame.
    pub o_points: Vec<Point3<f64>>,
    /// The camera's intrinsics (the defaults: 800 px, 640 x 480).
    pub camera: CameraIntrinsics,
    /// The window +-0.12 normalized, pixels.
    pub window: ImageWindow,
    /// The desired features `s*` at [`X_DESIRED`].
    pub s_star: [ImagePoint; 4],
    /// The initial pose `x(t0)` ([`X_TRUE`]).
    pub c_m_o_start: Pose,
}

/// The paper's experiment B ([`PaperB`]).
///
/// ```
/// let b = vs_testkit::fixtures::paper_b();
/// // s* (the square at 0.5 m) lies inside the +-0.12 window
/// assert!(b.s_star.iter().all(|s| b.window.contains(&b.camera, s)));
/// ```
pub fn paper_b() -> PaperB {
    let o_points = square().to_vec();
    let camera = CameraIntrinsics::default();
    let window = match ImageWindow::centered_normalized(&camera, B_WINDOW_HALF, B_WINDOW_HALF) {
        Ok(w) => w,
        // a valid window of the default intrinsics: unreachable
        Err(e) => panic!("fixture window: {e}"),
    };
    let (mut s_star, mut z_star) = ([ImagePoint::default(); 4], [0.0; 4]);
    if let Err(e) = project_points(&x_desired(), &o_points, &mut s_star, &mut z_star) {
        // the square is 0.5 m in front of the camera: unreachable
        panic!("fixture s*: {e}");
    }
    PaperB {
        o_points,
        camera,
        window,
        s_star,
        c_m_o_start: x_true(),
    }
}
