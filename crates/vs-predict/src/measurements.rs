//! One frame's measurements: a feature per target point, with its visibility.

use vs_geom::{FeatureState, FeaturesRef, ImagePoint};

/// The measured features of one frame, sized once for the target's N points and
/// refilled by the caller (tracker or simulated camera) every frame.
///
/// A named [`FeatureState`]: the x / y arrays the correction's vectorised
/// passes read, and per feature whether it was measured (visible) this frame.
/// A camera measures no depth: the depths of [`Self::view`] are NaN. Feature
/// `i` is read only where it is visible; a hidden feature's stored value is
/// ignored (it may be stale or NaN).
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
/// assert_eq!(meas.view().n_measured(), 1);
/// assert_eq!(meas, meas.clone());
/// meas.hide_all();
/// assert_eq!(meas.n_visible(), 0);
/// ```
#[derive(Clone, Debug, Default)]
pub struct Measurements {
    /// `x`, `y` of each feature, normalized (meaningful where visible), NaN
    /// depths, and the visibility flags.
    state: FeatureState,
}

/// Equal stored coordinates and flags (the NaN depths are not compared).
impl PartialEq for Measurements {
    fn eq(&self, other: &Self) -> bool {
        self.x() == other.x() && self.y() == other.y() && self.visible() == other.visible()
    }
}

impl Measurements {
    /// N features, all hidden.
    pub fn new(n: usize) -> Self {
        let mut state = FeatureState::new(n);
        state.view_mut().z_mut().fill(f64::NAN);
        Self { state }
    }

    /// Number of features (N).
    pub fn len(&self) -> usize {
        self.state.len()
    }

    /// True when sized for no feature.
    pub fn is_empty(&self) -> bool {
        self.state.is_empty()
    }

    /// The measurements as a feature view: `x`, `y` (stale where hidden), NaN
    /// depths, the visibility as the measured flags.
    pub fn view(&self) -> FeaturesRef<'_> {
        self.state.view()
    }

    /// The stored `x` of every feature (stale where hidden).
    pub fn x(&self) -> &[f64] {
        self.state.view().x()
    }

    /// The stored `y` of every feature (stale where hidden).
    pub fn y(&self) -> &[f64] {
        self.state.view().y()
    }

    /// The visibility flags.
    pub fn visible(&self) -> &[bool] {
        self.state.view().measured()
    }

    /// The measurement of feature `i` when it is visible this frame.
    ///
    /// # Panics
    ///
    /// When `i >= self.len()`.
    #[track_caller]
    pub fn get(&self, i: usize) -> Option<ImagePoint> {
        let f = self.state.view();
        f.measured()[i].then(|| f.point(i))
    }

    /// Records the measurement of feature `i` and marks it visible.
    ///
    /// # Panics
    ///
    /// When `i >= self.len()` (a programming error, like slice indexing).
    #[track_caller]
    pub fn set(&mut self, i: usize, s: ImagePoint) {
        self.state.set(i, s, f64::NAN, true);
    }

    /// Marks feature `i` as not measured this frame.
    ///
    /// # Panics
    ///
    /// When `i >= self.len()`.
    #[track_caller]
    pub fn hide(&mut self, i: usize) {
        self.state.view_mut().measured_mut()[i] = false;
    }

    /// Marks every feature as not measured (a frame without measurement).
    pub fn hide_all(&mut self) {
        self.state.view_mut().measured_mut().fill(false);
    }

    /// Number of visible features.
    pub fn n_visible(&self) -> usize {
        self.state.view().n_measured()
    }

    /// Fills every feature from a slice and marks all visible. Returns `false`
    /// (and changes nothing) when the length differs from N.
    pub fn set_all(&mut self, s: &[ImagePoint]) -> bool {
        if s.len() != self.len() {
            return false;
        }
        let (x, y, _, visible) = self.state.view_mut().into_parts();
        for ((x, y), p) in x.iter_mut().zip(y.iter_mut()).zip(s) {
            (*x, *y) = (p.x, p.y);
        }
        visible.fill(true);
        true
    }
}
