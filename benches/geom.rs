//! Criterion benches of vs-geom's per-frame geometry: project N points through
//! `cMo`, build the point interaction matrix (3), and solve the least-squares
//! pose displacement `delta = L^+ e`, for N = 4, 16, 64, 256, 1024.
//!
//! - `geom/normal_equations_soa/N`: the fast path as the estimator runs it:
//!   points as x/y/z arrays, `project_points_soa` and
//!   `NormalEquations::add_measured_points` (4 points per SIMD step), 6 x 6
//!   LDL^T; `L` is never stored;
//! - `geom/normal_equations/N`: the same with the scalar point-by-point API
//!   (`project_points`, `add_point`);
//! - `geom/svd_faer/N`: stacked `2N x 6` matrix and faer's SVD with a workspace
//!   sized once;
//! - `geom/svd_nalgebra/N`: the same with nalgebra's dynamic SVD (allocates);
//! - `geom/pinv_8x6`: the fixed-size 4-point SVD pseudo-inverse.

// Bench fixtures are built from known-good inputs: a failure is a bug to see at once.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, Point3, SMatrix};
use std::hint::black_box;
use vs_geom::{
    DEFAULT_RCOND, FAST_PATH_MIN_PIVOT_RATIO, ImagePoint, NormalEquations, PinvWorkspace, Pose,
    pinv_8x6, project_points, project_points_soa, stack_point_interaction,
};

const SIZES: [usize; 5] = [4, 16, 64, 256, 1024];

/// A deterministic non-planar target of n points in a 0.2 m cube.
fn target(n: usize) -> Vec<Point3<f64>> {
    (0..n)
        .map(|i| {
            let a = i as f64 * 0.618_033_988_75;
            Point3::new(
                0.1 * (a * 6.1).sin(),
                0.1 * (a * 4.3).cos(),
                0.05 * (a * 2.7).sin(),
            )
        })
        .collect()
}

struct Fixture {
    o_points: Vec<Point3<f64>>,
    c_m_o: Pose,
    s_meas: Vec<ImagePoint>,
    s: Vec<ImagePoint>,
    z: Vec<f64>,
}

fn fixture(n: usize) -> Fixture {
    let o_points = target(n);
    let truth = Pose::from_vector6(&[-0.072, -0.035, 1.21, -0.35, 0.34, 0.050]).expect("finite");
    let c_m_o = Pose::from_vector6(&[-0.07, -0.03, 1.25, -0.33, 0.36, 0.06]).expect("finite");
    let mut s_meas = vec![ImagePoint::default(); n];
    let mut z = vec![0.0; n];
    project_points(&truth, &o_points, &mut s_meas, &mut z).expect("in front");
    Fixture {
        o_points,
        c_m_o,
        s_meas,
        s: vec![ImagePoint::default(); n],
        z,
    }
}

fn bench_geom(c: &mut Criterion) {
    let mut g = c.benchmark_group("geom");
    for &n in &SIZES {
        let mut f = fixture(n);
        let o_x: Vec<f64> = f.o_points.iter().map(|p| p.x).collect();
        let o_y: Vec<f64> = f.o_points.iter().map(|p| p.y).collect();
        let o_z: Vec<f64> = f.o_points.iter().map(|p| p.z).collect();
        let m_x: Vec<f64> = f.s_meas.iter().map(|p| p.x).collect();
        let m_y: Vec<f64> = f.s_meas.iter().map(|p| p.y).collect();
        let (mut s_x, mut s_y, mut s_z) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        g.bench_with_input(BenchmarkId::new("normal_equations_soa", n), &n, |b, _| {
            b.iter(|| {
                project_points_soa(
                    black_box(&f.c_m_o),
                    &o_x,
                    &o_y,
                    &o_z,
                    &mut s_x,
                    &mut s_y,
                    &mut s_z,
                )
                .expect("in front");
                let mut ne = NormalEquations::new();
                ne.add_measured_points(&s_x, &s_y, &s_z, &m_x, &m_y)
                    .expect("sizes");
                black_box(ne.solve(FAST_PATH_MIN_PIVOT_RATIO))
            })
        });
        g.bench_with_input(BenchmarkId::new("normal_equations", n), &n, |b, _| {
            b.iter(|| {
                project_points(black_box(&f.c_m_o), &f.o_points, &mut f.s, &mut f.z)
                    .expect("in front");
                let mut ne = NormalEquations::new();
                for i in 0..n {
                    let e = [f.s_meas[i].x - f.s[i].x, f.s_meas[i].y - f.s[i].y];
                    ne.add_point(&f.s[i], f.z[i], e);
                }
                black_box(ne.solve(FAST_PATH_MIN_PIVOT_RATIO))
            })
        });
        let mut l = DMatrix::zeros(2 * n, 6);
        let mut l_pinv = DMatrix::zeros(6, 2 * n);
        let mut ws = PinvWorkspace::new(2 * n, 6);
        let mut e = vec![0.0; 2 * n];
        g.bench_with_input(BenchmarkId::new("svd_faer", n), &n, |b, _| {
            b.iter(|| {
                project_points(black_box(&f.c_m_o), &f.o_points, &mut f.s, &mut f.z)
                    .expect("in front");
                stack_point_interaction(&f.s, &f.z, &mut l).expect("sizes");
                for i in 0..n {
                    e[2 * i] = f.s_meas[i].x - f.s[i].x;
                    e[2 * i + 1] = f.s_meas[i].y - f.s[i].y;
                }
                ws.compute(&l, DEFAULT_RCOND, &mut l_pinv).expect("finite");
                black_box(&l_pinv * nalgebra::DVector::from_column_slice(&e))
            })
        });
        g.bench_with_input(BenchmarkId::new("svd_nalgebra", n), &n, |b, _| {
            b.iter(|| {
                project_points(black_box(&f.c_m_o), &f.o_points, &mut f.s, &mut f.z)
                    .expect("in front");
                stack_point_interaction(&f.s, &f.z, &mut l).expect("sizes");
                for i in 0..n {
                    e[2 * i] = f.s_meas[i].x - f.s[i].x;
                    e[2 * i + 1] = f.s_meas[i].y - f.s[i].y;
                }
                let p = l.clone().pseudo_inverse(1e-12).expect("converges");
                black_box(p * nalgebra::DVector::from_column_slice(&e))
            })
        });
    }
    let f = fixture(4);
    let mut l = DMatrix::zeros(8, 6);
    let mut s = f.s.clone();
    let mut z = f.z.clone();
    project_points(&f.c_m_o, &f.o_points, &mut s, &mut z).expect("in front");
    stack_point_interaction(&s, &z, &mut l).expect("sizes");
    let l8 = SMatrix::<f64, 8, 6>::from_iterator(l.iter().copied());
    g.bench_function("pinv_8x6", |b| {
        b.iter(|| black_box(pinv_8x6(black_box(&l8), DEFAULT_RCOND).expect("finite")))
    });
    g.finish();
}

criterion_group!(benches, bench_geom);
criterion_main!(benches);
