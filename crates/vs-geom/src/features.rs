//! A structure-of-arrays view of N point features, the layout the estimator
//! keeps and the control law reads.

use crate::camera::ImagePoint;
use crate::error::Result;

/// N point features as separate arrays: normalized coordinates `x_i = X_i/Z_i`,
/// `y_i = Y_i/Z_i`, depths `Z_i` (metres) and a flag per feature (true when the
/// value is this frame's measurement, false when it is a prediction).
///
/// A borrowed view, checked once for equal lengths: the estimator of
/// `vs-predict` hands its state to the law of `vs-control` through it without
/// copying, and the vectorised kernels read the arrays as they are.
///
/// ```
/// use vs_geom::PointFeatures;
/// let (x, y, z) = ([0.1, -0.1], [0.0, 0.05], [1.0, 1.2]);
/// let measured = [true, false];
/// let f = PointFeatures::new(&x, &y, &z, &measured)?;
/// assert_eq!(f.len(), 2);
/// assert_eq!(f.point(1).y, 0.05);
/// assert!(PointFeatures::new(&x, &y[..1], &z, &measured).is_err());
/// assert_eq!(PointFeatures::truncated(&x, &y[..1], &z, &measured).len(), 1);
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointFeatures<'a> {
    x: &'a [f64],
    y: &'a [f64],
    z: &'a [f64],
    measured: &'a [bool],
}

impl<'a> PointFeatures<'a> {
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

    /// The view of the first `min` of the four lengths entries of each array
    /// (for owners whose arrays have one length by construction: nothing to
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

    /// Feature `i` as an [`ImagePoint`].
    ///
    /// # Panics
    ///
    /// When `i >= self.len()` (as slice indexing).
    #[track_caller]
    pub fn point(&self, i: usize) -> ImagePoint {
        ImagePoint::new(self.x[i], self.y[i])
    }
}

/// Owned storage for N point features in the layout of [`PointFeatures`]:
/// four arrays of one length, fixed at construction (the mutable accessors
/// hand out slices, so the lengths cannot drift apart).
///
/// For callers that hold their features as [`ImagePoint`]s: fill a buffer
/// once per frame ([`Self::fill_from`]) and pass [`Self::view`] on.
///
/// ```
/// use vs_geom::{FeatureBuffer, ImagePoint};
/// let mut buf = FeatureBuffer::new(2);
/// buf.fill_from(&[ImagePoint::new(0.1, 0.2), ImagePoint::new(-0.1, 0.0)], &[1.0, 1.5], &[true, true])?;
/// buf.set(1, ImagePoint::new(-0.12, 0.01), 1.4, false);
/// let f = buf.view();
/// assert_eq!((f.x()[1], f.z()[1], f.measured()[1]), (-0.12, 1.4, false));
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FeatureBuffer {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    measured: Vec<bool>,
}

impl FeatureBuffer {
    /// N features at the origin of the image, depth 1 m, not measured.
    pub fn new(n: usize) -> Self {
        Self {
            x: vec![0.0; n],
            y: vec![0.0; n],
            z: vec![1.0; n],
            measured: vec![false; n],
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

    /// The borrowed view.
    pub fn view(&self) -> PointFeatures<'_> {
        PointFeatures {
            x: &self.x,
            y: &self.y,
            z: &self.z,
            measured: &self.measured,
        }
    }

    /// The four arrays, mutable at once: `(x, y, z, measured)`.
    pub fn parts_mut(&mut self) -> (&mut [f64], &mut [f64], &mut [f64], &mut [bool]) {
        (&mut self.x, &mut self.y, &mut self.z, &mut self.measured)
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
