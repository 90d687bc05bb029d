//! The simulated camera in the loop: what a sensor is given each frame (the
//! truth) and what it fills (the truth of every feature and the measurements
//! the estimator sees). Two sensors: [`analytic`] (the true projection
//! hidden by the visibility rules) and [`rendered`] (rendered images, dot
//! detection and tracking).
//!
//! A sensor owns the truth of what is visible; the estimator only sees the
//! [`vs_predict::Measurements`] it fills.

pub mod analytic;
pub mod rendered;

use nalgebra::Point3;
use rand_chacha::ChaCha8Rng;
use vs_geom::{ImagePoint, Pose};
use vs_predict::{FeaturesRef, Measurements};

/// Why a feature is not measured in a frame (first reason found, in this order).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hidden {
    /// At or behind the camera plane.
    BehindCamera,
    /// Outside the image or the reduced field of view.
    OutsideWindow,
    /// Under an image-space occluder.
    Occluded,
    /// Behind a sheet.
    BehindSheet,
    /// Dropped by the tracker at random.
    Dropout,
}

/// The truth of one frame, as a sensor is given it.
#[derive(Clone, Copy, Debug)]
pub struct FrameTruth<'a> {
    /// Frame index.
    pub k: usize,
    /// Time, s.
    pub t: f64,
    /// True pose of the target in the camera.
    pub c_m_o: &'a Pose,
    /// True pose of the camera in the world (for the sheets fixed in it).
    pub w_m_c: &'a Pose,
    /// The target's points, object frame.
    pub o_points: &'a [Point3<f64>],
}

/// What a sensor fills each frame: the truth of every feature (also when
/// hidden) and the measurements the estimator sees.
#[derive(Debug)]
pub struct Observation<'a> {
    /// True projections (NaN behind the camera).
    pub s_true: &'a mut [ImagePoint],
    /// True depths, m.
    pub z_true: &'a mut [f64],
    /// The measurements handed to `Estimator::correct`.
    pub meas: &'a mut Measurements,
}

/// A simulated camera and tracker in the loop: the analytic sensor
/// ([`analytic::AnalyticSensor`]) or the rendered one ([`rendered::RenderedSensor`]).
pub trait Sensor {
    /// Frame `truth.k`: fills `out`. `predicted` is the estimator's estimate
    /// before this frame's correction (a tracker associates with it).
    ///
    /// # Errors
    ///
    /// Why the frame could not be measured (then the run fails there).
    fn observe(
        &mut self,
        truth: &FrameTruth<'_>,
        predicted: FeaturesRef<'_>,
        rng: &mut ChaCha8Rng,
        out: &mut Observation<'_>,
    ) -> Result<(), String>;

    /// After the estimator's correction of this frame (a tracker keeps where
    /// the next prediction starts from). Default: nothing.
    fn after_correction(
        &mut self,
        _estimate: FeaturesRef<'_>,
        _c_m_o_model: Option<Pose>,
        _o_points: &[Point3<f64>],
    ) {
    }
}
