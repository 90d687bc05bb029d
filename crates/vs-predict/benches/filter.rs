//! Per-frame cost of the pose filter (`update` + `predict`) beside the
//! paper's pose correction (10)(11) with pose prediction (8) (`correct` +
//! `predict` of `pose_pred_pose_corr`), on the same inputs, N = 4 ... 256
//! points, so that the two are compared within one run.
//!
//! Ids: `filter_step/pose_filter/<N>`, `filter_step/pose_pred_pose_corr/<N>`.
//! A random non-planar target in front of the camera, every point visible
//! with 1e-3 of noise, the model 1 cm / 0.02 rad off the truth; the camera
//! twist flips its sign every frame so that the state stays bounded however
//! many iterations criterion runs.

// Fixtures are built from constants: a failure is a bug of the bench itself.
#![allow(clippy::expect_used)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use vs_geom::{ImagePoint, Pose, Twist, project_points};
use vs_predict::{
    Estimator, EstimatorData, FilterConfig, Measurements, Motion, PoseFilter, Scheme,
};

struct Inputs {
    pts: Vec<Point3<f64>>,
    meas: Measurements,
    model: Pose,
}

fn inputs(n: usize, seed: u64) -> Inputs {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pts: Vec<Point3<f64>> = (0..n)
        .map(|_| {
            Point3::new(
                rng.random_range(-0.15..0.15),
                rng.random_range(-0.15..0.15),
                rng.random_range(-0.05..0.05),
            )
        })
        .collect();
    let c_m_o = Pose::from_vector6(&[0.01, -0.02, 1.0, 0.1, -0.1, 0.05]).expect("finite");
    let model = Pose::from_vector6(&[0.02, -0.02, 1.0, 0.1, -0.08, 0.05]).expect("finite");
    let mut s = vec![ImagePoint::default(); n];
    let mut z = vec![0.0; n];
    project_points(&c_m_o, &pts, &mut s, &mut z).expect("in front");
    for p in &mut s {
        p.x += 1e-3 * rng.random_range(-1.0..1.0);
        p.y += 1e-3 * rng.random_range(-1.0..1.0);
    }
    let mut meas = Measurements::new(n);
    meas.set_all(&s);
    Inputs { pts, meas, model }
}

fn motion(sign: &mut f64) -> Motion {
    *sign = -*sign;
    let k = 0.01 * *sign;
    Motion::Twist {
        c_v: Twist::new([k, -k, 0.5 * k], [0.5 * k, k, -k]),
        tau: 1e-3,
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("filter_step");
    for n in [4usize, 16, 64, 256] {
        let inp = inputs(n, 11 + n as u64);
        let filter = PoseFilter::new(inp.pts.clone(), FilterConfig::default()).expect("valid");
        let mut data = filter.data(&inp.model).expect("finite");
        let mut sign = 1.0;
        group.bench_with_input(BenchmarkId::new("pose_filter", n), &n, |b, _| {
            b.iter(|| {
                black_box(filter.update(&mut data, &inp.meas).expect("valid"));
                filter
                    .predict(&mut data, black_box(&motion(&mut sign)))
                    .expect("finite");
            })
        });
        let est = Estimator::new(inp.pts.clone(), Scheme::POSE_PRED_POSE_CORR).expect("valid");
        let mut edata = EstimatorData::new(&est, &inp.model).expect("in front");
        let mut sign = 1.0;
        group.bench_with_input(BenchmarkId::new("pose_pred_pose_corr", n), &n, |b, _| {
            b.iter(|| {
                black_box(est.correct(&mut edata, &inp.meas).expect("valid"));
                est.predict(&mut edata, black_box(&motion(&mut sign)))
                    .expect("in front");
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
