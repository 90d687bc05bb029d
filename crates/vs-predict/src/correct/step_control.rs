//! Step control for the Gauss-Newton step (10): the trial of a step along
//! `delta`, the full one when it lowers the residual, else halved until it
//! does (a backtracking line search), with the projection of the pose reached.

use super::robust::weighted_sum_sq;
use crate::estimator::{Estimator, EstimatorData};
use crate::measurements::Measurements;
use crate::report::FallbackReason;
use crate::workspace::MeasuredRows;
use nalgebra::Vector6;
use vs_geom::{GeomError, Pose, Twist};

/// With step control, the most halvings of a Gauss-Newton step before the
/// update is refused ([`crate::FallbackReason::NoDescent`]): the last step
/// tried is `2^-10` of the full one.
pub const LINE_SEARCH_HALVINGS: usize = 10;

/// One Gauss-Newton step to try from the pose iterate.
#[derive(Clone, Copy, Debug)]
pub(super) struct StepTrial {
    /// The pose iterate `cMo_m`.
    pub(super) pose: Pose,
    /// The Gauss-Newton step `delta` (finite).
    pub(super) delta: Vector6<f64>,
    /// The (weighted) squared residual at `pose`, over the 2M coordinates.
    pub(super) sum_sq: f64,
    /// M, the measured rows.
    pub(super) m: usize,
    /// Every feature measured and no update to follow: only the depths are
    /// projected, with the residual in the same pass.
    pub(super) depths_only: bool,
    /// Whether to halve a step that does not lower the residual (`recovery`).
    pub(super) step_control: bool,
}

/// How a [`StepTrial`] ended.
#[derive(Clone, Copy, Debug)]
pub(super) enum TrialOutcome {
    /// The pose reached, projected into `bufs.next`.
    Accepted(Pose),
    /// No step lowers the residual, which is zero to rounding: the iterate
    /// stands, converged.
    Converged,
    /// The step is refused.
    Refused(FallbackReason),
}

impl Estimator {
    /// Tries `trial`: `cMo_m <- exp(-alpha delta^) cMo_m` with `alpha = 1`,
    /// then, with step control, halved up to [`LINE_SEARCH_HALVINGS`] times
    /// while the residual does not drop; refused when a point would go at or
    /// behind the camera (without step control: at once). `fused_sq` carries
    /// the residual a fused projection gave (with every row visible it comes
    /// out of the projection itself: one comparison).
    pub(super) fn try_step(
        &self,
        data: &mut EstimatorData,
        meas: &Measurements,
        trial: StepTrial,
        fused_sq: &mut Option<f64>,
    ) -> TrialOutcome {
        let StepTrial {
            pose,
            delta,
            sum_sq: sq,
            m,
            depths_only: last_all_visible,
            step_control,
        } = trial;
        let robust = self.robust();
        let mut alpha = 1.0;
        let mut halvings = 0;
        loop {
            // cMo_m <- exp(-alpha delta^) cMo_m
            let next = Twist::from_vector6(&delta).exp(-alpha) * pose;
            let projected = if last_all_visible {
                self.target()
                    .project_depths_measured(&next, &mut data.bufs.next, meas.x(), meas.y())
                    .map(|sq| *fused_sq = Some(sq))
            } else {
                self.target().project_soa(&next, &mut data.bufs.next)
            };
            data.depths_only = last_all_visible && projected.is_ok();
            let refusal = match projected {
                Err(e) => Some(match e {
                    GeomError::PointBehindCamera { index, z, .. } => {
                        FallbackReason::StepBehindCamera { index, z }
                    }
                    _ => FallbackReason::IllConditioned {
                        pivot_ratio: 0.0,
                        pivot_index: 0,
                    },
                }),
                Ok(()) if step_control => {
                    let next_sq = match *fused_sq {
                        Some(sq) => sq,
                        None => {
                            let MeasuredRows { x, y, mx, my, .. } =
                                data.rows.packed(&data.bufs.next, meas, m);
                            let w = robust.map(|_| &data.recovery.w[..m]);
                            let sq = weighted_sum_sq(x, y, mx, my, w);
                            if robust.is_none() {
                                *fused_sq = Some(sq);
                            }
                            sq
                        }
                    };
                    (!(next_sq <= sq)).then_some(FallbackReason::NoDescent {
                        residual: (sq / (2 * m) as f64).sqrt(),
                    })
                }
                Ok(()) => None,
            };
            match refusal {
                None => return TrialOutcome::Accepted(next),
                Some(FallbackReason::NoDescent { residual })
                    if residual < 1e-12 || delta.norm() < 1e-12 =>
                {
                    // at the minimum to rounding: nothing to lower, the
                    // model stands (converged, not refused)
                    data.depths_only = false;
                    return TrialOutcome::Converged;
                }
                Some(reason) if !step_control || halvings >= LINE_SEARCH_HALVINGS => {
                    data.depths_only = false;
                    return TrialOutcome::Refused(reason);
                }
                Some(_) => {
                    *fused_sq = None;
                    alpha *= 0.5;
                    halvings += 1;
                }
            }
        }
    }
}
