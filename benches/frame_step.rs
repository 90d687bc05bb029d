//! The whole per-frame step a user runs per camera frame, on the crates' real
//! API: `Estimator::correct` with the frame's measurements, the control law (14)
//! with `Lhat = L(s*, Z*)` (DESIRED, its pseudo-inverse computed once at
//! construction) on the estimator's features (`Ibvs::control` on
//! `EstimatorData::estimate`, no copy), and `Estimator::predict` with the
//! twist just computed held over the period.
//!
//! - `frame_step/<scheme>/<N>`: the paper's four schemes, N = 4 ... 1024, every
//!   feature measured;
//! - `frame_step/pose_pred_recovery_corr/<N>`: pose prediction with (10)(11)
//!   under step control and closed-form (re)initialisation, every feature
//!   measured;
//! - `frame_step_partial/<scheme>/4`: the same with feature 3 hidden (the pose
//!   correction selects the 3 measured rows and runs its rank test; the hidden
//!   feature is predicted and the law uses it, the paper's PREDICT policy).
//!
//! The maps to joint velocities (eye-in-hand and eye-to-hand UR5) are the `rig`
//! group of `crates/vs-robot/benches/rig.rs`.
//!
//! Inputs (a random non-planar target about 1 m in front of the camera, the
//! model 1 cm / 0.02 rad off the truth) are built outside the timed closures.
//! The sign of the applied twist alternates frame to frame so that the models
//! stay bounded however many iterations criterion runs.

// Fixtures are built from constants: a failure is a bug of the bench itself.
#![allow(clippy::expect_used, clippy::unwrap_used, missing_docs)]

use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use vs_control::{Ibvs, IbvsConfig, IbvsData, Mount, StopRule, Task};
use vs_geom::{ImagePoint, project_points};
use vs_predict::{Correction, Estimator, EstimatorData, Measurements, Motion, Scheme};
use vs_testkit::fixtures;

const SIZES: [usize; 5] = [4, 16, 64, 256, 1024];
/// Frame period: short, so that the alternating twist keeps the models near
/// their start.
const TAU: f64 = 1e-3;

struct Fixture {
    est: Estimator,
    data: EstimatorData,
    meas: Measurements,
    ibvs: Ibvs,
    law: IbvsData,
    k: u64,
}

fn fixture(scheme: Scheme, n: usize, hidden: &[usize]) -> Fixture {
    let o_points = fixtures::target(n);
    let (c_m_o, c_m_o_model, c_m_o_star) = fixtures::frame_poses();
    let mut s = vec![ImagePoint::default(); n];
    let mut z = vec![0.0; n];
    project_points(&c_m_o, &o_points, &mut s, &mut z).expect("in front");
    let mut meas = Measurements::new(n);
    meas.set_all(&s);
    for &i in hidden {
        meas.hide(i);
    }
    let task = Task::from_pose(&c_m_o_star, &o_points).expect("in front");
    let stop = StopRule {
        max_iterations: usize::MAX,
        ..Default::default()
    };
    let ibvs = Ibvs::new(IbvsConfig::default(), vec![task], stop).expect("valid");
    let law = IbvsData::new(&ibvs);
    let est = Estimator::new(o_points, scheme).expect("valid");
    let data = EstimatorData::new(&est, &c_m_o_model).expect("in front");
    Fixture {
        est,
        data,
        meas,
        ibvs,
        law,
        k: 0,
    }
}

/// One camera frame: correct, control law (14), predict. Not inlined, so
/// that a profiler can count the frames.
#[inline(never)]
fn frame_step(f: &mut Fixture) {
    let report = f.est.correct(&mut f.data, &f.meas).expect("valid");
    black_box(report);
    let t = f.k as f64 * TAU;
    let out = f
        .ibvs
        .control(&mut f.law, f.data.estimate(), t, Mount::EyeInHand)
        .expect("valid");
    let sign = if f.k.is_multiple_of(2) { 1.0 } else { -1.0 };
    f.k += 1;
    f.est
        .predict(
            &mut f.data,
            black_box(&Motion::Twist {
                c_v: out.twist.scaled(sign),
                tau: TAU,
            }),
        )
        .expect("in front");
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("frame_step");
    for scheme in Scheme::PAPER {
        for n in SIZES {
            let mut f = fixture(scheme, n, &[]);
            g.bench_with_input(BenchmarkId::new(scheme.name(), n), &n, |b, _| {
                b.iter(|| frame_step(&mut f))
            });
        }
    }
    // (10)(11) with step control and closed-form (re)initialisation: on this
    // fast path (the model close, every feature measured) one full step is
    // accepted per frame
    for n in SIZES {
        let scheme = Scheme {
            correction: Correction::IMAGE_POSE_RECOVERY,
            ..Scheme::POSE_PRED_POSE_CORR
        };
        let mut f = fixture(scheme, n, &[]);
        g.bench_with_input(
            BenchmarkId::new("pose_pred_recovery_corr", n),
            &n,
            |b, _| b.iter(|| frame_step(&mut f)),
        );
    }
    g.finish();
    let mut g = c.benchmark_group("frame_step_partial");
    for scheme in Scheme::PAPER {
        let mut f = fixture(scheme, 4, &[3]);
        g.bench_with_input(BenchmarkId::new(scheme.name(), 4), &4, |b, _| {
            b.iter(|| frame_step(&mut f))
        });
    }
    g.finish();
    // the three parts of a frame at N = 4, each from the state the frame
    // leaves it in (inputs cloned outside the timed routine)
    let mut g = c.benchmark_group("frame_step_parts");
    for scheme in Scheme::PAPER {
        let mut f = fixture(scheme, 4, &[]);
        frame_step(&mut f);
        let predicted = f.data.clone();
        f.est.correct(&mut f.data, &f.meas).expect("valid");
        let corrected = f.data.clone();
        let c_v = f
            .ibvs
            .control(&mut f.law, corrected.estimate(), 0.0, Mount::EyeInHand)
            .expect("valid")
            .twist;
        g.bench_function(BenchmarkId::new("correct", scheme.name()), |b| {
            b.iter_batched_ref(
                || predicted.clone(),
                |d| black_box(f.est.correct(d, &f.meas).expect("valid")),
                BatchSize::SmallInput,
            )
        });
        g.bench_function(BenchmarkId::new("control", scheme.name()), |b| {
            b.iter(|| {
                black_box(
                    f.ibvs
                        .control(&mut f.law, corrected.estimate(), 0.0, Mount::EyeInHand)
                        .expect("valid"),
                )
            })
        });
        g.bench_function(BenchmarkId::new("predict", scheme.name()), |b| {
            b.iter_batched_ref(
                || corrected.clone(),
                |d| {
                    let motion = Motion::Twist { c_v, tau: TAU };
                    f.est.predict(d, black_box(&motion)).expect("in front")
                },
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
