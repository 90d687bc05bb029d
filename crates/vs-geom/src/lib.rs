//! # vs-geom
//!
//! Camera geometry for image-based visual servoing: rigid poses `aMb`, velocity
//! twists and the exponential map of SE(3), theta-u rotations, velocity twist
//! matrices `aVb`, pinhole intrinsics and image windows, the projection of
//! object points, the interaction matrices of the paper (eqs (3), (6), (7)), the
//! kinematics of the pose 6-vector (eq (8) with its frames made consistent), and
//! pseudo-inverses and least squares with explicit thresholds, and the
//! vectorised kernels of the per-frame path over points stored as separate
//! arrays ([`kernels`]).
//!
//! It is the vocabulary of the other `vs-*` crates; it holds no state and knows
//! nothing of prediction, robots or control.
//!
//! Conventions (see `docs/conventions.md`): `aMb` maps b coordinates to a,
//! `aP = aMb bP`; a twist is linear then angular; the camera twist is expressed in
//! the camera frame; features are normalized coordinates `(X/Z, Y/Z)`, pixels only
//! at the boundary (`u = u0 + px x`); metres, radians, seconds.
//!
//! Paper: N. Cazy, P.-B. Wieber, P. Robuffo Giordano, F. Chaumette, "Visual
//! Servoing when Visual Information is Missing: Experimental Comparison of Visual
//! Feature Prediction Schemes", ICRA 2015.
//!
//! # Example
//!
//! ```
//! use nalgebra::Point3;
//! use vs_geom::{Pose, Twist, ImagePoint, project_points, NormalEquations, FAST_PATH_MIN_PIVOT_RATIO};
//! # fn main() -> Result<(), vs_geom::GeomError> {
//! // the paper's target (10 cm square) and its true pose x(t0)
//! let o_points = [
//!     Point3::new(-0.05, -0.05, 0.0), Point3::new(0.05, -0.05, 0.0),
//!     Point3::new(0.05, 0.05, 0.0), Point3::new(-0.05, 0.05, 0.0),
//! ];
//! let c_m_o = Pose::from_vector6(&[-0.072, -0.035, 1.21, -0.35, 0.34, 0.050])?;
//! let mut s = [ImagePoint::default(); 4];
//! let mut z = [0.0; 4];
//! project_points(&c_m_o, &o_points, &mut s, &mut z)?;
//!
//! // the camera moves for 40 ms: the target is now at exp(-tau v^) cMo
//! let c_v = Twist::new([0.01, 0.0, 0.02], [0.0, 0.05, 0.0]);
//! let c_m_o_next = c_v.exp(0.04).inverse() * c_m_o;
//! let mut s_next = [ImagePoint::default(); 4];
//! project_points(&c_m_o_next, &o_points, &mut s_next, &mut z)?;
//!
//! // one Gauss-Newton step recovers the displacement from the image motion
//! let mut ne = NormalEquations::new();
//! for i in 0..4 {
//!     ne.add_point(&s[i], z[i], [s_next[i].x - s[i].x, s_next[i].y - s[i].y]);
//! }
//! let delta = ne.solve(FAST_PATH_MIN_PIVOT_RATIO).expect("4 points constrain the pose");
//! assert!((delta - c_v.to_vector6() * 0.04).norm() < 1e-4);
//! # Ok(()) }
//! ```

#[macro_use]
mod error;
mod camera;
mod features;
mod interaction;
pub mod kernels;
mod ldlt6;
mod normal_equations;
mod pinv;
mod pnp;
mod pose;
mod projection;
mod robust;
pub mod series;
mod theta_u;
mod twist;
mod velocity_twist;

pub use camera::{CameraIntrinsics, ImagePoint, ImageWindow, Pixel};
pub use error::{GeomError, Result};
pub use features::{FeatureEstimate, FeatureState, FeaturesMut, FeaturesRef};
pub use interaction::{
    c_m_o_rate, depth_interaction, l_omega, l_x_c_m_o, l_x_o_m_c, o_m_c_rate, point_interaction,
    stack_depth_interaction, stack_point_interaction,
};
pub use kernels::projection::MIN_DEPTH;
pub use ldlt6::{IllConditioned, ldlt_solve6};
pub use normal_equations::{FAST_PATH_MIN_PIVOT_RATIO, NormalEquations};
pub use pinv::{DEFAULT_RCOND, PinvWorkspace, pinv, pinv_8x6};
pub use pnp::{MAX_PNP_SOLUTIONS, PnpSolution, PnpSolutions, Refined, refine_pose, solve_pnp};
pub use pose::Pose;
pub use projection::{project_point, project_points, project_points_soa};
pub use robust::{DEFAULT_MIN_SCALE, HUBER_C, MAD_TO_SIGMA, MEstimator, RobustWeights, TUKEY_C};
pub use theta_u::{
    quaternion_from_theta_u, rotation_from_theta_u, theta_u_from_quaternion, theta_u_from_rotation,
};
pub use twist::Twist;
pub use velocity_twist::VelocityTwistMatrix;

/// Re-export of nalgebra, so that users get the matching version.
pub use nalgebra;
