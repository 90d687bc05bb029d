//! The vectorised kernels of the per-frame path, over N points stored as
//! separate arrays (structure of arrays): the projection (1)(2), the Euler
//! step (4)(5), the sums of the normal equations of eq (3), and reductions
//! over points.
//!
//! # Views
//!
//! A kernel reads and writes [`Columns`] / [`ColumnsMut`]: K arrays of one
//! length N, checked once when the view is made (the aliases [`Xy`], [`Xyz`],
//! [`XyzMut`] name the usual shapes). A kernel that takes two views checks that
//! they describe the same N and returns `DimensionMismatch` otherwise; inside,
//! nothing is checked again.
//!
//! # Dispatch
//!
//! Every kernel is written once over [`pulp::Simd`] and run by [`dispatch`]:
//! AVX-512 (8 lanes of f64) from [`WIDE_FROM`] points on x86-64 machines that
//! have it, AVX2 + FMA (4 lanes) below that or on machines without AVX-512,
//! plain scalar code otherwise. The last `N mod lanes` points go through the
//! same generic code instantiated for [`pulp::Scalar`], so each formula is
//! written once.
//!
//! # Building a kernel on these
//!
//! A consumer with a loop of its own implements [`reduce::PointSums`] (the
//! per-lane-group terms of a sum over points) and calls
//! [`reduce::sum_points`], or implements [`pulp::WithSimd`] itself and runs it
//! with [`dispatch`]; [`pulp`] is re-exported so that both sides use one
//! version. The per-point terms of eq (3)
//! ([`normal_equations::point_terms`]) are public for such compositions.
//!
//! ```
//! use vs_geom::kernels::{Xy, Xyz, normal_equations::NormalSums, reduce};
//! # fn main() -> Result<(), vs_geom::GeomError> {
//! let (x, y) = ([-0.1, 0.1, 0.1, -0.1, 0.0], [-0.1, -0.1, 0.1, 0.1, 0.05]);
//! let inv_z = [2.0; 5];
//! let (mx, my) = ([-0.09, 0.11, 0.11, -0.09, 0.01], y);
//! let features = Xyz::new([&x, &y, &inv_z])?;
//! let measured = Xy::new([&mx, &my])?;
//! // the sum of squared residuals, alone and as the last of the normal sums
//! let sq = reduce::residual_sum_sq(features.xy(), measured)?;
//! let sums = NormalSums::measured_inv_depth(features, measured)?.run();
//! assert!((sq - 5.0e-4).abs() < 1e-15 && (sums.sum_sq - sq).abs() < 1e-18);
//! # Ok(()) }
//! ```

pub mod interaction;
pub mod normal_equations;
pub mod projection;
pub mod reduce;
mod views;

pub use pulp;
pub use views::{Columns, ColumnsMut, Xy, XyMut, Xyz, XyzMut};

use pulp::{Arch, Simd, WithSimd};

/// From this many points the 8-lane (AVX-512) kernels are used: below, a
/// kernel of 8 lanes would send every point of a small target through the
/// scalar tail.
pub const WIDE_FROM: usize = 16;

/// Runs `op` with the widest vector unit worth using for `n` points (see the
/// module docs): AVX2 + FMA below [`WIDE_FROM`] points when the machine has
/// it, otherwise the best instruction set of [`pulp::Arch`].
///
/// ```
/// use vs_geom::kernels::{dispatch, pulp::{Simd, WithSimd}};
/// struct Lanes;
/// impl WithSimd for Lanes {
///     type Output = usize;
///     fn with_simd<S: Simd>(self, _: S) -> usize {
///         core::mem::size_of::<S::f64s>() / 8
///     }
/// }
/// let lanes = dispatch(4, Lanes);
/// assert!([1, 2, 4].contains(&lanes));
/// ```
#[inline]
pub fn dispatch<Op: WithSimd>(n: usize, op: Op) -> Op::Output {
    #[cfg(target_arch = "x86_64")]
    if n < WIDE_FROM
        && let Some(v3) = pulp::x86::V3::try_new()
    {
        return Simd::vectorize(v3, op);
    }
    let _ = n;
    Arch::new().dispatch(op)
}
