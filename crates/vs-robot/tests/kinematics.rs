//! Forward kinematics and Jacobians of the bundled robots.

// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::*;
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};
use vs_geom::Pose;
use vs_robot::{BundledRobot, Chain, ChainData, JacobianFrame, JointType, robots_dir};

/// Central differences of the forward kinematics, column by column: base-aligned
/// `(p_dot, theta u(R(q+h) R(q-h)^T) / 2h)` and tip `(R^T p_dot, theta u(R(q-h)^T R(q+h)) / 2h)`.
fn fd_jacobians(
    chain: &Chain,
    q: &[f64],
    h: f64,
) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
    let n = chain.dof();
    let mut data = ChainData::new(chain);
    let b_m_e = chain.forward_kinematics(&mut data, q).unwrap();
    let r_t = b_m_e.rotation_matrix().transpose();
    let mut jb = nalgebra::DMatrix::zeros(6, n);
    let mut je = nalgebra::DMatrix::zeros(6, n);
    for i in 0..n {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[i] += h;
        qm[i] -= h;
        let p = chain.forward_kinematics(&mut data, &qp).unwrap();
        let m = chain.forward_kinematics(&mut data, &qm).unwrap();
        let v = (p.translation() - m.translation()) / (2.0 * h);
        let w_b = (p.rotation() * m.rotation().inverse()).scaled_axis() / (2.0 * h);
        let w_e = (m.rotation().inverse() * p.rotation()).scaled_axis() / (2.0 * h);
        jb.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
        jb.fixed_view_mut::<3, 1>(3, i).copy_from(&w_b);
        je.fixed_view_mut::<3, 1>(0, i).copy_from(&(r_t * v));
        je.fixed_view_mut::<3, 1>(3, i).copy_from(&w_e);
    }
    (jb, je)
}

/// The two frames are consistent: eJe = diag(bRe^T, bRe^T) bJe.
fn check_frames_consistent(
    b_m_e: &Pose,
    jb: &nalgebra::DMatrix<f64>,
    je: &nalgebra::DMatrix<f64>,
) -> f64 {
    let r_t = b_m_e.rotation_matrix().transpose();
    let mut err: f64 = 0.0;
    for i in 0..jb.ncols() {
        let lin = r_t * jb.fixed_view::<3, 1>(0, i);
        let ang = r_t * jb.fixed_view::<3, 1>(3, i);
        err = err.max((lin - je.fixed_view::<3, 1>(0, i)).norm());
        err = err.max((ang - je.fixed_view::<3, 1>(3, i)).norm());
    }
    err
}

fn check_chain_jacobians(chain: &Chain, seed: u64, configs: usize) {
    let mut rng = rng(seed);
    let mut data = ChainData::new(chain);
    let mut worst_fd: f64 = 0.0;
    for _ in 0..configs {
        let q = random_q(chain, &mut rng);
        let b_m_e = chain.jacobian(&mut data, &q, JacobianFrame::Base).unwrap();
        let jb = data.jacobian().clone();
        let b_m_e2 = chain.jacobian(&mut data, &q, JacobianFrame::Tip).unwrap();
        let je = data.jacobian().clone();
        assert_eq!(b_m_e, b_m_e2);
        // h = 1e-5: truncation ~ h^2 |d3 FK| ~ 1e-10, rounding ~ eps / h ~ 1e-11,
        // both far below the 1e-7 the issue asks for.
        let (fb, fe) = fd_jacobians(chain, &q, 1e-5);
        let eb = (&jb - &fb).amax();
        let ee = (&je - &fe).amax();
        worst_fd = worst_fd.max(eb).max(ee);
        assert!(
            eb < 1e-7 && ee < 1e-7,
            "{}: q = {q:?}: base {eb:e}, tip {ee:e}",
            chain.source_name()
        );
        // frames consistent: a rotation of unit-size entries, 1e-14
        let c = check_frames_consistent(&b_m_e, &jb, &je);
        assert!(
            c < 1e-14,
            "{}: frames inconsistent by {c:e}",
            chain.source_name()
        );
    }
    assert!(
        worst_fd > 0.0,
        "a finite-difference check that cannot differ is no check"
    );
}

/// The test: for each bundled URDF, 200 seeded random configurations.
#[test]
fn jacobians_match_finite_differences_on_every_bundled_robot() {
    for (k, robot) in BundledRobot::ALL.iter().enumerate() {
        let chain = robot.chain().unwrap();
        check_chain_jacobians(&chain, 100 + k as u64, 200);
    }
}

#[test]
fn bundled_chains_have_the_documented_joints() {
    let ur5 = BundledRobot::Ur5.chain().unwrap();
    assert_eq!(
        ur5.joint_names(),
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    assert!(
        (ur5.velocity_limits()[0] - 3.15).abs() < 1e-15
            && (ur5.velocity_limits()[5] - 3.2).abs() < 1e-15
    );
    let (lo, hi) = ur5.position_limits()[2].unwrap();
    assert!((lo + PI).abs() < 1e-10 && (hi - PI).abs() < 1e-10);

    let panda = BundledRobot::Panda.chain().unwrap();
    assert_eq!(panda.dof(), 7);
    assert_eq!(panda.joint_names()[6], "panda_joint7");
    assert_eq!(panda.position_limits()[3], Some((-3.0718, -0.0698)));

    let iiwa = BundledRobot::Iiwa14.chain().unwrap();
    assert_eq!(iiwa.dof(), 7);

    // Jaco 2: continuous joints have no position limit whatever the file says
    let jaco = BundledRobot::Jaco2.chain().unwrap();
    assert_eq!(jaco.dof(), 6);
    let cont: Vec<bool> = jaco
        .joint_types()
        .iter()
        .map(|t| *t == JointType::Continuous)
        .collect();
    assert_eq!(cont.iter().filter(|c| **c).count(), 3);
    for (t, lim) in jaco.joint_types().iter().zip(jaco.position_limits()) {
        assert_eq!(*t == JointType::Continuous, lim.is_none());
    }
    // every moving axis is a unit vector, none NaN (kinova's fixed joints carry "0 0 0")
    for robot in BundledRobot::ALL {
        let c = robot.chain().unwrap();
        for a in c.axes() {
            assert!((a.norm() - 1.0).abs() < 1e-15);
        }
    }
}

/// Standard DH transform Rz(theta) Tz(d) Tx(a) Rx(alpha).
fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
    ) * Isometry3::from_parts(Translation3::new(a, 0.0, d), UnitQuaternion::identity())
        * Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha),
        )
}

/// The published UR5 DH parameters (Universal Robots), frame 0 = the UR
/// controller's `base`, frame 6 = the flange (`tool0`).
fn ur5_dh(q: &[f64]) -> Isometry3<f64> {
    let d = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823];
    let a = [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0];
    let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    (0..6).fold(Isometry3::identity(), |t, i| {
        t * dh(q[i], d[i], a[i], alpha[i])
    })
}

/// UR5 forward kinematics against the closed form. `base_link -> tool0` is
/// `Rz(pi) * DH` (the URDF's `base` is `base_link` turned by yaw -pi), and the
/// `base -> tool0` chain (up from `base` to `base_link`, then down) is DH itself.
/// Tolerance 1e-9: the URDF writes pi/2 with 11 decimals (residues ~5e-12 rad on
/// ~1 m lever arms).
#[test]
fn ur5_matches_published_dh() {
    let from_base_link = BundledRobot::Ur5.chain().unwrap();
    let from_base =
        Chain::from_urdf_file(robots_dir().join("ur5_robot.urdf"), "base", "tool0").unwrap();
    assert_eq!(from_base.dof(), 6);
    let rz_pi = Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI),
    );
    let mut data = ChainData::new(&from_base_link);
    let mut configs: Vec<Vec<f64>> = vec![
        vec![0.0; 6],
        vec![0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0, 0.0],
        vec![FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, 0.0, FRAC_PI_2, -FRAC_PI_2],
        vec![0.3, -1.1, 1.7, -2.0, -0.8, 2.9],
    ];
    let mut rng = rng(5);
    for _ in 0..50 {
        configs.push(random_q(&from_base_link, &mut rng));
    }
    for q in &configs {
        let expected = ur5_dh(q);
        let got = from_base.forward_kinematics(&mut data, q).unwrap();
        let (dt, dr) = got.distance(&Pose::from_isometry(expected));
        assert!(
            dt < 1e-9 && dr < 1e-9,
            "base -> tool0 at {q:?}: {dt:e} m, {dr:e} rad"
        );
        let got = from_base_link.forward_kinematics(&mut data, q).unwrap();
        let (dt, dr) = got.distance(&Pose::from_isometry(rz_pi * expected));
        assert!(
            dt < 1e-9 && dr < 1e-9,
            "base_link -> tool0 at {q:?}: {dt:e} m, {dr:e} rad"
        );
    }
    // and q = 0 in numbers: the arm along +x of base_link
    let t = from_base_link
        .forward_kinematics(&mut data, &[0.0; 6])
        .unwrap()
        .translation();
    assert!((t - Vector3::new(0.81725, 0.19145, 0.089159 - 0.09465)).norm() < 1e-9);
}

/// Each joint frame equals the tip of the sub-chain ending at that joint's child
/// link (an independent path through the loader), and lies on its axis.
#[test]
fn joint_frames_are_the_child_link_frames() {
    let chain = BundledRobot::Panda.chain().unwrap();
    let mut data = ChainData::new(&chain);
    let q = [0.3, -0.5, 0.2, -1.8, 0.4, 1.2, -0.7];
    chain.forward_kinematics(&mut data, &q).unwrap();
    for i in 0..7 {
        let link = format!("panda_link{}", i + 1);
        let sub = Chain::from_urdf_file(BundledRobot::Panda.path(), "panda_link0", &link).unwrap();
        let mut sd = ChainData::new(&sub);
        let b_m_l = sub.forward_kinematics(&mut sd, &q[..=i]).unwrap();
        let (dt, dr) = b_m_l.distance(&data.joint_frames()[i]);
        assert!(dt < 1e-14 && dr < 1e-14, "joint {i}");
    }
}

/// A chain walked up the tree (tool0 -> base_link) is the inverse of the chain
/// walked down, and its Jacobian matches finite differences too.
#[test]
fn reversed_chain_is_the_inverse() {
    let down = BundledRobot::Ur5.chain().unwrap();
    let up = Chain::from_urdf_file(BundledRobot::Ur5.path(), "tool0", "base_link").unwrap();
    assert_eq!(up.dof(), 6);
    assert!(up.reversed().iter().all(|r| *r));
    assert_eq!(up.joint_names()[0], "wrist_3_joint");
    let mut d1 = ChainData::new(&down);
    let mut rng = rng(9);
    for _ in 0..20 {
        let q = random_q(&down, &mut rng);
        let q_rev: Vec<f64> = q.iter().rev().copied().collect();
        let a = down.forward_kinematics(&mut d1, &q).unwrap();
        let b = up.forward_kinematics(&mut d1, &q_rev).unwrap();
        let (dt, dr) = a.inverse().distance(&b);
        assert!(dt < 1e-14 && dr < 1e-14);
    }
    check_chain_jacobians(&up, 11, 50);
}

/// Branches: the Panda's prismatic finger joint on the path (8 dof, one
/// prismatic column, checked by finite differences).
#[test]
fn panda_finger_chain_with_prismatic_joint() {
    let chain = Chain::from_urdf_file(
        BundledRobot::Panda.path(),
        "panda_link0",
        "panda_leftfinger",
    )
    .unwrap();
    assert_eq!(chain.dof(), 8);
    assert_eq!(chain.joint_types()[7], JointType::Prismatic);
    assert_eq!(chain.joint_names()[7], "panda_finger_joint1");
    check_chain_jacobians(&chain, 12, 50);
}

/// A chain with no moving joint is a constant transform (UR5 base_link -> base
/// is the yaw of -pi noted in SOURCES.md, written with 11 decimals).
#[test]
fn fixed_only_chain() {
    let chain = Chain::from_urdf_file(BundledRobot::Ur5.path(), "base_link", "base").unwrap();
    assert_eq!(chain.dof(), 0);
    let mut data = ChainData::new(&chain);
    let m = chain.jacobian(&mut data, &[], JacobianFrame::Base).unwrap();
    assert_eq!(data.jacobian().ncols(), 0);
    let r = m.rotation_matrix();
    let expected = Matrix3::new(-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0);
    assert!((r - expected).norm() < 1e-10 && m.translation().norm() < 1e-15);
}

/// Limits are reported, never clamped: the Panda at q = 0 (joint 4 range
/// excludes 0), the Jaco at 0 (joints 2, 3, 5 exclude 0).
#[test]
fn limits_reported_not_clamped() {
    let panda = BundledRobot::Panda.chain().unwrap();
    let q = [0.0; 7];
    let rep = panda.check_limits(&q).unwrap();
    assert_eq!(rep.violations, 1);
    let w = rep.worst.unwrap();
    assert_eq!(panda.joint_names()[w.joint], "panda_joint4");
    assert!((w.excess() - 0.0698).abs() < 1e-15);
    // FK is computed at the q given, not a clamped one
    let mut data = ChainData::new(&panda);
    let a = panda.forward_kinematics(&mut data, &q).unwrap();
    let b = panda
        .forward_kinematics(&mut data, &[0.0, 0.0, 0.0, -0.0698, 0.0, 0.0, 0.0])
        .unwrap();
    assert!(a.distance(&b).0 > 1e-3);

    let jaco = BundledRobot::Jaco2.chain().unwrap();
    let rep = jaco.check_limits(&[0.0; 6]).unwrap();
    let names: Vec<&str> = jaco
        .limit_violations(&[0.0; 6])
        .map(|v| jaco.joint_names()[v.joint].as_str())
        .collect();
    assert_eq!(rep.violations, names.len());
    assert_eq!(
        names,
        ["j2s6s200_joint_2", "j2s6s200_joint_3", "j2s6s200_joint_5"]
    );
    // continuous joints never violate
    let rep = jaco
        .check_limits(&[100.0, PI, PI, 100.0, PI, 100.0])
        .unwrap();
    assert!(rep.is_within(), "{rep:?}");
}
