//! A user's own eye-to-hand loop: a static camera watches a target carried by a
//! UR5 (the paper's non-coplanar 4-point target, IV-C). The law (15) gives the
//! effector twist; the predictor is fed the equivalent camera twist
//! `v_c = -cVe v_e` of the target's motion (`EyeToHand::camera_twist`), with an
//! image prediction (4)(5) and image + pose correction (11).
//!
//! Run: `cargo run --release --example eye_to_hand_loop`

use nalgebra::Point3;
use vs_control::{Ibvs, IbvsConfig, IbvsData, Mount, Status, StopOutcome, StopRule, Task};
use vs_geom::{Pose, project_point};
use vs_predict::{Estimator, EstimatorData, Measurements, Motion, Scheme};
use vs_robot::{BundledRobot, EyeToHand, RigData};

type Error = Box<dyn std::error::Error>;

fn main() -> Result<(), Error> {
    let period = 0.04;
    let o_points: Vec<Point3<f64>> = [
        (0.0, 0.023, -0.134),
        (0.0, 0.023, -0.247),
        (-0.057, 0.0, -0.132),
        (-0.057, -0.113, -0.13),
    ]
    .iter()
    .map(|&(x, y, z)| Point3::new(x, y, z))
    .collect();
    let chain = BundledRobot::Ur5.chain()?;
    let e_m_o = Pose::from_vector6(&[0.0, 0.0, 0.25, 0.0, 0.0, 0.0])?;
    let mut q = [0.0, -1.9, 1.9, -1.57, -1.57, 0.0];

    // Place the static camera so that the target starts at the paper's x(t0).
    let mut data = RigData::new(&chain);
    let b_m_e0 = chain.forward_kinematics(&mut data.chain, &q)?;
    let c_m_o0 = Pose::from_vector6(&[0.307, -0.522, 0.753, -1.155, -0.776, -0.977])?;
    let rig = EyeToHand::new(chain, b_m_e0 * e_m_o * c_m_o0.inverse(), e_m_o);

    let desired = Pose::from_vector6(&[0.0747, 0.1514, 0.6083, -1.155, -0.776, -0.977])?;
    let ibvs = Ibvs::new(
        IbvsConfig::default(),
        vec![Task::from_pose(&desired, &o_points)?],
        StopRule {
            eps: 1e-4,
            ..StopRule::default()
        },
    )?;
    let estimator = Estimator::new(o_points.clone(), Scheme::IMAGE_PRED_POSE_CORR)?;
    let mut est = EstimatorData::new(
        &estimator,
        &Pose::from_vector6(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0])?,
    )?;
    let mut law = IbvsData::new(&ibvs);
    let mut meas = Measurements::new(4);
    let mut q_dot = [0.0; 6];

    for k in 0..3000 {
        // the tracker: every point in front of the camera is seen
        let c_m_o = rig.c_m_o(&mut data, &q)?;
        for (i, o_p) in o_points.iter().enumerate() {
            match project_point(&c_m_o, o_p, i) {
                Ok((si, _)) => meas.set(i, si),
                Err(_) => meas.hide(i),
            }
        }
        estimator.correct(&mut est, &meas)?;
        // (15): the effector twist, with eVc from the calibration and FK
        let e_v_c = rig.c_v_e(&mut data, &q)?.inverse();
        let mount = Mount::EyeToHand { e_v_c: &e_v_c };
        let out = ibvs.control(&mut law, est.estimate(), k as f64 * period, mount)?;
        if let Status::Finished(outcome) = out.status {
            println!("frame {k}: {outcome:?}, ||e|| = {:.2e}", out.error_norm);
            return match outcome {
                StopOutcome::Converged => Ok(()),
                other => Err(format!("servo ended with {other:?}").into()),
            };
        }
        rig.joint_velocity(&mut data, &q, &out.twist, &mut q_dot)?;
        // the twist the predictor needs: the camera motion equivalent to the
        // target's, v_c = -cVe v_e (first order, from the joint velocity sent)
        let c_v = rig.camera_twist(&mut data, &q, &q_dot)?;
        for (qi, vi) in q.iter_mut().zip(&q_dot) {
            *qi += period * vi;
        }
        estimator.predict(&mut est, &Motion::Twist { c_v, tau: period })?;
        if k % 100 == 0 {
            println!("frame {k:4}: ||e|| = {:.3e}", out.error_norm);
        }
    }
    Err("no convergence in 3000 frames".into())
}
