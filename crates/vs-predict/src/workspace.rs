//! The scratch buffers of the per-frame steps, in the layout the vectorised
//! kernels of `vs-geom` read: points as separate x / y / z arrays.

use crate::measurements::Measurements;

/// Number of coordinate buffers of an `EstimatorData`: two projections of the
/// target (`0`, `1`), two image steps (`2`, `3`) and the measured features.
pub(crate) const N_SLOTS: usize = 5;
/// The two buffers of the image step (4)(5) (it writes the one that is not
/// its source).
pub(crate) const IMAGE_SLOTS: [usize; 2] = [2, 3];
/// The buffer the measured features are copied into (the last one).
pub(crate) const MEASURED_SLOT: usize = 4;

/// The projection of the target through one pose: `s_x`, `s_y`, `Z` and
/// `1/Z` per point (the inverse depths feed the normal equations without a
/// division; the image step (4)(5) leaves them unset).
#[derive(Clone, Debug, Default)]
pub(crate) struct Projection {
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) z: Vec<f64>,
    pub(crate) iz: Vec<f64>,
}

impl Projection {
    /// N points, zeroed.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            x: vec![0.0; n],
            y: vec![0.0; n],
            z: vec![0.0; n],
            iz: vec![0.0; n],
        }
    }
}

/// The measured rows of one frame, packed: indices and measurements of the M
/// visible features (filled by the validation pass of `correct`), and the
/// model's values at those features for the normal equations.
#[derive(Clone, Debug, Default)]
pub(crate) struct VisibleRows {
    /// M, the number of visible features of the frame.
    pub(crate) measured: usize,
    /// Index of the k-th visible feature (filled only when M < N).
    pub(crate) index: Vec<usize>,
    /// Its measurement.
    pub(crate) mx: Vec<f64>,
    pub(crate) my: Vec<f64>,
    /// The model's `f_s` and `1/f_Z` at it (filled only when M < N: with
    /// every feature visible the projection's own arrays are read).
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) iz: Vec<f64>,
}

impl VisibleRows {
    /// Room for N rows.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            measured: 0,
            index: vec![0; n],
            mx: vec![0.0; n],
            my: vec![0.0; n],
            x: vec![0.0; n],
            y: vec![0.0; n],
            iz: vec![0.0; n],
        }
    }

    /// The first `m` visible rows against the projection `p` (of N points):
    /// `(x, y, 1/Z)` of the model and `(mx, my)` of the measurements, packed
    /// when `m < N` (with every feature visible the projection and the
    /// measurements are read as they are).
    #[inline(always)]
    pub(crate) fn packed<'a>(
        &'a mut self,
        p: &'a Projection,
        meas: &'a Measurements,
        m: usize,
    ) -> MeasuredRows<'a> {
        let n = p.x.len();
        if m == n {
            return MeasuredRows {
                x: &p.x,
                y: &p.y,
                iz: &p.iz,
                mx: meas.x(),
                my: meas.y(),
            };
        }
        for (k, &i) in self.index[..m].iter().enumerate() {
            self.x[k] = p.x[i];
            self.y[k] = p.y[i];
            self.iz[k] = p.iz[i];
        }
        MeasuredRows {
            x: &self.x[..m],
            y: &self.y[..m],
            iz: &self.iz[..m],
            mx: &self.mx[..m],
            my: &self.my[..m],
        }
    }
}

/// The M measured rows of the normal equations (10), each array of length M:
/// the model's `f_s` and `1/f_Z` at the measured features, and their
/// measurements.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MeasuredRows<'a> {
    pub(crate) x: &'a [f64],
    pub(crate) y: &'a [f64],
    pub(crate) iz: &'a [f64],
    pub(crate) mx: &'a [f64],
    pub(crate) my: &'a [f64],
}
