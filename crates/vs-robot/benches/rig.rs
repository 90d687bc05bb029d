//! Criterion benches of the UR5 kinematics and rig maps (group `rig`), and
//! of the eight-lane `sin_cos` the kinematics use against the library's
//! (group `trig`). Inputs are built outside the timed closures.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use vs_geom::{Pose, Twist};
use vs_robot::trig::{LANES, sin_cos_lanes};
use vs_robot::{
    BundledRobot, ChainData, DlsWorkspace, EyeInHand, EyeToHand, JacobianFrame, RigData,
};

fn rig(c: &mut Criterion) {
    let chain = BundledRobot::Ur5.chain().unwrap();
    let q = [0.1, -1.2, 1.3, -0.4, 1.5, 0.6];
    let tw = Twist::new([0.01, -0.02, 0.03], [0.05, 0.1, -0.05]);
    let e_m_c = Pose::from_vector6(&[0.0, 0.0, 0.05, 0.0, 0.0, 0.2]).unwrap();
    let b_m_c = Pose::from_vector6(&[1.0, 0.2, 0.8, 0.1, -1.2, 0.0]).unwrap();
    let eih = EyeInHand::new(chain.clone(), e_m_c);
    let e2h = EyeToHand::new(chain.clone(), b_m_c, e_m_c);
    let mut cd = ChainData::new(&chain);
    let mut rd = RigData::new(&chain);
    let mut q_dot = [0.0; 6];
    // a servo trajectory: 1000 frames of 40 ms at up to 0.2 rad/s per joint
    let traj: Vec<[f64; 6]> = (0..1000)
        .map(|k| {
            let t = 0.04 * k as f64;
            let mut qk = q;
            for (i, v) in qk.iter_mut().enumerate() {
                *v += 0.3 * (0.2 * t / 0.3 + i as f64).sin();
            }
            qk
        })
        .collect();
    let mut frame = 0usize;

    let mut g = c.benchmark_group("rig");
    g.bench_function("fk_ur5", |b| {
        b.iter(|| chain.forward_kinematics(&mut cd, black_box(&q)).unwrap())
    });
    g.bench_function("fk_jacobian_ur5", |b| {
        b.iter(|| {
            chain
                .jacobian(&mut cd, black_box(&q), JacobianFrame::Tip)
                .unwrap()
        })
    });
    // along the trajectory: the singular-value iteration is warm-started
    // from the previous frame, as in a servo loop
    g.bench_function("eye_in_hand_ur5", |b| {
        b.iter(|| {
            frame = (frame + 1) % traj.len();
            eih.joint_velocity(&mut rd, black_box(&traj[frame]), black_box(&tw), &mut q_dot)
                .unwrap()
        })
    });
    g.bench_function("eye_to_hand_ur5", |b| {
        b.iter(|| {
            frame = (frame + 1) % traj.len();
            e2h.joint_velocity(&mut rd, black_box(&traj[frame]), black_box(&tw), &mut q_dot)
                .unwrap()
        })
    });
    // cold start: a fresh workspace each call (the worst case of the iteration)
    g.bench_function("eye_in_hand_ur5_cold", |b| {
        b.iter(|| {
            rd.dls = DlsWorkspace::new();
            eih.joint_velocity(&mut rd, black_box(&q), black_box(&tw), &mut q_dot)
                .unwrap()
        })
    });
    g.bench_function("eye_to_hand_camera_twist_ur5", |b| {
        b.iter(|| {
            e2h.camera_twist(&mut rd, black_box(&q), black_box(&q_dot))
                .unwrap()
        })
    });
    g.finish();
}

/// Eight sines and cosines: [`sin_cos_lanes`] against `f64::sin_cos` per
/// lane, on the half angles of a UR5 configuration.
fn trig(c: &mut Criterion) {
    let x: [f64; LANES] = core::array::from_fn(|i| 0.35 * i as f64 - 1.2);
    let mut g = c.benchmark_group("trig");
    g.bench_function("sin_cos_lanes", |b| b.iter(|| sin_cos_lanes(black_box(&x))));
    g.bench_function("std_sin_cos", |b| {
        b.iter(|| {
            let x = black_box(&x);
            let mut out = ([0.0; LANES], [0.0; LANES]);
            for (k, h) in x.iter().enumerate() {
                (out.0[k], out.1[k]) = h.sin_cos();
            }
            out
        })
    });
    g.finish();
}

criterion_group!(benches, rig, trig);
criterion_main!(benches);
