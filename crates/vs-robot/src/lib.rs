//! # vs-robot
//!
//! Robot arms for visual servoing: serial chains read from URDF files (with
//! urdf-rs), their forward kinematics and geometric Jacobians, and the two
//! camera configurations of the paper, eye-in-hand ([`EyeInHand`]) and
//! eye-to-hand ([`EyeToHand`]), which turn the control law's twist ((14) or
//! (15)) into joint velocities by damped least squares and turn the applied
//! joint velocities back into the camera twist the predictor needs ((16)).
//!
//! Model/data split, as in Pinocchio: a [`Chain`] (or a rig) is immutable; a
//! [`ChainData`] (or [`RigData`]) is its workspace, sized once, so that the
//! per-frame calls allocate nothing.
//!
//! Conventions: `aMb` maps b coordinates to a; twists are linear then angular;
//! Jacobians have their linear rows first; `eJe` maps `q_dot` to the
//! effector's body twist in its own frame ([`JacobianFrame::Tip`]), `bJe` to
//! the tip's velocity in base-aligned axes ([`JacobianFrame::Base`]); metres,
//! radians, seconds. It does not do dynamics, collision or inverse kinematics.
//!
//! Bundled models: UR5, Panda, iiwa 14 and Jaco 2 in [`robots_dir`] (see
//! [`BundledRobot`] and `robots/SOURCES.md` for sources and licences).
//!
//! Paper: N. Cazy, P.-B. Wieber, P. Robuffo Giordano, F. Chaumette, "Visual
//! Servoing when Visual Information is Missing: Experimental Comparison of Visual
//! Feature Prediction Schemes", ICRA 2015.
//!
//! # Example
//!
//! ```
//! use vs_geom::{Pose, Twist};
//! use vs_robot::{Chain, EyeInHand, RigData, robots_dir};
//! # fn main() -> Result<(), vs_robot::RobotError> {
//! let ur5 = Chain::from_urdf_file(robots_dir().join("ur5_robot.urdf"), "base_link", "tool0")?;
//! // a camera 5 cm in front of the flange, and the same mount as the
//! // controller believes it (2 mm, 0.01 rad off)
//! let e_m_c = Pose::from_vector6(&[0.0, 0.0, 0.05, 0.0, 0.0, 0.0])?;
//! let world = EyeInHand::new(ur5.clone(), e_m_c);
//! let controller = EyeInHand::new(ur5, vs_robot::perturb_pose(&e_m_c, 0.002, 0.01, 1)?);
//! let mut data = RigData::new(&world.chain);
//!
//! let mut q = [0.1, -1.2, 1.3, -0.4, 1.5, 0.6];
//! let c_v = Twist::new([0.0, 0.0, 0.05], [0.0, 0.0, 0.1]); // from the control law (14)
//! let mut q_dot = [0.0; 6];
//! let report = controller.joint_velocity(&mut data, &q, &c_v, &mut q_dot)?;
//! assert!(report.limits.is_within() && !report.damped);
//! // what the camera really did (the twist to give the predictor)
//! let c_v_true = world.camera_twist(&mut data, &q, &q_dot)?;
//! assert!((c_v_true.to_vector6() - c_v.to_vector6()).norm() < 0.01);
//! for (qi, vi) in q.iter_mut().zip(&q_dot) {
//!     *qi += 0.04 * vi;
//! }
//! # Ok(()) }
//! ```

mod calibration;
mod chain;
mod compiled;
mod data;
mod dls;
mod error;
mod eye_in_hand;
mod eye_to_hand;
mod joint;
mod kinematics;
mod rig;
mod robots;
pub mod trig;
mod urdf;

pub use calibration::{perturb_pose, perturb_pose_by};
pub use chain::{Chain, LimitReport, LimitViolation};
pub use data::ChainData;
pub use dls::{Damping, DlsInfo, DlsWorkspace, dls_solve, scale_to_velocity_limits};
pub use error::{Result, RobotError};
pub use eye_in_hand::EyeInHand;
pub use eye_to_hand::EyeToHand;
pub use joint::JointType;
pub use kinematics::JacobianFrame;
pub use rig::{JointVelocityReport, RigData};
pub use robots::{BundledRobot, robots_dir};
pub use urdf::{
    MAX_ORIGIN_M, MAX_ORIGIN_RAD, MAX_URDF_BYTES, MAX_URDF_DEPTH, STRING_SOURCE,
    origin_to_isometry, rotation_from_rpy,
};
