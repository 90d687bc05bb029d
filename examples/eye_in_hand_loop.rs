//! A user's own eye-in-hand loop with the crates used directly (no `vs-sim`):
//! a UR5 with a camera on its flange servoes to a 4-point target whose features
//! leave a reduced field of view, predicted meanwhile with the pose model (8)
//! and corrected with (10)(11) whenever they are seen.
//!
//! `Robot` and `Tracker` below stand in for your robot driver and your feature
//! tracker: replace them, keep the calls in `main` in the same order.
//!
//! Run: `cargo run --release --example eye_in_hand_loop`

use nalgebra::Point3;
use vs_control::{Ibvs, IbvsConfig, IbvsData, Mount, Status, StopOutcome, StopRule, Task};
use vs_geom::{CameraIntrinsics, ImageWindow, Pose, project_point};
use vs_predict::{Estimator, EstimatorData, Measurements, Motion, Scheme};
use vs_robot::{BundledRobot, EyeInHand, RigData};

type Error = Box<dyn std::error::Error>;

/// Stand-in for the robot driver: joint velocities in, joint positions out.
struct Robot {
    q: [f64; 6],
}

impl Robot {
    fn send_joint_velocity(&mut self, q_dot: &[f64], period: f64) {
        for (q, v) in self.q.iter_mut().zip(q_dot) {
            *q += period * v;
        }
    }
    fn read_joint_positions(&self) -> [f64; 6] {
        self.q
    }
}

/// Stand-in for the tracker: it knows where the target truly is and reports
/// the points inside its field of view, in pixels.
struct Tracker {
    camera: CameraIntrinsics,
    fov: ImageWindow,
    o_points: Vec<Point3<f64>>,
    b_m_o: Pose,
}

impl Tracker {
    fn measure(&self, b_m_c: &Pose, meas: &mut Measurements) {
        let c_m_o = b_m_c.inv_mul(&self.b_m_o);
        for (i, o_p) in self.o_points.iter().enumerate() {
            match project_point(&c_m_o, o_p, i) {
                Ok((s, _)) if self.fov.contains(&self.camera, &s) => {
                    let pixel = self.camera.to_pixel(&s); // what a real tracker returns
                    meas.set(i, self.camera.to_normalized(&pixel));
                }
                _ => meas.hide(i),
            }
        }
    }
}

fn main() -> Result<(), Error> {
    let period = 0.04;
    let camera = CameraIntrinsics::default();
    let o_points: Vec<Point3<f64>> = [(-0.05, -0.05), (0.05, -0.05), (0.05, 0.05), (-0.05, 0.05)]
        .iter()
        .map(|&(x, y)| Point3::new(x, y, 0.0))
        .collect();

    // --- models, built once -------------------------------------------------
    let rig = EyeInHand::new(
        BundledRobot::Ur5.chain()?,
        Pose::from_vector6(&[0.0, 0.0, 0.05, 0.0, 0.0, 0.0])?, // eMc from hand-eye calibration
    );
    let estimator = Estimator::new(o_points.clone(), Scheme::POSE_PRED_POSE_CORR)?;
    let desired = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0])?;
    let ibvs = Ibvs::new(
        IbvsConfig::default(), // lambda = 0.5, DESIRED Lhat, PREDICT missing features
        vec![Task::from_pose(&desired, &o_points)?],
        StopRule {
            eps: 5e-5,
            ..StopRule::default()
        },
    )?;

    // --- workspaces, sized once: nothing below allocates per frame ----------
    let mut rig_data = RigData::new(&rig.chain);
    let initial_guess = Pose::from_vector6(&[0.0, 0.0, 2.0, 0.0, 0.0, 0.79])?; // x_m(t0)
    let mut est_data = EstimatorData::new(&estimator, &initial_guess)?;
    let mut law_data = IbvsData::new(&ibvs);
    let mut meas = Measurements::new(o_points.len());
    let mut q_dot = [0.0; 6];

    // --- the stand-ins (the world) -------------------------------------------
    let mut robot = Robot {
        q: [0.0, -1.9, 1.9, -1.57, -1.57, 0.0],
    };
    let b_m_c0 = rig.b_m_c(&mut rig_data, &robot.read_joint_positions())?;
    let tracker = Tracker {
        camera,
        fov: ImageWindow::centered_normalized(&camera, 0.12, 0.12)?,
        o_points,
        b_m_o: b_m_c0 * Pose::from_vector6(&[-0.072, -0.035, 1.21, -0.35, 0.34, 0.050])?,
    };

    let mut predicted_frames = 0;
    for k in 0..2000 {
        let t = k as f64 * period;
        // where the camera is, from the encoders and the calibrated eMc
        let b_m_c0 = rig.b_m_c(&mut rig_data, &robot.read_joint_positions())?;
        // 1. measure: this frame's features (hidden where the tracker lost them)
        tracker.measure(&b_m_c0, &mut meas);
        // 2. correct the models with them, (9) or (10)(11)
        estimator.correct(&mut est_data, &meas)?;
        // 3. estimate: per feature the measurement, or the prediction where it
        //    is missing, its depth Z_m and the flag
        let features = est_data.estimate();
        let n_measured = features.n_measured();
        if n_measured < features.len() {
            predicted_frames += 1;
        }
        // 4. control, eq (14): the camera twist c_v
        let out = ibvs.control(&mut law_data, features, t, Mount::EyeInHand)?;
        if let Status::Finished(outcome) = out.status {
            println!(
                "frame {k}: {outcome:?}, ||e|| = {:.2e}, {predicted_frames} frames with predicted features",
                out.error_norm
            );
            return match outcome {
                StopOutcome::Converged => Ok(()),
                other => Err(format!("servo ended with {other:?}").into()),
            };
        }
        // 5. the rig: joint velocities q_dot = eJe^+ eVc c_v, sent to the robot
        rig.joint_velocity(
            &mut rig_data,
            &robot.read_joint_positions(),
            &out.twist,
            &mut q_dot,
        )?;
        robot.send_joint_velocity(&q_dot, period);
        // 6. predict with the camera displacement c0Mc1 the encoders measured
        let b_m_c1 = rig.b_m_c(&mut rig_data, &robot.read_joint_positions())?;
        let c0_m_c1 = b_m_c0.inv_mul(&b_m_c1);
        estimator.predict(&mut est_data, &Motion::Displacement { c0_m_c1 })?;
        if k % 100 == 0 {
            println!(
                "frame {k:4}: ||e|| = {:.3e}, {n_measured} of 4 features measured",
                out.error_norm
            );
        }
    }
    Err("no convergence in 2000 frames".into())
}
