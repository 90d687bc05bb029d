//! One frame's measurements: a feature per target point, with its visibility.

use vs_geom::ImagePoint;

/// The measured features of one frame, sized once for the target's N points and
/// refilled by the caller (tracker or simulated camera) every frame.
///
/// `s[i]` is read only where `visible[i]` is true; a hidden feature's stored
/// value is ignored (it may be stale or NaN).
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
/// meas.hide_all();
/// assert_eq!(meas.n_visible(), 0);
/// ```
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Measurements {
    /// Normalized image coordinates of each feature (meaningful where visible).
    pub s: Vec<ImagePoint>,
    /// Whether feature i was measured this frame.
    pub visible: Vec<bool>,
}

impl Measurements {
    /// N features, all hidden.
    pub fn new(n: usize) -> Self {
        Self {
            s: vec![ImagePoint::default(); n],
            visible: vec![false; n],
        }
    }

    /// Number of features (N).
    pub fn len(&self) -> usize {
        self.s.len()
    }

    /// True when sized for no feature.
    pub fn is_empty(&self) -> bool {
        self.s.is_empty()
    }

    /// Records the measurement of feature `i` and marks it visible.
    ///
    /// # Panics
    ///
    /// When `i >= self.len()` (a programming error, like slice indexing).
    #[track_caller]
    pub fn set(&mut self, i: usize, s: ImagePoint) {
        self.s[i] = s;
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
        if s.len() != self.s.len() {
            return false;
        }
        self.s.copy_from_slice(s);
        self.visible.fill(true);
        true
    }
}
