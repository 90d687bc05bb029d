//! The pose filter's per-frame steps allocate nothing once the filter and
//! its data are built: a counting global allocator watches `update` and
//! `predict` over many frames with random visibility (0 to 64 points, some
//! gated), both motion forms, and the known-directions report.

#![allow(clippy::unwrap_used)]

use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vs_geom::{ImagePoint, Pose, Twist};
use vs_predict::{FilterConfig, Measurements, Motion, PoseFilter};

#[global_allocator]
static GLOBAL: vs_testkit::CountingAllocator = vs_testkit::CountingAllocator;

#[test]
fn filter_steps_do_not_allocate() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let n = 64;
    let pts: Vec<Point3<f64>> = (0..n)
        .map(|_| {
            Point3::new(
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.03..0.03),
            )
        })
        .collect();
    let filter = PoseFilter::new(pts.clone(), FilterConfig::default()).unwrap();
    let mut truth = Pose::from_vector6(&[0.01, -0.02, 1.0, 0.1, -0.1, 0.05]).unwrap();
    let model = Pose::from_vector6(&[0.03, 0.0, 1.1, 0.12, -0.05, 0.1]).unwrap();
    let mut data = filter.data(&model).unwrap();
    let mut meas = Measurements::new(n);
    let c_v = Twist::new([0.02, -0.01, 0.01], [0.01, 0.02, -0.01]);
    let guard = vs_testkit::track();
    let mut known = 0;
    for frame in 0..300 {
        meas.hide_all();
        for (i, p) in pts.iter().enumerate() {
            if rng.random_bool(0.3) {
                let c_p = truth.transform_point(p);
                // one in twenty a gross outlier, for the gate
                let off = if rng.random_bool(0.05) { 0.2 } else { 0.0 };
                meas.set(i, ImagePoint::new(c_p.x / c_p.z + off, c_p.y / c_p.z));
            }
        }
        filter.update(&mut data, &meas).unwrap();
        known += data.known_directions(&filter);
        let motion = if frame % 2 == 0 {
            Motion::Twist { c_v, tau: 0.04 }
        } else {
            Motion::Displacement {
                c0_m_c1: c_v.exp(0.04),
            }
        };
        filter.predict(&mut data, &motion).unwrap();
        truth = c_v.exp(-0.04) * truth;
    }
    assert_eq!(
        guard.count(),
        0,
        "allocations in the filter's per-frame steps"
    );
    assert!(known > 0);
    let (dt, dr) = data.c_m_o().distance(&truth);
    assert!(dt < 1e-3 && dr < 1e-2, "{dt} m, {dr} rad");
}
