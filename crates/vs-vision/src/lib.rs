//! # vs-vision
//!
//! The measurement path of a visual servo, made of images: a rendered camera
//! that draws the target's dots (disks on the target, projected in
//! perspective at the camera's intrinsics) with occluders, a reduced field of
//! view, clutter and sensor noise; a detector (threshold, connected
//! components, sub-pixel centroids) that returns unlabelled detections; and a
//! tracker that decides which detection is which feature by gating around the
//! estimator's predicted positions and assigning globally (Hungarian
//! algorithm), rejecting ambiguous and out-of-gate detections.
//!
//! The paper (Cazy et al., ICRA 2015, section III) predicts the features not
//! only to keep the control law going while they are missing, but also "for
//! guiding the feature re-tracking when it becomes visible again":
//! [`Gating::Predicted`] is that; [`Gating::LastSeen`] is the baseline without
//! prediction.
//!
//! Each part is built once (buffers sized for the image and the capacities)
//! and its per-frame call allocates nothing.
//!
//! # Example
//!
//! ```
//! use nalgebra::{Point3, Vector3};
//! use vs_geom::{CameraIntrinsics, Pose};
//! use vs_vision::{
//!     Detector, DetectorConfig, Dot, FeatureMatch, RenderConfig, Renderer, Scene, Tracker,
//!     TrackerConfig,
//! };
//! # fn main() -> Result<(), vs_vision::VisionError> {
//! let cam = CameraIntrinsics::default();
//! // the paper's 10 cm square, 5 mm dots, seen at 0.5 m
//! let dots: Vec<Dot> = [(-0.05, -0.05), (0.05, -0.05), (0.05, 0.05), (-0.05, 0.05)]
//!     .iter()
//!     .map(|&(x, y)| Dot::new(Point3::new(x, y, 0.0), Vector3::z(), 0.005))
//!     .collect();
//! let mut renderer = Renderer::new(cam, dots, RenderConfig::default())?;
//! let mut detector = Detector::new(cam.width, cam.height, DetectorConfig::default())?;
//! let mut tracker = Tracker::new(4, 64, TrackerConfig::default())?;
//!
//! let c_m_o = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0])?;
//! let image = renderer.render(&Scene { c_m_o: &c_m_o, masks: &[], sheets: &[], blobs: &[] })?;
//! let detections = detector.detect(image)?;
//! assert_eq!(detections.len(), 4);
//!
//! // predictions a pixel or two off the truth: each feature finds its dot
//! let truth: Vec<_> = renderer.rendered_dots().iter().filter_map(|d| d.centre).collect();
//! let predicted: Vec<_> = truth.iter().map(|p| vs_geom::Pixel::new(p.u + 1.5, p.v - 1.0)).collect();
//! let matches = tracker.associate(detections, &predicted, None)?;
//! for (i, m) in matches.iter().enumerate() {
//!     let FeatureMatch::Associated { detection, .. } = *m else { panic!("feature {i}") };
//!     let c = detections[detection].centroid;
//!     assert!((c.u - truth[i].u).hypot(c.v - truth[i].v) < 0.1);
//! }
//! # Ok(()) }
//! ```

mod assign;
mod detect;
mod error;
mod overlay;
mod render;
mod track;

pub use assign::Hungarian;
pub use detect::{Detection, Detector, DetectorConfig};
pub use error::{Result, VisionError};
pub use overlay::{draw_overlay, write_png};
pub use render::{Blob, Dot, PixelRect, RenderConfig, RenderedDot, Renderer, Scene, Sheet};
pub use track::{FeatureMatch, Gating, MAX_GATE_PX, Tracker, TrackerConfig};

/// The image buffers of the `image` crate used here.
pub use image::{GrayImage, RgbImage};
