//! Fixtures shared by the estimator's integration tests.

// Fixtures are built from constants: a failure is a bug of the test itself.
#![allow(clippy::unwrap_used, dead_code)]

use nalgebra::Point3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use vs_geom::Twist;
use vs_geom::{ImagePoint, Pose, project_points};
use vs_predict::Measurements;

/// The paper's eye-in-hand target: a 10 cm square.
pub fn square() -> Vec<Point3<f64>> {
    vs_testkit::fixtures::square().to_vec()
}

/// The exact features `f_s(cMo)` and depths `f_Z(cMo)` of `pts`.
pub fn project(c_m_o: &Pose, pts: &[Point3<f64>]) -> (Vec<ImagePoint>, Vec<f64>) {
    let mut s = vec![ImagePoint::default(); pts.len()];
    let mut z = vec![0.0; pts.len()];
    project_points(c_m_o, pts, &mut s, &mut z).unwrap();
    (s, z)
}

/// Every point of `pts` measured exactly from `cMo`: the measurements, with
/// the features and depths they come from.
pub fn measured_all(
    c_m_o: &Pose,
    pts: &[Point3<f64>],
) -> (Measurements, Vec<ImagePoint>, Vec<f64>) {
    let (s, z) = project(c_m_o, pts);
    let mut meas = Measurements::new(pts.len());
    assert!(meas.set_all(&s));
    (meas, s, z)
}

/// Overwrites `meas` with every point measured exactly from `cMo`.
pub fn measure(c_m_o: &Pose, pts: &[Point3<f64>], meas: &mut Measurements) {
    let (s, _) = project(c_m_o, pts);
    assert!(meas.set_all(&s));
}

/// A random twist, linear components in (-v, v), angular in (-w, w).
pub fn random_twist(rng: &mut ChaCha8Rng, v: f64, w: f64) -> Twist {
    Twist::new(
        [
            rng.random_range(-v..v),
            rng.random_range(-v..v),
            rng.random_range(-v..v),
        ],
        [
            rng.random_range(-w..w),
            rng.random_range(-w..w),
            rng.random_range(-w..w),
        ],
    )
}

/// A non-planar target of 6 points.
pub fn cloud() -> Vec<Point3<f64>> {
    vec![
        Point3::new(-0.05, -0.05, 0.0),
        Point3::new(0.05, -0.05, 0.02),
        Point3::new(0.05, 0.05, -0.03),
        Point3::new(-0.05, 0.05, 0.01),
        Point3::new(0.0, 0.02, 0.05),
        Point3::new(0.02, -0.01, -0.04),
    ]
}
