//! The bench's workload as a plain program, for instruction counts
//! (`valgrind --tool=callgrind`): the first 40 frames of the paper's B
//! closed loop (free camera, window +-0.12, defaults otherwise), solved
//! `REPEAT` times from rest. Arguments (all optional): `Np` (10), SQP
//! iterations per frame (the default of `MpcConfig`), screening band in
//! pixels or `none`, screening slots, the slacks' weight or `hard` (hard
//! visibility rows), the effort weights (the defaults), the QP solver
//! (`dual_active_set`, the default, or `clarabel`), `cold` to start each
//! frame's QP from no active row (the dual active set's warm start off).
//! Prints a fingerprint of every twist's bits (to compare builds bit for
//! bit), the SQP and QP
//! solver iterations (interior-point iterations or active-set changes), the
//! QP solves and the rows per frame.
#![allow(clippy::expect_used, clippy::print_stdout)]

use vs_mpc::{JointLimits, Mpc, MpcConfig, MpcData, MpcInput, QpSolver};
use vs_testkit::fixtures::{self, PaperB};

const FRAMES: usize = 40;
const REPEAT: usize = 5;

fn main() {
    let np: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(10);
    let PaperB {
        o_points: o,
        camera: cam,
        window,
        s_star,
        c_m_o_start: x0,
    } = fixtures::paper_b();
    let desired = fixtures::x_desired();
    let mut config = MpcConfig {
        np,
        ..Default::default()
    };
    if let Some(it) = std::env::args().nth(2).and_then(|a| a.parse().ok()) {
        config.sqp_iterations = it;
    }
    if let Some(band) = std::env::args().nth(3) {
        config.screen_band_px = band.parse().ok();
    }
    if let Some(slots) = std::env::args().nth(4).and_then(|a| a.parse().ok()) {
        config.screen_slots = slots;
    }
    if let Some(slack) = std::env::args().nth(5) {
        config.slack_weight = slack.parse().ok();
    }
    if let Some(effort) = std::env::args().nth(6).and_then(|a| a.parse().ok()) {
        config.effort_v = effort;
        config.effort_w = effort;
    }
    if let Some(solver) = std::env::args().nth(7) {
        config.solver = match solver.as_str() {
            "clarabel" => QpSolver::Clarabel,
            _ => QpSolver::DualActiveSet,
        };
    }
    let cold = std::env::args().nth(8).is_some_and(|a| a == "cold");
    let mpc = Mpc::new(config, o, cam, window, 0.04, JointLimits::default()).expect("model");
    let mut data = MpcData::new(&mpc).expect("data");
    let (mut sqp, mut ipm, mut worst) = (0usize, 0u32, 0.0f64);
    let (mut solves, mut rows) = (0u32, 0usize);
    let mut last_error = f64::NAN;
    let mut fingerprint = 0u64;
    let start = std::time::Instant::now();
    for _ in 0..REPEAT {
        data.reset();
        let mut c_m_o = x0;
        for _ in 0..FRAMES {
            let input = MpcInput {
                c_m_o,
                s_star: &s_star,
                s_current: None,
                joints: None,
            };
            if cold {
                data.forget_active_sets();
            }
            let sol = mpc.solve(&mut data, &input).expect("solves");
            for v in sol.c_v.to_vector6().iter() {
                fingerprint = (fingerprint ^ v.to_bits()).wrapping_mul(0x100_0000_01b3);
            }
            sqp += sol.sqp_iterations;
            ipm += sol.qp_iterations;
            worst = worst.max(sol.max_violation_px);
            solves += sol.qp_solves;
            rows += sol.qp_rows;
            c_m_o = sol.c_v.exp(0.04).inverse() * c_m_o;
        }
        last_error = (c_m_o.translation() - desired.translation()).norm();
    }
    let frames = (REPEAT * FRAMES) as f64;
    let per_frame = start.elapsed().as_secs_f64() / frames;
    println!(
        "{config:?}\n{frames} frames: {:.2} QPs, {:.2} QP solves, {:.1} QP solver iterations, {:.1} rows (of {}) per frame; worst violation {worst:.3} px; final pose error {:.2e}; {:.3} ms per frame (wall clock); fingerprint {fingerprint:016x}",
        sqp as f64 / frames,
        f64::from(solves) / frames,
        f64::from(ipm) / frames,
        rows as f64 / frames,
        mpc.n_constraints(),
        last_error,
        per_frame * 1e3
    );
}
