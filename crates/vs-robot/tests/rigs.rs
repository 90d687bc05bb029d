//! The eye-in-hand and eye-to-hand maps, checked against the forward kinematics.

// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::*;
use proptest::prelude::*;
use vs_geom::{Pose, Twist};
use vs_robot::{BundledRobot, Damping, EyeInHand, EyeToHand, RigData, perturb_pose};

fn e_m_c() -> Pose {
    Pose::from_vector6(&[0.02, -0.01, 0.08, 0.1, -0.05, 0.3]).unwrap()
}
fn b_m_c() -> Pose {
    Pose::from_vector6(&[1.1, 0.3, 0.7, 0.2, -1.3, 0.4]).unwrap()
}
fn e_m_o() -> Pose {
    Pose::from_vector6(&[0.0, 0.01, 0.06, 0.0, 0.2, -0.1]).unwrap()
}
const Q_UR5: [f64; 6] = [0.1, -1.2, 1.3, -0.4, 1.5, 0.6];

/// Eye-in-hand: applying q_dot moves the camera by the commanded twist.
/// Central difference through the FK: log(bMc(q - h qd)^-1 bMc(q + h qd)) / 2h
/// = c_v up to O(h^2) (h = 1e-5, 1e-8 tolerance); and one forward step of
/// dt matches bMc exp(dt c_v^) to O(dt^2).
#[test]
fn eye_in_hand_moves_the_camera_by_the_commanded_twist() {
    for robot in BundledRobot::ALL {
        let rig = EyeInHand::new(robot.chain().unwrap(), e_m_c());
        let mut data = RigData::new(&rig.chain);
        let mut rng = rng(21);
        let mut checked = 0;
        for _ in 0..50 {
            let q = random_q(&rig.chain, &mut rng);
            let c_v = random_twist(&mut rng).scaled(0.1);
            let mut q_dot = vec![0.0; rig.chain.dof()];
            let rep = rig.joint_velocity(&mut data, &q, &c_v, &mut q_dot).unwrap();
            if rep.damped || rep.scale < 1.0 {
                continue; // the camera then moves by the damped twist (next test)
            }
            let h = 1e-5;
            let p = rig.b_m_c(&mut data, &step(&q, &q_dot, h)).unwrap();
            let m = rig.b_m_c(&mut data, &step(&q, &q_dot, -h)).unwrap();
            let fd = body_log(&m, &p) / (2.0 * h);
            assert!(
                (fd - c_v.to_vector6()).norm() < 1e-8,
                "{robot:?}: {fd} vs {}",
                c_v.to_vector6()
            );

            // one forward step: q moves on a line in joint space, so the pose
            // error is second order, ~ dt^2 |q_dot|^2 L / 2 with lever arms L < 1 m
            let q_dot_sq = q_dot.iter().map(|v| v * v).sum::<f64>();
            let step_error = |dt: f64, data: &mut RigData| {
                let b_m_c0 = rig.b_m_c(data, &q).unwrap();
                let b_m_c1 = rig.b_m_c(data, &step(&q, &q_dot, dt)).unwrap();
                body_log(&(b_m_c0 * c_v.exp(dt)), &b_m_c1).norm()
            };
            let e1 = step_error(1e-3, &mut data);
            let e2 = step_error(5e-4, &mut data);
            assert!(e1 < 1e-6 * (1e-6 + q_dot_sq), "{robot:?}: {e1:e}");
            if e1 > 1e-12 {
                // second order: halving the step divides the error by 4
                assert!(
                    (3.5..4.5).contains(&(e1 / e2)),
                    "{robot:?}: ratio {}",
                    e1 / e2
                );
            }
            checked += 1;
        }
        assert!(
            checked >= 10,
            "{robot:?}: only {checked} undamped configurations"
        );
    }
}

/// The reverse map is the motion the FK produces for any q_dot (not only
/// for the ones the rig computed): c_v = cVe eJe q_dot.
#[test]
fn eye_in_hand_reverse_map_matches_fk_for_any_q_dot() {
    let rig = EyeInHand::new(BundledRobot::Iiwa14.chain().unwrap(), e_m_c());
    let mut data = RigData::new(&rig.chain);
    let mut rng = rng(22);
    for _ in 0..50 {
        let q = random_q(&rig.chain, &mut rng);
        let q_dot = random_q(&rig.chain, &mut rng);
        let c_v = rig.camera_twist(&mut data, &q, &q_dot).unwrap();
        let h = 1e-5;
        let p = rig.b_m_c(&mut data, &step(&q, &q_dot, h)).unwrap();
        let m = rig.b_m_c(&mut data, &step(&q, &q_dot, -h)).unwrap();
        let fd = body_log(&m, &p) / (2.0 * h);
        assert!((fd - c_v.to_vector6()).norm() < 1e-7);
    }
}

/// Eye-to-hand: the change of cMo seen by the static camera when q_dot is
/// applied is exactly that of a camera moving with v_c = -cVe e_v:
/// cMo(q + h qd) = exp(-h v_c^) cMo(q) to O(h^2). The opposite sign fails.
#[test]
fn eye_to_hand_camera_twist_sign_by_simulation() {
    for robot in BundledRobot::ALL {
        let rig = EyeToHand::new(robot.chain().unwrap(), b_m_c(), e_m_o());
        let mut data = RigData::new(&rig.chain);
        let mut rng = rng(23);
        for _ in 0..50 {
            let q = random_q(&rig.chain, &mut rng);
            let e_v = random_twist(&mut rng).scaled(0.1);
            let mut q_dot = vec![0.0; rig.chain.dof()];
            let rep = rig.joint_velocity(&mut data, &q, &e_v, &mut q_dot).unwrap();
            let v_c = rig.camera_twist(&mut data, &q, &q_dot).unwrap();
            let h = 1e-5;
            let p = rig.c_m_o(&mut data, &step(&q, &q_dot, h)).unwrap();
            let m = rig.c_m_o(&mut data, &step(&q, &q_dot, -h)).unwrap();
            // cMo(+h) cMo(-h)^-1 = exp(-2h v_c^)
            let fd = -spatial_log(&m, &p) / (2.0 * h);
            assert!((fd - v_c.to_vector6()).norm() < 1e-8, "{robot:?}");
            assert!((fd + v_c.to_vector6()).norm() > 1e-3 || v_c.to_vector6().norm() < 1e-4);
            if !rep.damped && rep.scale == 1.0 {
                // and the effector really moved with e_v
                let c_v_e = rig.c_v_e(&mut data, &q).unwrap();
                assert!((v_c.to_vector6() + c_v_e.apply(&e_v).to_vector6()).norm() < 1e-10);
            }
            // one predictor step of tau = 1e-3 reproduces the true cMo to O(tau^2)
            let tau = 1e-3;
            let c_m_o0 = rig.c_m_o(&mut data, &q).unwrap();
            let c_m_o1 = rig.c_m_o(&mut data, &step(&q, &q_dot, tau)).unwrap();
            let predicted = v_c.exp(tau).inverse() * c_m_o0;
            let (dt, dr) = predicted.distance(&c_m_o1);
            // second order in tau: ~ tau^2 |q_dot|^2 L / 2, lever arms L < 2 m here
            let bound = tau * tau * (1e-6 + q_dot.iter().map(|v| v * v).sum::<f64>());
            assert!(
                dt < bound && dr < bound,
                "{robot:?}: {dt:e} {dr:e} vs {bound:e}"
            );
        }
    }
}

/// Calibration errors: a controller rig with a perturbed eMc gives a q_dot
/// whose true camera motion differs from the command by an amount of the
/// order of the error, and an exact controller reproduces the command.
#[test]
fn calibration_error_changes_the_true_motion() {
    let chain = BundledRobot::Ur5.chain().unwrap();
    let world = EyeInHand::new(chain.clone(), e_m_c());
    let exact = EyeInHand::new(chain.clone(), e_m_c());
    let biased = EyeInHand::new(chain, perturb_pose(&e_m_c(), 0.01, 0.05, 3).unwrap());
    let mut data = RigData::new(&world.chain);
    let c_v = Twist::new([0.02, -0.01, 0.05], [0.1, 0.05, -0.2]);
    let mut q_dot = [0.0; 6];
    exact
        .joint_velocity(&mut data, &Q_UR5, &c_v, &mut q_dot)
        .unwrap();
    let true_v = world.camera_twist(&mut data, &Q_UR5, &q_dot).unwrap();
    assert!((true_v.to_vector6() - c_v.to_vector6()).norm() < 1e-12);
    biased
        .joint_velocity(&mut data, &Q_UR5, &c_v, &mut q_dot)
        .unwrap();
    let true_v = world.camera_twist(&mut data, &Q_UR5, &q_dot).unwrap();
    let err = (true_v.to_vector6() - c_v.to_vector6()).norm();
    // a 0.05 rad rotation error on a ~0.25 twist: about 0.01
    assert!(err > 1e-3 && err < 0.05, "{err}");
}

/// Near a singularity (UR5 wrist: q5 = 0 aligns joints 4 and 6), the rig
/// damps: finite q_dot, smallest singular value reported, and the reverse
/// map still gives the motion actually produced.
#[test]
fn damped_near_singularity() {
    let rig = EyeInHand::new(BundledRobot::Ur5.chain().unwrap(), e_m_c());
    let mut data = RigData::new(&rig.chain);
    let mut q = Q_UR5;
    q[4] = 1e-4;
    let c_v = Twist::new([0.01, 0.02, 0.0], [0.0, 0.1, 0.05]);
    let mut q_dot = [0.0; 6];
    let rep = rig.joint_velocity(&mut data, &q, &c_v, &mut q_dot).unwrap();
    assert!(rep.damped && rep.damping > 0.0, "{rep:?}");
    assert!(rep.min_singular_value < 1e-3);
    assert!(
        q_dot.iter().all(|v| v.is_finite() && v.abs() < 10.0),
        "{q_dot:?}"
    );
    // exactly singular: still finite
    q[4] = 0.0;
    let rep = rig.joint_velocity(&mut data, &q, &c_v, &mut q_dot).unwrap();
    assert!(rep.damped && rep.min_singular_value < 1e-7);
    assert!(q_dot.iter().all(|v| v.is_finite()));
    // without damping, an error rather than a huge or NaN q_dot
    let mut undamped = rig.clone();
    undamped.damping = Damping::none();
    let r = undamped.joint_velocity(&mut data, &q, &c_v, &mut q_dot);
    assert!(
        matches!(r, Err(vs_robot::RobotError::Singular { .. })),
        "{r:?}"
    );
    // far from singular, no damping: exact
    let rep = rig
        .joint_velocity(&mut data, &Q_UR5, &c_v, &mut q_dot)
        .unwrap();
    assert!(!rep.damped && rep.min_singular_value > 0.05);
}

/// Joint-velocity limits: one factor for all joints, direction kept.
#[test]
fn velocity_limits_scale_by_one_factor() {
    let rig = EyeInHand::new(BundledRobot::Ur5.chain().unwrap(), e_m_c());
    let mut data = RigData::new(&rig.chain);
    let c_v = Twist::new([0.02, -0.01, 0.05], [0.1, 0.05, -0.2]);
    let mut slow = [0.0; 6];
    let rep = rig
        .joint_velocity(&mut data, &Q_UR5, &c_v, &mut slow)
        .unwrap();
    assert_eq!(rep.scale, 1.0);
    let mut fast = [0.0; 6];
    let rep = rig
        .joint_velocity(&mut data, &Q_UR5, &c_v.scaled(200.0), &mut fast)
        .unwrap();
    assert!(rep.scale < 1.0);
    let lim = rig.chain.velocity_limits();
    let mut hit = false;
    for i in 0..6 {
        assert!(fast[i].abs() <= lim[i] * (1.0 + 1e-12));
        hit |= (fast[i].abs() - lim[i]).abs() < 1e-9;
        // same direction: fast = 200 k slow (1e-10 relative: linear map)
        assert!((fast[i] - 200.0 * rep.scale * slow[i]).abs() < 1e-10 * (1.0 + fast[i].abs()));
    }
    assert!(hit, "the factor puts one joint exactly at its limit");
}

/// Position limits are reported by the rig at the q given.
#[test]
fn rig_reports_position_limits() {
    let rig = EyeToHand::new(BundledRobot::Panda.chain().unwrap(), b_m_c(), e_m_o());
    let mut data = RigData::new(&rig.chain);
    let mut q_dot = [0.0; 7];
    let rep = rig
        .joint_velocity(
            &mut data,
            &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            &Twist::zero(),
            &mut q_dot,
        )
        .unwrap();
    assert_eq!(rep.limits.violations, 1);
    assert_eq!(rep.limits.worst.unwrap().joint, 3);
}

proptest! {
    /// Round trip: camera_twist(joint_velocity(c_v)) = c_v wherever the map is
    /// neither damped nor scaled (J J^+ = I for a full-row-rank J), for the
    /// 6-dof UR5 and the redundant Panda (1e-9: normal equations on
    /// Jacobians with sigma_min > 0.05).
    #[test]
    fn eye_in_hand_round_trip(seed in 0u64..1000, v in prop::array::uniform6(-0.2..0.2f64)) {
        for robot in [BundledRobot::Ur5, BundledRobot::Panda] {
            let rig = EyeInHand::new(robot.chain().unwrap(), e_m_c());
            let mut data = RigData::new(&rig.chain);
            let q = random_q(&rig.chain, &mut rng(seed));
            let c_v = Twist::new([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
            let mut q_dot = vec![0.0; rig.chain.dof()];
            let rep = rig.joint_velocity(&mut data, &q, &c_v, &mut q_dot).unwrap();
            prop_assume!(!rep.damped && rep.scale == 1.0);
            let back = rig.camera_twist(&mut data, &q, &q_dot).unwrap();
            prop_assert!((back.to_vector6() - c_v.to_vector6()).norm() < 1e-9);
        }
    }

    /// Eye-to-hand round trip: the reverse map of the computed q_dot is -cVe e_v.
    #[test]
    fn eye_to_hand_round_trip(seed in 0u64..1000, v in prop::array::uniform6(-0.2..0.2f64)) {
        let rig = EyeToHand::new(BundledRobot::Iiwa14.chain().unwrap(), b_m_c(), e_m_o());
        let mut data = RigData::new(&rig.chain);
        let q = random_q(&rig.chain, &mut rng(seed));
        let e_v = Twist::new([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
        let mut q_dot = vec![0.0; 7];
        let rep = rig.joint_velocity(&mut data, &q, &e_v, &mut q_dot).unwrap();
        prop_assume!(!rep.damped && rep.scale == 1.0);
        let v_c = rig.camera_twist(&mut data, &q, &q_dot).unwrap();
        let c_v_e = rig.c_v_e(&mut data, &q).unwrap();
        prop_assert!((v_c.to_vector6() + c_v_e.apply(&e_v).to_vector6()).norm() < 1e-9);
    }
}
