//! # vs-mpc
//!
//! Visibility-constrained predictive control for image-based visual
//! servoing, on the prediction models of `vs-predict`: the controller the
//! paper's conclusion points to ("exploit the proposed machinery in the
//! context of Model Predictive Control"), after Allibert, Courtial and
//! Chaumette, "Predictive control for constrained image-based visual
//! servoing", IEEE T-RO 2010.
//!
//! Where the law (14) lets features leave the field of view and then has to
//! predict them, this controller plans the camera twists over a horizon with
//! the same pose model (8) the estimator uses, so that every predicted
//! feature stays inside the image window (with a margin), the velocities
//! within their bounds and, on an arm, the joints within their limits:
//!
//! - the prediction: from the estimator's `cMo_m`, the pose model (8)
//!   integrated exactly, `c_{k+1} M o = exp(-tau u(k)^) c_k M o`, for `Np`
//!   steps of the frame period `tau`, with `Nc` twists (the last one held);
//! - the cost: weighted squared feature errors to `s*` (a terminal weight on
//!   the last step) plus a velocity effort;
//! - the constraints: every predicted feature in the window, the velocity
//!   bounds, the joint velocity and position limits through the map
//!   `q_dot = M c_v` given by the caller (this crate knows no robot);
//! - the solver: sequential quadratic programming on the analytic Jacobian
//!   of the prediction (interaction matrices (3) along the predicted
//!   trajectory, carried by velocity twist matrices and the right Jacobian of
//!   SE(3)), each QP solved by the Goldfarb-Idnani dual active-set method of
//!   [`dual`] (warm-started from the previous QP's active set; the
//!   interior-point solver `clarabel` is kept as the reference, see
//!   [`QpSolver`]), a step
//!   acceptance on an exact penalty merit function, warm starts from the
//!   previous frame's solution shifted by one step;
//! - the fallback: [`Mpc::control`] applies the caller's twist (the law (14)
//!   with prediction) whenever the problem is infeasible or the solver fails,
//!   and says why; never a panic, never a NaN twist.
//!
//! The model ([`Mpc`]: [`MpcConfig`], target, window, period, joint limits) is
//! split from the workspace ([`MpcData`]: warm start, predicted trajectories,
//! the QP's data and the solver, set up once). The formulation, the defaults
//! and the limits are in `docs/vs-mpc.md`.
//!
//! # Example
//!
//! The paper's initial pose, a free-flying camera and the window +-0.12
//! (normalized) of its experiment B: the planned features stay in the window.
//!
//! ```
//! use nalgebra::Point3;
//! use vs_geom::{CameraIntrinsics, ImagePoint, ImageWindow, Pose, project_points};
//! use vs_mpc::{JointLimits, Mpc, MpcConfig, MpcData, MpcInput};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let o_points = vec![
//!     Point3::new(-0.05, -0.05, 0.0), Point3::new(0.05, -0.05, 0.0),
//!     Point3::new(0.05, 0.05, 0.0), Point3::new(-0.05, 0.05, 0.0),
//! ];
//! let cam = CameraIntrinsics::default();
//! let window = ImageWindow::centered_normalized(&cam, 0.12, 0.12)?;
//! let mpc = Mpc::new(MpcConfig::default(), o_points.clone(), cam, window, 0.04, JointLimits::default())?;
//! let mut data = MpcData::new(&mpc)?;
//!
//! let (mut s_star, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
//! project_points(&Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0])?, &o_points, &mut s_star, &mut z)?;
//! let c_m_o = Pose::from_vector6(&[-0.072, -0.035, 1.21, -0.35, 0.34, 0.050])?;
//! let input = MpcInput { c_m_o, s_star: &s_star, s_current: None, joints: None };
//! let sol = mpc.solve(&mut data, &input)?;
//! assert!(sol.c_v.v.z > 0.0); // towards the target
//! assert!(sol.max_violation_px < 1.0); // the plan keeps the features inside
//! let end = data.predicted_feature(10, 0).expect("in range");
//! assert!(window.contains(&cam, &end));
//! # Ok(()) }
//! ```

#[cfg(test)]
mod agreement;
mod assemble;
mod config;
mod data;
pub mod dual;
mod error;
mod horizon;
mod mpc;
mod qp;
pub mod se3_jacobian;
mod solve;

pub use config::{JointLimits, MAX_FRAME_WORK, MpcConfig, QpSolver};
pub use data::{FallbackReason, JointState, MpcData, MpcInput, MpcOutcome, MpcOutput, MpcSolution};
pub use error::{MpcError, Result};
pub use mpc::Mpc;
