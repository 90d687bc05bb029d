//! A structure-of-arrays view of N point features, the layout the estimator
//! keeps and the control law reads.

use crate::camera::ImagePoint;
use crate::error::{GeomError, Result};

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
        let n = x.len();
        for (what, got) in [
            ("features y", y.len()),
            ("depths", z.len()),
            ("measured flags", measured.len()),
        ] {
            if got != n {
                return Err(GeomError::DimensionMismatch {
                    what,
                    expected: n,
                    got,
                });
            }
        }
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
