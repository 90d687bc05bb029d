//! `vservo`: image-based visual servoing (IBVS) that keeps working when visual
//! features are occluded or leave the field of view.
//!
//! This facade re-exports the layered crates so that a user can depend on one
//! package; each crate can also be used on its own:
//!
//! - [`geom`] (`vs-geom`): poses, twists, theta-u, camera intrinsics, projection,
//!   interaction matrices, pseudo-inverses;
//! - [`predict`] (`vs-predict`): feature prediction (4)(5) and (8), correction (9)
//!   and (10)(11);
//! - [`robot`] (`vs-robot`): URDF serial chains, kinematics, eye-in-hand and
//!   eye-to-hand rigs;
//! - [`control`] (`vs-control`): IBVS control laws (14)(15);
//! - [`vision`] (`vs-vision`): dot detection, tracking and feature
//!   assignment on camera images;
//! - `mpc` (`vs-mpc`, with the cargo feature `mpc`): the visibility-constrained
//!   predictive controller, an SQP over the horizon's small QPs;
//! - `sim` (`vs-sim`, with the cargo feature `sim`): scenarios, the
//!   simulation loop, logs and figures (it brings plotting, parallelism and
//!   the CLI's dependencies, which a control loop does not need).
//!
//! ```
//! use vservo::geom::Pose;
//! let c_m_o = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]).unwrap();
//! assert!((c_m_o.translation().z - 0.5).abs() < 1e-15);
//! ```

pub use vs_control as control;
pub use vs_geom as geom;
#[cfg(feature = "mpc")]
pub use vs_mpc as mpc;
pub use vs_predict as predict;
pub use vs_robot as robot;
#[cfg(feature = "sim")]
pub use vs_sim as sim;
pub use vs_vision as vision;
