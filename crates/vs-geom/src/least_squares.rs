//! The right-hand sides of the per-frame least-squares problems of eq (3):
//! the squared residual of the correction (10), `L*^T (s - s*)` and
//! `K (s - s*)` of the law (14), each with the length check of its arrays
//! (the vectorised passes are [`crate::kernels`]).

use crate::error::Result;
use crate::kernels::reduce::{COLUMN_PAIR, ErrorProduct};
use crate::kernels::{Xy, Xyz, interaction, reduce};
use nalgebra::Vector6;

/// `sum_i (sx[i] - x[i])^2 + (sy[i] - y[i])^2`: the squared norm of the
/// residual between measured features `s` and model features `(x, y)`, stored
/// as separate arrays ([`reduce::residual_sum_sq`]).
///
/// ```
/// let sq = vs_geom::residual_sum_sq(&[0.0, 1.0], &[0.0, 0.0], &[0.1, 1.0], &[0.0, -0.2]).unwrap();
/// assert!((sq - 0.05).abs() < 1e-15);
/// ```
///
/// # Errors
///
/// Slices of different lengths (`DimensionMismatch`).
pub fn residual_sum_sq(x: &[f64], y: &[f64], sx: &[f64], sy: &[f64]) -> Result<f64> {
    check_lengths!(
        x.len(),
        [
            ("features y", y.len()),
            ("measurements x", sx.len()),
            ("measurements y", sy.len()),
        ],
    )?;
    reduce::residual_sum_sq(Xy::truncated([x, y]), Xy::truncated([sx, sy]))
}

/// What the control law with a constant interaction matrix needs from a
/// frame's features: see [`interaction_error_sums`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InteractionErrorSums {
    /// `L*^T e`, with `L*` eq (3) stacked at the desired features and depths.
    pub l_t_e: Vector6<f64>,
    /// `sum_i |e_i|^2 = ||s - s*||^2`.
    pub sum_sq: f64,
    /// `max_i max(|e_ix|, |e_iy|) = ||s - s*||_inf`.
    pub max_abs: f64,
}

impl From<ErrorProduct> for InteractionErrorSums {
    fn from(p: ErrorProduct) -> Self {
        Self {
            l_t_e: Vector6::from(p.product),
            sum_sq: p.sum_sq,
            max_abs: p.max_abs,
        }
    }
}

/// `L*^T (s - s*)` without forming `L*`: eq (3) evaluated at the desired
/// features `(x_star_i, y_star_i)` and inverse depths `inv_z_star_i = 1/Z*_i`,
/// transposed and applied to `e_i = (x_i - x_star_i, y_i - y_star_i)`, summed
/// over the features, with the squared and the infinity norms of `e` in the
/// same pass ([`interaction::transpose_error_product`]).
///
/// With `P = (L*^T L*)^+` computed once, `P L*^T e = L*^+ e` is the law (14)
/// with `Lhat = L*` in `O(N)` per frame and a memory traffic of five arrays.
/// Non-finite inputs give a non-finite `sum_sq` (the caller's check).
///
/// ```
/// let (xs, ys, izs) = ([-0.1, 0.1, 0.1], [-0.1, -0.1, 0.1], [2.0, 1.5, 1.25]);
/// let sums = vs_geom::interaction_error_sums(&xs, &ys, &izs, &[-0.09, 0.1, 0.1], &ys).unwrap();
/// // one residual, e_0 = (0.01, 0): L*^T e is 0.01 times the first row of (3)
/// assert!((sums.l_t_e[0] + 0.02).abs() < 1e-15 && (sums.l_t_e[3] - 0.01 * 0.01).abs() < 1e-15);
/// assert!((sums.max_abs - 0.01).abs() < 1e-15);
/// ```
///
/// # Errors
///
/// Slices of different lengths (`DimensionMismatch`).
pub fn interaction_error_sums(
    x_star: &[f64],
    y_star: &[f64],
    inv_z_star: &[f64],
    x: &[f64],
    y: &[f64],
) -> Result<InteractionErrorSums> {
    check_lengths!(
        x_star.len(),
        [
            ("desired features y", y_star.len()),
            ("desired inverse depths", inv_z_star.len()),
            ("features x", x.len()),
            ("features y", y.len()),
        ],
    )?;
    let desired = Xyz::truncated([x_star, y_star, inv_z_star]);
    interaction::transpose_error_product(desired, Xy::truncated([x, y])).map(Into::into)
}

/// `K (s - s*)` for a `6 x 2N` matrix `K` given by its column pairs (the
/// layout of [`reduce::column_pairs_product`]; for the control law, the
/// pseudo-inverse `L*^+` computed once), with `|s - s*|^2` and
/// `|s - s*|_inf`. The result's `l_t_e` is `K e`.
///
/// ```
/// // K = [I_2 0; 0 0] for one feature: K e = (e_x, e_y, 0, 0, 0, 0)
/// let mut k = [0.0; 16];
/// k[0] = 1.0;
/// k[9] = 1.0;
/// let p = vs_geom::column_pairs_error_product(&[k], &[0.1], &[0.2], &[0.4], &[-0.2])?;
/// assert!((p.l_t_e[0] - 0.3).abs() < 1e-15 && (p.l_t_e[1] + 0.4).abs() < 1e-15);
/// assert!((p.sum_sq - 0.25).abs() < 1e-15 && (p.max_abs - 0.4).abs() < 1e-15);
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
///
/// # Errors
///
/// Slices of different lengths (`DimensionMismatch`, naming the first).
pub fn column_pairs_error_product(
    columns: &[[f64; COLUMN_PAIR]],
    x_star: &[f64],
    y_star: &[f64],
    x: &[f64],
    y: &[f64],
) -> Result<InteractionErrorSums> {
    check_lengths!(
        x_star.len(),
        [
            ("column pairs", columns.len()),
            ("desired features y", y_star.len()),
            ("features x", x.len()),
            ("features y", y.len()),
        ],
    )?;
    let (desired, features) = (Xy::truncated([x_star, y_star]), Xy::truncated([x, y]));
    reduce::column_pairs_product(columns, desired, features).map(Into::into)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GeomError;

    #[test]
    fn sizes_checked_and_named() {
        assert!(matches!(
            interaction_error_sums(&[0.0; 3], &[0.0; 3], &[1.0; 2], &[0.0; 3], &[0.0; 3]),
            Err(GeomError::DimensionMismatch {
                what: "desired inverse depths",
                expected: 3,
                got: 2
            })
        ));
        // the first slice of the wrong length is named, whichever follow
        assert!(matches!(
            residual_sum_sq(&[0.0; 3], &[0.0; 3], &[0.0; 2], &[0.0; 4]),
            Err(GeomError::DimensionMismatch {
                what: "measurements x",
                expected: 3,
                got: 2
            })
        ));
        assert!(matches!(
            column_pairs_error_product(&[[0.0; 16]; 2], &[0.0; 3], &[0.0; 3], &[0.0; 3], &[0.0; 3]),
            Err(GeomError::DimensionMismatch {
                what: "column pairs",
                expected: 3,
                got: 2
            })
        ));
        let sq = residual_sum_sq(&[0.0; 3], &[0.0; 3], &[1.0; 3], &[0.0; 3]).expect("sizes");
        // three unit residuals: exact in floating point
        assert!((sq - 3.0).abs() < 1e-15);
    }

    /// The wrapper returns what its kernel returns (the same pass: equal to
    /// the last bit, checked within 1e-18 on values of order 1e-2).
    #[test]
    fn wrappers_equal_their_kernels() {
        let (xs, ys, izs) = (
            [-0.1, 0.1, 0.1, 0.0, 0.2],
            [-0.1, -0.1, 0.1, 0.3, 0.0],
            [2.0, 1.5, 1.25, 1.0, 0.8],
        );
        let (x, y) = (
            [-0.09, 0.1, 0.12, 0.01, 0.2],
            [-0.1, -0.08, 0.1, 0.3, -0.05],
        );
        let sums = interaction_error_sums(&xs, &ys, &izs, &x, &y).expect("sizes");
        let desired = Xyz::new([&xs, &ys, &izs]).expect("n");
        let p = interaction::transpose_error_product(desired, Xy::new([&x, &y]).expect("n"))
            .expect("n");
        let k = InteractionErrorSums::from(p);
        assert!((sums.l_t_e - k.l_t_e).amax() <= 1e-18);
        assert!(
            (sums.sum_sq - k.sum_sq).abs() <= 1e-18 && (sums.max_abs - k.max_abs).abs() <= 1e-18
        );
    }
}
