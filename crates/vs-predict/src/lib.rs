//! # vs-predict
//!
//! Visual feature prediction and correction for image-based visual servoing
//! when features are missing: the models, the prediction between frames (in the
//! image, eqs (4)(5), or in the pose, eq (8)) and the correction when
//! measurements arrive (in the image, eq (9), or in the image and the pose,
//! eqs (10)(11)), with partial visibility.
//!
//! It is the estimator of the per-frame loop; it knows nothing of robots or
//! control laws. Frames and conventions are those of `vs-geom`: `cMo` maps object
//! coordinates to the camera's, the camera twist `c_v = (v, w)` is expressed in
//! the camera frame, features are normalized coordinates.
//!
//! The model/data split: an [`Estimator`] (target points, [`Scheme`],
//! thresholds) is immutable; an [`EstimatorData`] (`s_m`, `Z_m`, measured flags,
//! `cMo_m`, scratch) is sized once and the per-frame steps
//! [`Estimator::correct`] and [`Estimator::predict`] allocate nothing. Per
//! frame: `correct` with this frame's [`Measurements`], read
//! [`EstimatorData::estimate`] for the control law, `predict` with the
//! camera's [`Motion`] until the next frame (the twist applied over the
//! period, or the displacement `c0Mc1` the encoders measured).
//!
//! Paper: N. Cazy, P.-B. Wieber, P. Robuffo Giordano, F. Chaumette, "Visual
//! Servoing when Visual Information is Missing: Experimental Comparison of Visual
//! Feature Prediction Schemes", ICRA 2015.
//!
//! # Example
//!
//! ```
//! use nalgebra::Point3;
//! use vs_geom::{Pose, Twist, project_points, ImagePoint};
//! use vs_predict::{Estimator, EstimatorData, Measurements, Motion, Scheme};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // the paper's target, its true pose x(t0) and the deliberately wrong model x_m(t0)
//! let o_points = vec![
//!     Point3::new(-0.05, -0.05, 0.0), Point3::new(0.05, -0.05, 0.0),
//!     Point3::new(0.05, 0.05, 0.0), Point3::new(-0.05, 0.05, 0.0),
//! ];
//! let c_m_o = Pose::from_vector6(&[-0.072, -0.035, 1.21, -0.35, 0.34, 0.050])?;
//! let c_m_o_model = Pose::from_vector6(&[0.0, 0.0, 2.0, 0.0, 0.0, 0.79])?;
//!
//! let est = Estimator::new(o_points.clone(), Scheme::POSE_PRED_POSE_CORR)?;
//! let mut data = EstimatorData::new(&est, &c_m_o_model)?;
//! let mut meas = Measurements::new(4);
//! let (mut s, mut z) = ([ImagePoint::default(); 4], [0.0; 4]);
//!
//! // a static camera: the camera measures, the estimator corrects, the pose
//! // model converges to the truth
//! project_points(&c_m_o, &o_points, &mut s, &mut z)?;
//! for _ in 0..20 {
//!     meas.set_all(&s);
//!     let report = est.correct(&mut data, &meas)?;
//!     assert!(report.pose_corrected);
//!     // ... the control law reads data.estimate() here ...
//!     est.predict(&mut data, &Motion::Twist { c_v: Twist::zero(), tau: 0.04 })?;
//! }
//! let (dt, dr) = data.c_m_o_model().unwrap().distance(&c_m_o);
//! assert!(dt < 1e-9 && dr < 1e-9);
//!
//! // two features hidden: the pose cannot be corrected, the frame falls back to (9)
//! meas.hide(2);
//! meas.hide(3);
//! let report = est.correct(&mut data, &meas)?;
//! assert!(!report.pose_corrected && report.fallback.is_some());
//! assert!(data.estimate().measured()[0] && !data.estimate().measured()[3]);
//! // the hidden features are predicted from the (now exact) pose model
//! assert!((data.estimate().x()[3] - s[3].x).abs() < 1e-9);
//! # Ok(()) }
//! ```

mod correct;
mod error;
mod estimator;
pub mod filter;
mod fused;
mod image;
mod measurements;
mod motion;
mod pose_model;
mod predict;
mod recovery;
mod report;
mod scheme;
mod target;
mod workspace;

pub use correct::LINE_SEARCH_HALVINGS;
pub use error::{PredictError, Result};
pub use estimator::{Estimator, EstimatorData, PoseCorrectionThresholds};
pub use filter::{
    FilterConfig, FilterData, FilterReport, MAX_FILTER_ITERATIONS, PointVerdict, PoseFilter,
    UpdateStart, chi_square_2, chi_square_6, measurement_jacobian,
};
pub use image::image_step;
pub use measurements::Measurements;
pub use motion::Motion;
pub use pose_model::integrate_pose;
pub use report::{CorrectionReport, FallbackReason};
pub use scheme::{
    Correction, MAX_CORRECTION_ITERATIONS, PoseIntegrator, Prediction, Scheme, UnknownScheme,
};
pub use target::Target;
pub use vs_geom::{FeatureEstimate, FeaturesRef};
