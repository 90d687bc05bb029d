//! Per-frame cost of the estimator: `correct` + a DESIRED control law + `predict`,
//! for the paper's four schemes and N = 4 ... 1024 points.
//!
//! Ids: `predict_correct/<scheme name>/<N>`. Inputs (a random non-planar target
//! in front of the camera, all points visible, the model 1 cm / 0.02 rad off the
//! truth) are built outside the timed closure. The control law is
//! `v = -lambda L^+(s*, Z*) (s - s*)` with the pseudo-inverse computed once (the
//! paper's DESIRED choice); its sign is flipped every frame so that the model
//! stays bounded however many iterations criterion runs.

// Fixtures are built from constants: a failure is a bug of the bench itself.
#![allow(clippy::expect_used)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, Point3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use vs_geom::{
    DEFAULT_RCOND, ImagePoint, Pose, Twist, pinv, project_points, stack_point_interaction,
};
use vs_predict::{Estimator, EstimatorData, Measurements, Motion, Scheme};

struct Fixture {
    est: Estimator,
    data: EstimatorData,
    meas: Measurements,
    s_star: Vec<ImagePoint>,
    /// Columns 2i and 2i+1 of `L^+(s*, Z*)`, contiguous per point.
    l_pinv_cols: Vec<[[f64; 6]; 2]>,
}

fn fixture(scheme: Scheme, n: usize, seed: u64) -> Fixture {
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
    let c_m_o_model = Pose::from_vector6(&[0.02, -0.02, 1.0, 0.1, -0.08, 0.05]).expect("finite");
    let c_m_o_star = Pose::from_vector6(&[0.0, 0.0, 0.8, 0.0, 0.0, 0.0]).expect("finite");
    let mut s = vec![ImagePoint::default(); n];
    let mut z = vec![0.0; n];
    project_points(&c_m_o, &pts, &mut s, &mut z).expect("in front");
    let mut meas = Measurements::new(n);
    meas.set_all(&s);
    let mut s_star = vec![ImagePoint::default(); n];
    let mut z_star = vec![0.0; n];
    project_points(&c_m_o_star, &pts, &mut s_star, &mut z_star).expect("in front");
    let mut l = DMatrix::zeros(2 * n, 6);
    stack_point_interaction(&s_star, &z_star, &mut l).expect("sizes");
    let (l_pinv, _) = pinv(&l, DEFAULT_RCOND).expect("finite");
    let l_pinv_cols = (0..n)
        .map(|i| {
            let mut c = [[0.0; 6]; 2];
            for j in 0..6 {
                c[0][j] = l_pinv[(j, 2 * i)];
                c[1][j] = l_pinv[(j, 2 * i + 1)];
            }
            c
        })
        .collect();
    let est = Estimator::new(pts, scheme).expect("valid");
    let data = EstimatorData::new(&est, &c_m_o_model).expect("in front");
    Fixture {
        est,
        data,
        meas,
        s_star,
        l_pinv_cols,
    }
}

/// One frame: correct, control law, predict.
#[inline]
fn frame(f: &mut Fixture, sign: &mut f64) {
    let report = f.est.correct(&mut f.data, &f.meas).expect("valid");
    black_box(report);
    let mut v = [0.0f64; 6];
    for ((fe, st), cols) in f.data.estimate().iter().zip(&f.s_star).zip(&f.l_pinv_cols) {
        let (ex, ey) = (fe.s.x - st.x, fe.s.y - st.y);
        for (j, vj) in v.iter_mut().enumerate() {
            *vj += cols[0][j] * ex + cols[1][j] * ey;
        }
    }
    let k = -0.5 * *sign;
    *sign = -*sign;
    let c_v = Twist::new(
        [k * v[0], k * v[1], k * v[2]],
        [k * v[3], k * v[4], k * v[5]],
    );
    f.est
        .predict(&mut f.data, black_box(&Motion::Twist { c_v, tau: 1e-3 }))
        .expect("in front");
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("predict_correct");
    for scheme in Scheme::PAPER {
        for n in [4usize, 16, 64, 256, 1024] {
            let mut f = fixture(scheme, n, 7 + n as u64);
            let mut sign = 1.0;
            group.bench_with_input(BenchmarkId::new(scheme.name(), n), &n, |b, _| {
                b.iter(|| frame(&mut f, &mut sign))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
