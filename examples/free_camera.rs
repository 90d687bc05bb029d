//! The smallest loop: a free-flying camera (no robot), the paper's experiment
//! IV-B. The features leave a +-0.12 field of view; prediction in the pose (8)
//! with image-only correction (9) drifts, with image and pose correction (11)
//! it does not. Both schemes run side by side.
//!
//! Run: `cargo run --release --example free_camera`

use nalgebra::Point3;
use vs_control::{Ibvs, IbvsConfig, IbvsData, Mount, Status, StopRule, Task};
use vs_geom::{CameraIntrinsics, ImagePoint, ImageWindow, Pose, project_points};
use vs_predict::{Estimator, EstimatorData, Measurements, Motion, Scheme};

type Error = Box<dyn std::error::Error>;

/// Runs the loop and returns (converged, final distance to the desired pose in m).
fn servo(scheme: Scheme) -> Result<(bool, f64), Error> {
    let tau = 0.04;
    let camera = CameraIntrinsics::default();
    let fov = ImageWindow::centered_normalized(&camera, 0.12, 0.12)?;
    let o_points: Vec<Point3<f64>> = [(-0.05, -0.05), (0.05, -0.05), (0.05, 0.05), (-0.05, 0.05)]
        .iter()
        .map(|&(x, y)| Point3::new(x, y, 0.0))
        .collect();
    let desired = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0])?;
    let ibvs = Ibvs::new(
        IbvsConfig::default(),
        vec![Task::from_pose(&desired, &o_points)?],
        StopRule {
            eps: 5e-5,
            max_iterations: 1500,
            ..StopRule::default()
        },
    )?;
    let estimator = Estimator::new(o_points.clone(), scheme)?;
    let mut est = EstimatorData::new(
        &estimator,
        &Pose::from_vector6(&[0.0, 0.0, 2.0, 0.0, 0.0, 0.79])?,
    )?;
    let mut law = IbvsData::new(&ibvs);
    let mut meas = Measurements::new(4);
    let mut c_m_o = Pose::from_vector6(&[-0.072, -0.035, 1.21, -0.35, 0.34, 0.050])?; // the truth
    let (mut s_true, mut z_true) = ([ImagePoint::default(); 4], [0.0; 4]);
    let mut k = 0usize;
    loop {
        project_points(&c_m_o, &o_points, &mut s_true, &mut z_true)?;
        for i in 0..4 {
            if fov.contains(&camera, &s_true[i]) {
                meas.set(i, s_true[i]);
            } else {
                meas.hide(i);
            }
        }
        estimator.correct(&mut est, &meas)?;
        let out = ibvs.control(&mut law, est.estimate(), k as f64 * tau, Mount::EyeInHand)?;
        if let Status::Finished(outcome) = out.status {
            let (dt, _) = c_m_o.distance(&desired);
            println!(
                "{:24} frame {k}: {outcome:?}, {dt:.3e} m from the desired pose",
                scheme.name()
            );
            return Ok((outcome == vs_control::StopOutcome::Converged, dt));
        }
        // the camera moves exactly: cMo <- exp(-tau v) cMo (ViSP's simulated camera)
        c_m_o = out.twist.exp(tau).inverse() * c_m_o;
        if let Err(e) = estimator.predict(
            &mut est,
            &Motion::Twist {
                c_v: out.twist,
                tau,
            },
        ) {
            // the drifting model put a point behind its camera: the scheme failed
            let (dt, _) = c_m_o.distance(&desired);
            println!(
                "{:24} frame {k}: prediction failed ({e}), {dt:.3e} m from the desired pose",
                scheme.name()
            );
            return Ok((false, dt));
        }
        k += 1;
    }
}

fn main() -> Result<(), Error> {
    let (ok_11, d_11) = servo(Scheme::POSE_PRED_POSE_CORR)?;
    let (ok_9, d_9) = servo(Scheme::POSE_PRED_IMAGE_CORR)?;
    if !ok_11 || d_11 > 1e-3 {
        return Err("correction (11) should converge".into());
    }
    if ok_9 && d_9 < 1e-2 {
        return Err("correction (9) was expected to drift".into());
    }
    println!("(11) converges; (9) drifts, as in the paper's Figs 2 and 3");
    Ok(())
}
