//! Allocations of one frame's solve after set-up, counted.
//!
//! The crate's own per-frame work (prediction, Jacobian, QP assembly, step
//! acceptance) allocates nothing, and neither does the dual active-set
//! solver: a frame with it allocates nothing at all. clarabel's
//! interior-point solve allocates a fixed number of small buffers per QP.
//! This test measures the counts, prints them (the figures quoted in
//! docs/vs-mpc.md) and checks zero for the dual active set, a bound that
//! does not grow with the frames for clarabel (no leak, no growth).
#![allow(clippy::expect_used)]

#[global_allocator]
static GLOBAL: vs_testkit::CountingAllocator = vs_testkit::CountingAllocator;

use nalgebra::Point3;
use vs_geom::{CameraIntrinsics, ImagePoint, ImageWindow, Pose, project_points};
use vs_mpc::{JointLimits, Mpc, MpcConfig, MpcData, MpcInput, QpSolver};

fn square() -> Vec<Point3<f64>> {
    vec![
        Point3::new(-0.05, -0.05, 0.0),
        Point3::new(0.05, -0.05, 0.0),
        Point3::new(0.05, 0.05, 0.0),
        Point3::new(-0.05, 0.05, 0.0),
    ]
}

#[test]
fn allocations_per_solve() {
    let o = square();
    let cam = CameraIntrinsics::default();
    let window = ImageWindow::centered_normalized(&cam, 0.12, 0.12).expect("window");
    for (np, solver) in [5, 10, 20]
        .into_iter()
        .flat_map(|np| [(np, QpSolver::DualActiveSet), (np, QpSolver::Clarabel)])
    {
        let config = MpcConfig {
            np,
            solver,
            ..Default::default()
        };
        let mpc =
            Mpc::new(config, o.clone(), cam, window, 0.04, JointLimits::default()).expect("model");
        let mut data = MpcData::new(&mpc).expect("data");
        let (mut s_star, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
        let desired = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]).expect("pose");
        project_points(&desired, &o, &mut s_star, &mut z).expect("in front");
        let mut c_m_o =
            Pose::from_vector6(&[-0.072, -0.035, 1.21, -0.35, 0.34, 0.05]).expect("pose");
        let mut per_frame = Vec::new();
        let mut per_qp = Vec::new();
        for _ in 0..30 {
            let input = MpcInput {
                c_m_o,
                s_star: &s_star,
                s_current: None,
                joints: None,
            };
            let tracking = vs_testkit::track();
            let sol = mpc.solve(&mut data, &input);
            let count = tracking.count();
            drop(tracking);
            let sol = sol.expect("solves");
            per_frame.push(count);
            per_qp.push(count as f64 / sol.sqp_iterations as f64);
            c_m_o = sol.c_v.exp(0.04).inverse() * c_m_o;
        }
        let max_qp = per_qp.iter().fold(0.0f64, |a, &b| a.max(b));
        println!(
            "np = {np}, {solver:?}: allocations per frame {:?}; at most {max_qp} per QP",
            &per_frame[..10]
        );
        if solver == QpSolver::DualActiveSet {
            assert!(per_frame.iter().all(|&c| c == 0), "{per_frame:?}");
            continue;
        }
        // a bound per QP, the same at every frame: what clarabel allocates
        // per solve does not depend on the data
        assert!(max_qp <= 2.0, "{per_qp:?}");
        let first = per_qp[1];
        assert!(
            per_qp[1..].iter().all(|&c| (c - first).abs() < 0.5),
            "{per_qp:?}"
        );
    }
}
