//! Fixtures shared by the estimator's integration tests.

// Fixtures are built from constants: a failure is a bug of the test itself.
#![allow(clippy::unwrap_used, dead_code)]

use nalgebra::Point3;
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
