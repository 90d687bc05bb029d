//! One frame's measurements: a feature per target point, with its visibility.

use vs_geom::ImagePoint;

/// The measured features of one frame, sized once for the target's N points and
/// refilled by the caller (tracker or simulated camera) every frame.
///
/// Kept as separate x / y / visibility arrays (the layout the correction's
/// vectorised passes read). Feature `i` is read only where it is visible; a
/// hidden feature's stored value is ignored (it may be stale or NaN).
///
/// ```
/// use vs_geom::ImagePoint;
/// use vs_predict::Measurements;
/// let mut meas = Measurements::new(4);
/// meas.set(0, ImagePoint::new(0.1, -0.05));
/// meas.set(2, ImagePoint::new(-0.1, 0.05));
/// assert_eq!(meas.n_visible(), 2);
/// meas.hide(2);
/// assert_eq!(meas.n_visible(), 1);
/// assert_eq!(meas.get(0), Some(ImagePoint::new(0.1, -0.05)));
/// assert_eq!(meas.get(2), None);
/// meas.hide_all();
/// assert_eq!(meas.n_visible(), 0);
/// ```
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Measurements {
    /// `x` of each feature, normalized (meaningful where visible).
    x: Vec<f64>,
    /// `y` of each feature.
    y: Vec<f64>,
    /// Whether feature i was measured this frame.
    visible: Vec<bool>,
}

impl Measurements {
    /// N features, all hidden.
    pub fn new(n: usize) -> Self {
        Self {
            x: vec![0.0; n],
            y: vec![0.0; n],
            visible: vec![false; n],
        }
    }

    /// Number of features (N).
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when sized for no feature.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The stored `x` of every feature (stale where hidden).
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The stored `y` of every feature (stale where hidden).
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// The visibility flags.
    pub fn visible(&self) -> &[bool] {
        &self.visible
    }

    /// The measurement of feature `i` when it is visible this frame.
    ///
    /// # Panics
    ///
    /// When `i >= self.len()`.
    #[track_caller]
    pub fn get(&self, i: usize) -> Option<ImagePoint> {
        self.visible[i].then(|| ImagePoint::new(self.x[i], self.y[i]))
    }

    /// Records the measurement of feature `i` and marks it visible.
    ///
    /// # Panics
    ///
    /// When `i >= self.len()` (a programming error, like slice indexing).
    #[track_caller]
    pub fn set(&mut self, i: usize, s: ImagePoint) {
        self.x[i] = s.x;
        self.y[i] = s.y;
        self.visible[i] = true;
    }

    /// Marks feature `i` as not measured this frame.
    ///
    /// # Panics
    ///
    /// When `i >= self.len()`.
    #[track_caller]
    pub fn hide(&mut self, i: usize) {
        self.visible[i] = false;
    }

    /// Marks every feature as not measured (a frame without measurement).
    pub fn hide_all(&mut self) {
        self.visible.fill(false);
    }

    /// Number of visible features.
    pub fn n_visible(&self) -> usize {
        self.visible.iter().filter(|&&v| v).count()
    }

    /// Fills every feature from a slice and marks all visible. Returns `false`
    /// (and changes nothing) when the length differs from N.
    pub fn set_all(&mut self, s: &[ImagePoint]) -> bool {
        if s.len() != self.len() {
            return false;
        }
        for ((x, y), p) in self.x.iter_mut().zip(self.y.iter_mut()).zip(s) {
            (*x, *y) = (p.x, p.y);
        }
        self.visible.fill(true);
        true
    }
}
