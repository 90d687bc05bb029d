//! The buffers of the per-frame steps, in the layout the vectorised kernels of
//! `vs-geom` read: points as separate x / y / z arrays, named by their role.

use crate::measurements::Measurements;
use vs_geom::FeaturesRef;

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

/// Which buffer of [`Buffers`] holds a part of the features (their `s_m`, or
/// their `Z_m`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Source {
    /// [`Buffers::current`].
    Current,
    /// [`Buffers::next`] (after the iterate moved on while the features still
    /// read the buffer it left).
    Next,
    /// [`Buffers::image`].
    Image,
    /// [`Buffers::measured`] (`s_m` only: depths are never measured).
    Measured,
}

/// The coordinate buffers of an `EstimatorData`, by role, and where the
/// features are read from. The steps switch buffers (swap them, or point the
/// features at another one) instead of copying.
///
/// - `current`: the projection `f_s`, `f_Z`, `1/f_Z` of the pose model (or of
///   the Gauss-Newton iterate), cached for the next correction when
///   `current_valid`;
/// - `next`: the projection of a pose being tried (a Gauss-Newton trial, a
///   prediction, a closed-form pose); it becomes `current` when the pose is
///   taken;
/// - `image`: the last image step (4)(5), and `image_next` the one being
///   computed from the features;
/// - `measured`: the features after a correction, the measurements where
///   measured.
#[derive(Clone, Debug)]
pub(crate) struct Buffers {
    pub(crate) current: Projection,
    pub(crate) next: Projection,
    pub(crate) image: Projection,
    pub(crate) image_next: Projection,
    pub(crate) measured: Projection,
    /// The buffer holding the `s_m` (x, y) of the features.
    pub(crate) xy: Source,
    /// The buffer holding their `Z_m`.
    pub(crate) z: Source,
    /// The measured flags of the features.
    pub(crate) flags: Vec<bool>,
    /// Whether `current` holds `f_s(x_m)`, `f_Z(x_m)` of the pose model.
    pub(crate) current_valid: bool,
}

impl Buffers {
    /// N features, all buffers zeroed, read from `current` (not valid).
    pub(crate) fn new(n: usize) -> Self {
        Self {
            current: Projection::new(n),
            next: Projection::new(n),
            image: Projection::new(n),
            image_next: Projection::new(n),
            measured: Projection::new(n),
            xy: Source::Current,
            z: Source::Current,
            flags: vec![false; n],
            current_valid: false,
        }
    }

    /// The buffer `source` names.
    #[inline(always)]
    pub(crate) fn get(&self, source: Source) -> &Projection {
        match source {
            Source::Current => &self.current,
            Source::Next => &self.next,
            Source::Image => &self.image,
            Source::Measured => &self.measured,
        }
    }

    /// The features: `s_m`, `Z_m` and the measured flags, a view of the
    /// buffers that hold them.
    pub(crate) fn estimate(&self) -> FeaturesRef<'_> {
        let (xy, z) = (self.get(self.xy), self.get(self.z));
        FeaturesRef::truncated(&xy.x, &xy.y, &z.z, &self.flags)
    }

    /// Swaps `current` and `next` (the pose iterate moves on); the features
    /// keep reading the values they read.
    pub(crate) fn swap_pose(&mut self) {
        core::mem::swap(&mut self.current, &mut self.next);
        let other = |s| match s {
            Source::Current => Source::Next,
            Source::Next => Source::Current,
            s => s,
        };
        self.xy = other(self.xy);
        self.z = other(self.z);
    }

    /// `next`, made free for a projection that may still fail: with no valid
    /// cache, the features are moved off it (a relabelling: no value changes).
    pub(crate) fn free_next(&mut self) -> &mut Projection {
        if !self.current_valid && (self.xy == Source::Next || self.z == Source::Next) {
            self.swap_pose();
        }
        &mut self.next
    }

    /// After a projection of the pose model into `current`: it is the cached
    /// projection and the features are its values, all predicted.
    pub(crate) fn show_current(&mut self) {
        self.current_valid = true;
        self.xy = Source::Current;
        self.z = Source::Current;
        self.flags.fill(false);
    }

    /// After a projection of the pose model into `next`: it becomes `current`,
    /// shown as [`Self::show_current`] does.
    pub(crate) fn show_next(&mut self) {
        self.swap_pose();
        self.show_current();
    }

    /// The buffers of the image step (4)(5): `image_next` to write, and the
    /// buffers holding the features' `s_m` and `Z_m` to read.
    pub(crate) fn image_step_buffers(&mut self) -> (&mut Projection, &Projection, &Projection) {
        let Self {
            current,
            next,
            image,
            image_next,
            measured,
            xy,
            z,
            ..
        } = self;
        let (current, next, image, measured) = (&*current, &*next, &*image, &*measured);
        let get = |s| match s {
            Source::Current => current,
            Source::Next => next,
            Source::Image => image,
            Source::Measured => measured,
        };
        (image_next, get(*xy), get(*z))
    }

    /// After the image step into `image_next`: it becomes `image`, and the
    /// features are its values, all predicted.
    pub(crate) fn show_image_step(&mut self) {
        core::mem::swap(&mut self.image, &mut self.image_next);
        self.xy = Source::Image;
        self.z = Source::Image;
        self.flags.fill(false);
    }

    /// Makes `measured` hold the `s_m` of buffer `from` (a copy, unless it is
    /// that buffer) and returns it, for measured values to be written into it;
    /// the caller points the features at it.
    pub(crate) fn measured_from(&mut self, from: Source) -> &mut Projection {
        let Self {
            current,
            next,
            image,
            measured,
            ..
        } = self;
        let src = match from {
            Source::Current => current,
            Source::Next => next,
            Source::Image => image,
            Source::Measured => return measured,
        };
        measured.x.copy_from_slice(&src.x);
        measured.y.copy_from_slice(&src.y);
        measured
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
