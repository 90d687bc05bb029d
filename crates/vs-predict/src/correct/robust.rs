//! Robust weights for the Gauss-Newton step (10): iteratively reweighted least
//! squares with an M-estimator of the point residual norms.

use crate::estimator::Estimator;
use crate::recovery::Recovery;
use crate::scheme::Correction;
use crate::workspace::MeasuredRows;
use nalgebra::Vector6;
use vs_geom::{IllConditioned, MEstimator, NormalEquations, point_interaction};

impl Estimator {
    /// The M-estimator of the scheme, if any.
    pub(crate) fn robust(&self) -> Option<MEstimator> {
        match self.scheme().correction {
            Correction::ImagePose { robust, .. } => robust,
            Correction::Image | Correction::Filter => None,
        }
    }
}

/// `sum_k w_k |s_k - (x_k, y_k)|^2` (all weights 1 when `w` is `None`).
pub(super) fn weighted_sum_sq(
    x: &[f64],
    y: &[f64],
    mx: &[f64],
    my: &[f64],
    w: Option<&[f64]>,
) -> f64 {
    let mut sq = 0.0;
    for k in 0..x.len() {
        let (ex, ey) = (mx[k] - x[k], my[k] - y[k]);
        sq += w.map_or(1.0, |w| w[k]) * (ex * ex + ey * ey);
    }
    sq
}

/// The solution of one Gauss-Newton step, or why the normal equations refused it.
pub(super) type Step = core::result::Result<Vector6<f64>, IllConditioned>;

/// One iterate of iteratively reweighted least squares over the `m` rows:
/// the M-estimator weights of the point residual norms `|s_k - f_s(x_m)_k|`
/// (into `rec.w`), the weighted sum of squares, and, when `solve`, the
/// solution of the weighted normal equations `L^T W L delta = L^T W e`.
pub(super) fn weighted_step(
    rec: &mut Recovery,
    est: MEstimator,
    rows: MeasuredRows<'_>,
    solve: bool,
    min_pivot_ratio: f64,
) -> vs_geom::Result<(f64, Option<Step>)> {
    let MeasuredRows { x, y, iz, mx, my } = rows;
    let m = x.len();
    for k in 0..m {
        let (ex, ey) = (mx[k] - x[k], my[k] - y[k]);
        rec.res[k] = (ex * ex + ey * ey).sqrt();
    }
    rec.weights.weights(est, &rec.res[..m], &mut rec.w[..m])?;
    let wsq = weighted_sum_sq(x, y, mx, my, Some(&rec.w[..m]));
    if !solve {
        return Ok((wsq, None));
    }
    let mut ne = NormalEquations::new();
    for k in 0..m {
        let sw = rec.w[k].sqrt();
        if !(sw > 0.0) {
            continue;
        }
        let l = point_interaction(&vs_geom::ImagePoint::new(x[k], y[k]), 1.0 / iz[k]);
        ne.add_row(&(l.row(0) * sw), (mx[k] - x[k]) * sw);
        ne.add_row(&(l.row(1) * sw), (my[k] - y[k]) * sw);
    }
    Ok((wsq, Some(ne.try_solve(min_pivot_ratio))))
}
