//! Criterion benches of the per-frame law (14): `control/<choice>/<policy>/<N>`
//! for the three interaction choices, the three missing-feature policies and
//! N = 4, 64, 1024 points. Model, data and inputs are built outside the timed
//! closure; a quarter of the features are unmeasured for DROP and WEIGHT, and
//! the WEIGHT window puts some features in its border band.
#![allow(clippy::expect_used)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::Point3;
use std::hint::black_box;
use vs_control::{
    Ibvs, IbvsConfig, IbvsData, InteractionChoice, MissingPolicy, Mount, StopRule, Task,
};
use vs_geom::{FeatureState, ImagePoint, ImageWindow, Pose, project_points};

/// N points in a 10 cm square (a grid for N = 4, a low-discrepancy set
/// with small depth offsets otherwise), object frame.
fn target(n: usize) -> Vec<Point3<f64>> {
    if n == 4 {
        return vs_testkit::fixtures::square().to_vec();
    }
    let g = 0.618_033_988_749_895;
    (0..n)
        .map(|i| {
            let a = (i as f64 * g).fract() - 0.5;
            let b = (i as f64 + 0.5) / n as f64 - 0.5;
            let c = ((i as f64 * 0.754_877_666).fract() - 0.5) * 0.02;
            Point3::new(0.1 * a, 0.1 * b, c)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("control");
    let c_m_o_star = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]).expect("finite");
    let c_m_o = Pose::from_vector6(&[-0.02, 0.01, 0.6, -0.1, 0.1, 0.05]).expect("finite");
    let stop = StopRule {
        eps: 1e-300,
        frames: 1,
        max_iterations: usize::MAX,
        diverge_above: f64::INFINITY,
        require_measured: false,
    };
    for n in [4usize, 64, 1024] {
        let o_points = target(n);
        let task = Task::from_pose(&c_m_o_star, &o_points).expect("in front");
        let mut s = vec![ImagePoint::default(); n];
        let mut z = vec![0.0; n];
        project_points(&c_m_o, &o_points, &mut s, &mut z).expect("in front");
        let all = vec![true; n];
        let some: Vec<bool> = (0..n).map(|i| i % 4 != 1).collect();
        for (choice, interaction) in [
            ("desired", InteractionChoice::Desired),
            ("current", InteractionChoice::Current),
            ("mean", InteractionChoice::Mean),
        ] {
            for (policy, missing) in [
                ("predict", MissingPolicy::Predict),
                ("drop", MissingPolicy::Drop),
                ("weight", MissingPolicy::Weight),
            ] {
                let mut config = IbvsConfig {
                    interaction,
                    missing,
                    ..Default::default()
                };
                config.weight_window = Some(
                    ImageWindow::centered_normalized(&config.camera, 0.15, 0.15).expect("valid"),
                );
                config.weight_border = 30.0;
                let ibvs = Ibvs::new(config, vec![task.clone()], stop).expect("valid");
                let mut data = IbvsData::new(&ibvs);
                let measured = if missing == MissingPolicy::Predict {
                    &all
                } else {
                    &some
                };
                let features = FeatureState::from_points(&s, &z, measured).expect("sizes");
                // the inputs are valid and the law runs (no stop outcome)
                let out = ibvs
                    .control(&mut data, features.view(), 0.0, Mount::EyeInHand)
                    .expect("valid");
                assert!(
                    !out.status.is_finished(),
                    "{choice}/{policy}/{n}: {:?}",
                    out.status
                );
                if missing == MissingPolicy::Weight {
                    assert!(data.weights().iter().any(|&w| w > 0.0 && w < 1.0));
                }
                group.bench_with_input(
                    BenchmarkId::new(format!("{choice}/{policy}"), n),
                    &n,
                    |b, _| {
                        b.iter(|| {
                            ibvs.control(
                                &mut data,
                                black_box(features.view()),
                                0.0,
                                Mount::EyeInHand,
                            )
                        })
                    },
                );
            }
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
