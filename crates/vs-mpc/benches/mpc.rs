//! Criterion benches of one frame of the predictive controller,
//! `mpc/solve/<Np>` for Np = 5, 10, 20 on the dual active-set solver and
//! `mpc/solve_clarabel/<Np>` on clarabel (defaults otherwise: Nc = 2, one
//! SQP iteration per frame, soft visibility rows; with clarabel the rows
//! screened), beside the law (14) it replaces, `mpc/ibvs_law/4`, on the
//! paper's target and window (B, +-0.12). Filter one solver with
//! `-- mpc/solve/` or `-- solve_clarabel` to alternate runs.
//!
//! Each `solve` iteration is the next frame of a closed loop from the
//! paper's x(t0) (warm-started from the previous frame's solution, as in a
//! control loop), cycling through the first 40 frames of the transient (the
//! expensive part: features near the border, velocity bounds active), restarted
//! from rest at each cycle. The states are computed outside the timed
//! closure.
//!
//! `mpc/closed_loop/<solver>`: a whole closed loop of `LOOP_FRAMES` frames
//! from the paper's x(t0) on B (the bundled mpc scenarios' target, window and
//! defaults; the camera moved by the applied twist, the pose model exact),
//! from rest: the transient and the converged tail, prediction, assembly,
//! QP and line search included. Filter with `-- closed_loop`.
#![allow(clippy::expect_used)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use vs_control::{Ibvs, IbvsConfig, IbvsData, Mount, StopRule, Task};
use vs_geom::{FeatureState, ImagePoint, project_points};
use vs_mpc::{JointLimits, Mpc, MpcConfig, MpcData, MpcInput, QpSolver};
use vs_testkit::fixtures::{self, PaperB};

const FRAMES: usize = 40;
/// Frames of one closed loop: the servo converges in about 42 frames, the
/// rest is the tail a scenario also runs.
const LOOP_FRAMES: usize = 300;

/// The closed loop of the module docs under `solver`, `LOOP_FRAMES` frames.
fn closed_loop(c: &mut Criterion) {
    let PaperB {
        o_points: o,
        camera: cam,
        window,
        s_star,
        c_m_o_start: x0,
    } = fixtures::paper_b();
    let mut group = c.benchmark_group("mpc");
    group.sample_size(10);
    for (name, solver) in [
        ("dual", QpSolver::DualActiveSet),
        ("clarabel", QpSolver::Clarabel),
    ] {
        let config = MpcConfig {
            solver,
            ..Default::default()
        };
        let mpc =
            Mpc::new(config, o.clone(), cam, window, 0.04, JointLimits::default()).expect("model");
        let mut data = MpcData::new(&mpc).expect("data");
        group.bench_function(BenchmarkId::new("closed_loop", name), |b| {
            b.iter(|| {
                data.reset();
                let mut c_m_o = x0;
                for _ in 0..LOOP_FRAMES {
                    let input = MpcInput {
                        c_m_o,
                        s_star: &s_star,
                        s_current: None,
                        joints: None,
                    };
                    let sol = mpc.solve(&mut data, black_box(&input)).expect("solves");
                    c_m_o = sol.c_v.exp(0.04).inverse() * c_m_o;
                }
                black_box(c_m_o)
            })
        });
    }
    group.finish();
}

fn bench(c: &mut Criterion) {
    let PaperB {
        o_points: o,
        camera: cam,
        window,
        s_star,
        c_m_o_start: x0,
    } = fixtures::paper_b();
    let desired = fixtures::x_desired();
    let mut group = c.benchmark_group("mpc");
    let runs = [5usize, 10, 20].into_iter().flat_map(|np| {
        [
            ("solve", np, QpSolver::DualActiveSet),
            ("solve_clarabel", np, QpSolver::Clarabel),
        ]
    });
    for (name, np, solver) in runs {
        let config = MpcConfig {
            np,
            solver,
            ..Default::default()
        };
        let mpc =
            Mpc::new(config, o.clone(), cam, window, 0.04, JointLimits::default()).expect("model");
        let mut data = MpcData::new(&mpc).expect("data");
        // the closed loop's states
        let mut states = Vec::with_capacity(FRAMES);
        let mut c_m_o = x0;
        for _ in 0..FRAMES {
            states.push(c_m_o);
            let input = MpcInput {
                c_m_o,
                s_star: &s_star,
                s_current: None,
                joints: None,
            };
            let sol = mpc.solve(&mut data, &input).expect("solves");
            c_m_o = sol.c_v.exp(0.04).inverse() * c_m_o;
        }
        let mut k = 0usize;
        group.bench_with_input(BenchmarkId::new(name, np), &np, |b, _| {
            b.iter(|| {
                if k == 0 {
                    data.reset();
                }
                let input = MpcInput {
                    c_m_o: states[k],
                    s_star: &s_star,
                    s_current: None,
                    joints: None,
                };
                let sol = mpc.solve(&mut data, black_box(&input));
                k = (k + 1) % FRAMES;
                black_box(sol.expect("solves"))
            })
        });
    }
    // the law (14) at the same place: DESIRED, four points, one frame
    let task = Task::from_pose(&desired, &o).expect("task");
    let ibvs = Ibvs::new(IbvsConfig::default(), vec![task], StopRule::default()).expect("law");
    let mut idata = IbvsData::new(&ibvs);
    let (mut s, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
    project_points(&x0, &o, &mut s, &mut z).expect("in front");
    let features = FeatureState::from_points(&s, &z, &[true; 4]).expect("sizes");
    group.bench_function(BenchmarkId::new("ibvs_law", 4), |b| {
        b.iter(|| {
            idata.reset();
            black_box(
                ibvs.control(
                    &mut idata,
                    black_box(features.view()),
                    0.0,
                    Mount::EyeInHand,
                )
                .expect("law"),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench, closed_loop);
criterion_main!(benches);
