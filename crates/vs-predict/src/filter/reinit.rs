//! Gated (re)initialisation of the pose filter from closed-form poses: when
//! 3 or more points are measured, every PnP candidate ([`vs_geom::solve_pnp`]:
//! all P3P roots, both IPPE poses of a planar target) is scored against the
//! filter's prediction, and the best one becomes the iterated update's
//! starting point, so that a filter whose linearisation point is far off (the
//! first fix, or a flipped model) still converges to the right minimum.
//!
//! The score of a starting pose `x = cMo_est exp(xi^)` is the frame's MAP
//! cost with the measurement term truncated at the gate,
//!
//! ```text
//! J(x) = xi^T P^-1 xi + sum_measured min(|s_meas,i - s_i(x)|^2 / sigma^2, g)
//! ```
//!
//! (`g` the gate's bound, also the cost of a point behind the camera). A
//! candidate whose `xi^T P^-1 xi` is beyond the chi-square quantile of 6 dof
//! at the gate's probability is inconsistent with the filter and not scored:
//! a right model (small `P`, the prediction reprojecting to the noise) is
//! never replaced by a P3P root that reprojects as well but lies elsewhere,
//! since the root pays its distance in `xi^T P^-1 xi`. When the estimate is
//! lost (every measured point gated for [`super::FilterConfig::lost_after`]
//! frames in a row), the prior term is dropped, the candidate of least
//! reprojection cost replaces the estimate and the covariance is reset to the
//! prior.

use super::{FilterData, PoseFilter};
use crate::measurements::Measurements;
use nalgebra::Matrix6;
use vs_geom::{Pose, Twist, solve_pnp};

/// Where the iterated update starts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UpdateStart {
    /// At the prediction (no PnP, or no candidate scored better).
    #[default]
    Prediction,
    /// At a PnP candidate consistent with the prediction that scored better.
    Candidate,
    /// The estimate was lost: replaced by the best PnP candidate, the
    /// covariance reset to the prior.
    Reinitialised,
}

impl PoseFilter {
    /// The chosen start (module docs), or `None` to start at the prediction:
    /// the pose and whether the estimate was lost (reset the covariance).
    pub(super) fn pnp_start(
        &self,
        data: &mut FilterData,
        meas: &Measurements,
        x0: &Pose,
        p0_inv: &Matrix6<f64>,
    ) -> Option<(Pose, UpdateStart)> {
        let mut m = 0;
        for i in (0..self.o_points.len()).filter(|&i| meas.visible()[i]) {
            data.pnp_o[m] = self.o_points[i];
            data.pnp_x[m] = meas.x()[i];
            data.pnp_y[m] = meas.y()[i];
            m += 1;
        }
        let sols = solve_pnp(&data.pnp_o[..m], &data.pnp_x[..m], &data.pnp_y[..m]).ok()?;
        let lost = data.lost_frames >= self.config.lost_after;
        let mut best: Option<(f64, Pose)> = None;
        for sol in sols.as_slice() {
            let m2 = if lost {
                0.0
            } else {
                let xi = Twist::log(&x0.inv_mul(&sol.c_m_o)).to_vector6();
                xi.dot(&(p0_inv * xi))
            };
            if !(m2 <= self.consistent_bound) {
                continue;
            }
            let j = m2 + self.residual_cost(meas, &sol.c_m_o);
            if best.is_none_or(|(bj, _)| j < bj) {
                best = Some((j, sol.c_m_o));
            }
        }
        let (j, pose) = best?;
        if lost {
            return Some((pose, UpdateStart::Reinitialised));
        }
        (j < self.residual_cost(meas, x0)).then_some((pose, UpdateStart::Candidate))
    }

    /// `sum_measured min(|r_i|^2 / sigma^2, g)` at `x` (module docs).
    fn residual_cost(&self, meas: &Measurements, x: &Pose) -> f64 {
        let r_var = self.config.pixel_sigma * self.config.pixel_sigma;
        let g = self.gate_bound.min(1e300);
        (0..self.o_points.len())
            .filter(|&i| meas.visible()[i])
            .map(|i| {
                let c_p = x.transform_point(&self.o_points[i]);
                if !(c_p.z > vs_geom::MIN_DEPTH) {
                    return g;
                }
                let (rx, ry) = (meas.x()[i] - c_p.x / c_p.z, meas.y()[i] - c_p.y / c_p.z);
                ((rx * rx + ry * ry) / r_var).min(g)
            })
            .sum()
    }
}
