//! `[visibility]`: what hides the features (the reduced field of view,
//! image-space occluders, sheets in the world, random drop-outs).

use serde::{Deserialize, Serialize};
use vs_geom::ImageWindow;

/// What hides the features.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VisibilitySpec {
    /// The artificially reduced field of view, pixels.
    #[serde(default)]
    pub window: Option<ImageWindow>,
    /// The same, as half-sizes `[hx, hy]` in normalized coordinates around the
    /// principal point (exclusive with `window`).
    #[serde(default)]
    #[serde(deserialize_with = "crate::scenario::exact::opt_array")]
    pub window_normalized: Option<[f64; 2]>,
    /// Image-space occluders over time intervals (`[[visibility.occluder]]`).
    #[serde(default, rename = "occluder")]
    pub occluders: Vec<OccluderSpec>,
    /// A planar rectangular sheet fixed in the world that hides the points
    /// behind it (`[[visibility.sheet]]`).
    #[serde(default, rename = "sheet")]
    pub sheets: Vec<SheetSpec>,
    /// Probability that a visible feature is dropped in a frame (tracker
    /// failure), in `[0, 1]`. Default 0.
    #[serde(default)]
    pub dropout: f64,
}

/// A rectangle of the image (pixels) that hides features during `[t_start, t_end)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OccluderSpec {
    /// The rectangle, pixels.
    pub rect: ImageWindow,
    /// Start time, s. Default 0.
    #[serde(default)]
    pub t_start: f64,
    /// End time, s. Default: never.
    #[serde(default = "infinity")]
    pub t_end: f64,
}

/// The frame a sheet is fixed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SheetFrame {
    /// The world: the robot base, or the initial camera frame for a free-flying
    /// camera.
    #[default]
    World,
    /// The target's frame O (it moves with the target in eye-to-hand).
    Object,
}

/// A planar rectangle `centre + a * u + b * v`, `|a|, |b| <= 1`, that hides the
/// points whose line of sight crosses it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SheetSpec {
    /// The frame the coordinates are given in. Default `world`.
    #[serde(default)]
    pub frame: SheetFrame,
    /// Centre, m.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub centre: [f64; 3],
    /// First half-extent vector, m.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub half_u: [f64; 3],
    /// Second half-extent vector, m.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub half_v: [f64; 3],
    /// Start time, s. Default 0.
    #[serde(default)]
    pub t_start: f64,
    /// End time, s. Default: never.
    #[serde(default = "infinity")]
    pub t_end: f64,
}

fn infinity() -> f64 {
    f64::INFINITY
}
