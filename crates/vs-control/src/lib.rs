//! # vs-control
//!
//! Image-based visual servoing laws that keep working when features are
//! missing: the eye-in-hand law (14) and the eye-to-hand law (15) of the paper,
//!
//! `c_v = -lambda Lhat^+ (s - s*)`,  `e_v = lambda eVc Lhat^+ (s - s*)`,
//!
//! with ViSP's interaction-matrix choices (`Desired`, `Current`, `Mean`), an
//! SVD pseudo-inverse with a threshold or damped least squares, three policies
//! for unmeasured features (`Predict`, the paper's; `Drop` and `Weight`, the
//! baselines it is compared with), constant or adaptive gains, saturation that
//! keeps the direction, an optional continuity term at task starts, and task
//! sequences with stop outcomes.
//!
//! It does not predict features (that is `vs-predict`) nor move robots
//! (`vs-robot`): it takes `vs-geom` types, the estimator's per-feature values
//! `s`, depths `Z` and measured flags as a `vs_geom::FeaturesRef`, and the
//! camera's [`Mount`].
//!
//! The model ([`Ibvs`]: configuration, tasks, `L*` and its inverse computed
//! once) is split from the workspace ([`IbvsData`]: sequence state and buffers
//! sized once); a frame's law allocates nothing.
//!
//! Paper: N. Cazy, P.-B. Wieber, P. Robuffo Giordano, F. Chaumette, "Visual
//! Servoing when Visual Information is Missing: Experimental Comparison of Visual
//! Feature Prediction Schemes", ICRA 2015.
//!
//! # Example
//!
//! A free-flying camera servoed from the paper's initial pose to the target
//! centred 0.5 m in front of it:
//!
//! ```
//! use nalgebra::Point3;
//! use vs_control::{Ibvs, IbvsConfig, IbvsData, Mount, Status, StopOutcome, StopRule, Task};
//! use vs_geom::{FeatureState, ImagePoint, Pose, project_points};
//! # fn main() -> Result<(), vs_control::ControlError> {
//! let o_points = [
//!     Point3::new(-0.05, -0.05, 0.0), Point3::new(0.05, -0.05, 0.0),
//!     Point3::new(0.05, 0.05, 0.0), Point3::new(-0.05, 0.05, 0.0),
//! ];
//! let c_m_o_star = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0])?;
//! let task = Task::from_pose(&c_m_o_star, &o_points)?;
//! let config = IbvsConfig::default(); // DESIRED, PREDICT, lambda = 0.5
//! let stop = StopRule { eps: 1e-4, ..Default::default() };
//! let ibvs = Ibvs::new(config, vec![task], stop)?;
//! let mut data = IbvsData::new(&ibvs);
//!
//! let mut c_m_o = Pose::from_vector6(&[-0.072, -0.035, 1.21, -0.35, 0.34, 0.050])?;
//! let (mut s, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
//! let mut features = FeatureState::new(4);
//! let tau = 0.04;
//! let mut k = 0;
//! let outcome = loop {
//!     project_points(&c_m_o, &o_points, &mut s, &mut z)?;
//!     features.fill_from(&s, &z, &[true; 4])?;
//!     let out = ibvs.control(&mut data, features.view(), k as f64 * tau, Mount::EyeInHand)?;
//!     if let Status::Finished(outcome) = out.status {
//!         break outcome;
//!     }
//!     // the camera moves by exp(tau v^): the target is at exp(-tau v^) cMo
//!     c_m_o = out.twist.exp(tau).inverse() * c_m_o;
//!     k += 1;
//! };
//! assert_eq!(outcome, StopOutcome::Converged);
//! let (dt, dr) = c_m_o.distance(&c_m_o_star);
//! assert!(dt < 1e-3 && dr < 1e-2);
//! # Ok(()) }
//! ```

mod config;
mod data;
mod error;
mod gain;
mod ibvs;
mod law;
mod mount;
mod sums;
mod task;
mod weight;

pub use config::{IbvsConfig, InteractionChoice, Inverse, MissingPolicy};
pub use data::IbvsData;
pub use error::{ControlError, Result};
pub use gain::Gain;
pub use ibvs::Ibvs;
pub use law::{ControlOutput, LawSolve};
pub use mount::Mount;
pub use task::{Status, StopOutcome, StopRule, Task};
pub use weight::visibility_weight;
