//! The state and scratch of a correction that cannot get lost (see
//! `correct/reinit.rs`) and of robust weights, sized once.

use nalgebra::Point3;
use vs_geom::{Pose, RobustWeights};

/// State and scratch of recovery and robust weights, sized once (N points).
#[derive(Clone, Debug)]
pub(crate) struct Recovery {
    /// Whether the model was solved in closed form since the last reset.
    pub(crate) initialised: bool,
    /// Frames in a row whose update was refused.
    pub(crate) refusals: usize,
    /// The other side of the planar ambiguity, moved with the model.
    pub(crate) alt: Option<Pose>,
    pub(crate) alt_losses: usize,
    /// Frames since the last closed-form pose while the planar ambiguity is
    /// unresolved (`None` once resolved, or for a target that is not planar).
    pub(crate) unresolved: Option<usize>,
    /// The measured points packed: object points and image coordinates.
    pub(crate) o_sub: Vec<Point3<f64>>,
    pub(crate) sx: Vec<f64>,
    pub(crate) sy: Vec<f64>,
    /// Per measured point: residual norms, then robust weights.
    pub(crate) res: Vec<f64>,
    pub(crate) w: Vec<f64>,
    pub(crate) weights: RobustWeights,
}

impl Recovery {
    pub(crate) fn new(n: usize, min_scale: f64) -> Self {
        let weights = RobustWeights::new(n);
        let weights = weights.clone().with_min_scale(min_scale).unwrap_or(weights);
        Self {
            initialised: false,
            refusals: 0,
            alt: None,
            alt_losses: 0,
            unresolved: None,
            o_sub: vec![Point3::origin(); n],
            sx: vec![0.0; n],
            sy: vec![0.0; n],
            res: vec![0.0; n],
            w: vec![1.0; n],
            weights,
        }
    }

    /// After a reset of the model: not initialised, no alternative.
    pub(crate) fn restart(&mut self) {
        self.initialised = false;
        self.refusals = 0;
        self.alt = None;
        self.alt_losses = 0;
        self.unresolved = None;
    }
}
