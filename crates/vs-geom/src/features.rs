//! The state of N point features: an owned structure of arrays
//! ([`FeatureState`]) and its borrowed views ([`FeaturesRef`], [`FeaturesMut`]),
//! the one layout the measurements, the estimator, the control law and the
//! logs share.
//!
//! Per feature `i`: the normalized coordinates `x_i = X_i/Z_i`, `y_i = Y_i/Z_i`
//! (eq (1)), the depth `Z_i` in metres (eq (2)) and a flag, true when the value
//! is this frame's measurement, false when it is a prediction. The four arrays
//! have one length N, checked once when a view is made; the vectorised kernels
//! read them as they are.

use crate::camera::ImagePoint;
use crate::error::Result;
use serde::{Deserialize, Serialize};

/// One feature as a value: what [`FeaturesRef::get`] returns.
///
/// In an estimator's state after a correction, `s` is the measurement when the
/// feature was measured this frame (`measured == true`), else the prediction
/// `s_m`; `z` is the depth model `Z_m` in both cases. After a prediction every
/// entry is a prediction for the next frame and `measured` is false.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct FeatureEstimate {
    /// The feature, normalized coordinates.
    pub s: ImagePoint,
    /// Its depth `Z`, metres.
    pub z: f64,
    /// Whether `s` is this frame's measurement.
    pub measured: bool,
}

/// A borrowed, read-only view of N features as separate arrays (`Copy`, the
/// way faer passes a `MatRef`): the estimator lends its state to the control
/// law through it without copying.
///
/// ```
/// use vs_geom::FeaturesRef;
/// let (x, y, z) = ([0.1, -0.1], [0.0, 0.05], [1.0, 1.2]);
/// let measured = [true, false];
/// let f = FeaturesRef::new(&x, &y, &z, &measured)?;
/// assert_eq!(f.len(), 2);
/// assert_eq!(f.point(1).y, 0.05);
/// assert_eq!(f.get(1).z, 1.2);
/// assert_eq!(f.iter().filter(|e| e.measured).count(), 1);
/// assert!(FeaturesRef::new(&x, &y[..1], &z, &measured).is_err());
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeaturesRef<'a> {
    x: &'a [f64],
    y: &'a [f64],
    z: &'a [f64],
    measured: &'a [bool],
}

impl<'a> FeaturesRef<'a> {
    /// The view of four arrays of one length N (`DimensionMismatch` naming the
    /// first array whose length differs from `x`'s). Values are not checked
    /// here: the consumer checks those it reads.
    pub fn new(x: &'a [f64], y: &'a [f64], z: &'a [f64], measured: &'a [bool]) -> Result<Self> {
        check_lengths!(
            x.len(),
            [
                ("features y", y.len()),
                ("depths", z.len()),
                ("measured flags", measured.len()),
            ],
        )?;
        Ok(Self { x, y, z, measured })
    }

    /// The view of the first `min` of the four lengths entries of each array,
    /// for owners whose arrays have one length by construction (nothing to
    /// check, nothing to fail).
    pub fn truncated(x: &'a [f64], y: &'a [f64], z: &'a [f64], measured: &'a [bool]) -> Self {
        let n = x.len().min(y.len()).min(z.len()).min(measured.len());
        Self {
            x: &x[..n],
            y: &y[..n],
            z: &z[..n],
            measured: &measured[..n],
        }
    }

    /// Number of features N.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True for N = 0.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The `x_i` (normalized).
    pub fn x(&self) -> &'a [f64] {
        self.x
    }

    /// The `y_i` (normalized).
    pub fn y(&self) -> &'a [f64] {
        self.y
    }

    /// The depths `Z_i`, metres.
    pub fn z(&self) -> &'a [f64] {
        self.z
    }

    /// The measured flags.
    pub fn measured(&self) -> &'a [bool] {
        self.measured
    }

    /// Number of features flagged measured.
    pub fn n_measured(&self) -> usize {
        self.measured.iter().filter(|&&m| m).count()
    }

    /// Feature `i` as an [`ImagePoint`].
    ///
    /// # Panics
    ///
    /// When `i >= self.len()` (as slice indexing).
    #[track_caller]
    pub fn point(&self, i: usize) -> ImagePoint {
        ImagePoint::new(self.x[i], self.y[i])
    }

    /// Feature `i` as one value: point, depth, flag.
    ///
    /// # Panics
    ///
    /// When `i >= self.len()` (as slice indexing).
    #[track_caller]
    pub fn get(&self, i: usize) -> FeatureEstimate {
        FeatureEstimate {
            s: self.point(i),
            z: self.z[i],
            measured: self.measured[i],
        }
    }

    /// Every feature, in order, as values.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = FeatureEstimate> + 'a {
        let f = *self;
        (0..f.len()).map(move |i| f.get(i))
    }
}

/// A borrowed, mutable view of N features as separate arrays (the way faer
/// passes a `MatMut`): the lengths are those of the owner and cannot drift
/// apart, since only slices are handed out.
///
/// ```
/// use vs_geom::{FeatureState, ImagePoint};
/// let mut state = FeatureState::new(2);
/// let mut f = state.view_mut();
/// f.set(1, ImagePoint::new(0.1, 0.2), 1.5, true);
/// f.z_mut()[0] = 2.0;
/// assert_eq!(f.rb().n_measured(), 1);
/// assert_eq!((state.view().z()[0], state.view().x()[1]), (2.0, 0.1));
/// ```
#[derive(Debug, PartialEq)]
pub struct FeaturesMut<'a> {
    x: &'a mut [f64],
    y: &'a mut [f64],
    z: &'a mut [f64],
    measured: &'a mut [bool],
}

impl<'a> FeaturesMut<'a> {
    /// The view of four arrays of one length N (`DimensionMismatch` naming the
    /// first array whose length differs from `x`'s).
    pub fn new(
        x: &'a mut [f64],
        y: &'a mut [f64],
        z: &'a mut [f64],
        measured: &'a mut [bool],
    ) -> Result<Self> {
        check_lengths!(
            x.len(),
            [
                ("features y", y.len()),
                ("depths", z.len()),
                ("measured flags", measured.len()),
            ],
        )?;
        Ok(Self { x, y, z, measured })
    }

    /// Number of features N.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True for N = 0.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The read-only view of the same arrays (faer's `rb`, "reborrow").
    pub fn rb(&self) -> FeaturesRef<'_> {
        FeaturesRef {
            x: self.x,
            y: self.y,
            z: self.z,
            measured: self.measured,
        }
    }

    /// A shorter-lived mutable view of the same arrays (faer's `rb_mut`).
    pub fn rb_mut(&mut self) -> FeaturesMut<'_> {
        FeaturesMut {
            x: self.x,
            y: self.y,
            z: self.z,
            measured: self.measured,
        }
    }

    /// The `x_i`, mutable.
    pub fn x_mut(&mut self) -> &mut [f64] {
        self.x
    }

    /// The `y_i`, mutable.
    pub fn y_mut(&mut self) -> &mut [f64] {
        self.y
    }

    /// The depths `Z_i`, mutable.
    pub fn z_mut(&mut self) -> &mut [f64] {
        self.z
    }

    /// The measured flags, mutable.
    pub fn measured_mut(&mut self) -> &mut [bool] {
        self.measured
    }

    /// The four arrays at once: `(x, y, z, measured)`.
    pub fn into_parts(self) -> (&'a mut [f64], &'a mut [f64], &'a mut [f64], &'a mut [bool]) {
        (self.x, self.y, self.z, self.measured)
    }

    /// Feature `i`: its point, depth and flag.
    ///
    /// # Panics
    ///
    /// When `i >= self.len()` (as slice indexing).
    #[track_caller]
    pub fn set(&mut self, i: usize, s: ImagePoint, z: f64, measured: bool) {
        self.x[i] = s.x;
        self.y[i] = s.y;
        self.z[i] = z;
        self.measured[i] = measured;
    }

    /// Every feature from another view of the same length
    /// (`DimensionMismatch`, nothing written, otherwise). No allocation.
    pub fn copy_from(&mut self, src: FeaturesRef<'_>) -> Result<()> {
        check_lengths!(self.len(), [("features", src.len())])?;
        self.x.copy_from_slice(src.x);
        self.y.copy_from_slice(src.y);
        self.z.copy_from_slice(src.z);
        self.measured.copy_from_slice(src.measured);
        Ok(())
    }

    /// Every feature from arrays of structs (`DimensionMismatch`, nothing
    /// written, when a length differs from N). No allocation.
    pub fn fill_from(&mut self, s: &[ImagePoint], z: &[f64], measured: &[bool]) -> Result<()> {
        check_lengths!(
            self.len(),
            [
                ("features", s.len()),
                ("depths", z.len()),
                ("measured flags", measured.len()),
            ],
        )?;
        for ((x, y), p) in self.x.iter_mut().zip(self.y.iter_mut()).zip(s) {
            (*x, *y) = (p.x, p.y);
        }
        self.z.copy_from_slice(z);
        self.measured.copy_from_slice(measured);
        Ok(())
    }
}

/// The owned state of N features: four arrays of one length, fixed at
/// construction (the views hand out slices, so the lengths cannot drift
/// apart). Lend it with [`Self::view`] / [`Self::view_mut`].
///
/// For callers that hold their features as [`ImagePoint`]s: fill a state once
/// per frame ([`Self::fill_from`], no allocation) and pass [`Self::view`] on.
///
/// ```
/// use vs_geom::{FeatureState, ImagePoint};
/// let mut state = FeatureState::new(2);
/// state.fill_from(&[ImagePoint::new(0.1, 0.2), ImagePoint::new(-0.1, 0.0)], &[1.0, 1.5], &[true, true])?;
/// state.set(1, ImagePoint::new(-0.12, 0.01), 1.4, false);
/// let f = state.view();
/// assert_eq!((f.x()[1], f.z()[1], f.measured()[1]), (-0.12, 1.4, false));
/// let copy = FeatureState::from_points(&[f.point(0), f.point(1)], f.z(), f.measured())?;
/// assert_eq!(copy.view(), f);
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FeatureState {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    measured: Vec<bool>,
}

impl FeatureState {
    /// N features at the origin of the image, depth 1 m, not measured.
    pub fn new(n: usize) -> Self {
        Self {
            x: vec![0.0; n],
            y: vec![0.0; n],
            z: vec![1.0; n],
            measured: vec![false; n],
        }
    }

    /// The state of arrays of structs (`DimensionMismatch` when `z` or
    /// `measured` has another length than `s`). Allocates: in a loop, fill
    /// one state with [`Self::fill_from`] instead.
    pub fn from_points(s: &[ImagePoint], z: &[f64], measured: &[bool]) -> Result<Self> {
        let mut state = Self::new(s.len());
        state.fill_from(s, z, measured)?;
        Ok(state)
    }

    /// Number of features N.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True for N = 0.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The read-only view.
    pub fn view(&self) -> FeaturesRef<'_> {
        FeaturesRef {
            x: &self.x,
            y: &self.y,
            z: &self.z,
            measured: &self.measured,
        }
    }

    /// The mutable view.
    pub fn view_mut(&mut self) -> FeaturesMut<'_> {
        FeaturesMut {
            x: &mut self.x,
            y: &mut self.y,
            z: &mut self.z,
            measured: &mut self.measured,
        }
    }

    /// Feature `i` as one value (see [`FeaturesRef::get`]).
    ///
    /// # Panics
    ///
    /// When `i >= self.len()` (as slice indexing).
    #[track_caller]
    pub fn get(&self, i: usize) -> FeatureEstimate {
        self.view().get(i)
    }

    /// Feature `i`: its point, depth and flag (see [`FeaturesMut::set`]).
    ///
    /// # Panics
    ///
    /// When `i >= self.len()` (as slice indexing).
    #[track_caller]
    pub fn set(&mut self, i: usize, s: ImagePoint, z: f64, measured: bool) {
        self.view_mut().set(i, s, z, measured);
    }

    /// Every feature from arrays of structs (see [`FeaturesMut::fill_from`]).
    pub fn fill_from(&mut self, s: &[ImagePoint], z: &[f64], measured: &[bool]) -> Result<()> {
        self.view_mut().fill_from(s, z, measured)
    }

    /// Every feature from a view of the same length (see
    /// [`FeaturesMut::copy_from`]).
    pub fn copy_from(&mut self, src: FeaturesRef<'_>) -> Result<()> {
        self.view_mut().copy_from(src)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GeomError;

    #[test]
    fn lengths_are_checked_once_and_named() {
        let (x, y, z, m) = ([0.0; 3], [0.0; 3], [1.0; 2], [false; 3]);
        assert_eq!(
            FeaturesRef::new(&x, &y, &z, &m),
            Err(GeomError::DimensionMismatch {
                what: "depths",
                expected: 3,
                got: 2
            })
        );
        let mut state = FeatureState::new(3);
        let before = state.clone();
        let s = [ImagePoint::new(1.0, 2.0); 3];
        assert!(matches!(
            state.fill_from(&s, &[1.0; 3], &[true; 2]),
            Err(GeomError::DimensionMismatch {
                what: "measured flags",
                ..
            })
        ));
        // nothing written on error
        assert_eq!(state, before);
        assert!(state.copy_from(FeatureState::new(2).view()).is_err());
        assert_eq!(FeaturesRef::truncated(&x, &y, &z, &m).len(), 2);
    }

    #[test]
    fn views_share_the_arrays() {
        let mut state = FeatureState::new(3);
        {
            let mut f = state.view_mut();
            f.set(2, ImagePoint::new(0.3, -0.2), 0.7, true);
            let (x, _, _, measured) = f.rb_mut().into_parts();
            x[0] = 0.5;
            measured[0] = true;
            assert_eq!(f.rb().n_measured(), 2);
        }
        let f = state.view();
        assert_eq!(
            f.get(2),
            FeatureEstimate {
                s: ImagePoint::new(0.3, -0.2),
                z: 0.7,
                measured: true
            }
        );
        assert_eq!(f.point(0), ImagePoint::new(0.5, 0.0));
        let all: Vec<FeatureEstimate> = f.iter().collect();
        assert_eq!(all.len(), 3);
        assert_eq!(all[1], state.get(1));
        let mut other = FeatureState::new(3);
        other.copy_from(f).expect("same length");
        assert_eq!(other, state);
    }
}
