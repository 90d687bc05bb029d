//! A correction that cannot get lost: closed-form (re)initialisation of the
//! pose model, the planar ambiguity tracked through the motion, and the
//! scratch of robust weights.
//!
//! - **(Re)initialisation.** [`vs_geom::solve_pnp`] on the measured points
//!   gives the candidate poses (refined by Levenberg-Marquardt). With 3 points
//!   the (up to 4) P3P poses all explain the image: the one nearest the current
//!   model is taken. With a planar target the two sides of the planar
//!   ambiguity are both minima: the better is taken, and the other is kept as
//!   an alternative hypothesis when its residual is within
//!   `AMBIGUOUS_RMS` (or three times the better one).
//! - **The planar ambiguity.** The alternative is moved by every prediction
//!   with the motion the camera made, and refined by one Levenberg-Marquardt
//!   step per frame. The true side keeps explaining the new images; the false
//!   one does not move as a rigid pose would. So at each correction the
//!   hypothesis whose residual is the lower by a factor of two becomes the
//!   model, and the alternative is dropped after `ALT_LOSSES` frames in a row
//!   in which it explains the image at least twice worse.

use super::pose::{PoseOutcome, PoseUpdate};
use crate::error::{PredictError, Result};
use crate::estimator::{Estimator, EstimatorData};
use crate::measurements::Measurements;
use crate::report::CorrectionReport;
use vs_geom::{MIN_DEPTH, Pose, refine_pose, solve_pnp};

/// A second planar solution is kept when its RMS residual is at most this
/// (normalized units, about 0.8 px at 800 px; or three times the better one).
const AMBIGUOUS_RMS: f64 = 1e-3;
/// Frames in a row in which the alternative explains the image at least twice
/// worse than the model before it is dropped.
const ALT_LOSSES: usize = 10;
/// While the planar ambiguity is unresolved and no alternative is held, the
/// closed form is solved again every this many frames, for up to
/// `AMBIGUITY_WINDOW` frames after a (re)initialisation: seen frontally the two
/// minima merge into one, and they part as the view turns.
const AMBIGUITY_PERIOD: usize = 5;
const AMBIGUITY_WINDOW: usize = 250;

impl Estimator {
    /// With `recovery`, before the Gauss-Newton iterations: the closed form at
    /// the first frame after a reset or after
    /// [`crate::PoseCorrectionThresholds::reinit_after_refusals`] refusals in
    /// a row (with 4 or more points); otherwise the planar alternative
    /// weighed against the model.
    pub(super) fn recover_before(
        &self,
        data: &mut EstimatorData,
        meas: &Measurements,
        m: usize,
        report: &mut CorrectionReport,
    ) -> Result<()> {
        let r = &data.recovery;
        let stuck = r.refusals >= self.thresholds().reinit_after_refusals && m >= 4;
        if !r.initialised || stuck {
            let current = r.initialised.then_some(data.c_m_o_m);
            if let Some((pose, _)) = self.closed_form(data, meas, m, current.as_ref()) {
                self.adopt(data, pose, false)?;
                report.reinitialised = true;
            }
            data.recovery.initialised = true;
            data.recovery.refusals = 0;
        } else if self.weigh_alternative(data, meas, m) {
            let pose = data.c_m_o_m;
            self.adopt(data, pose, false)?;
        }
        Ok(())
    }
}

impl Estimator {
    /// Packs the `m` measured points (object points and measurements) into the
    /// recovery scratch; returns their count.
    fn pack_measured(&self, data: &mut EstimatorData, meas: &Measurements, m: usize) -> usize {
        let n = meas.len();
        let pts = self.o_points();
        let r = &mut data.recovery;
        if m == n {
            r.o_sub[..n].copy_from_slice(pts);
            r.sx[..n].copy_from_slice(meas.x());
            r.sy[..n].copy_from_slice(meas.y());
        } else {
            for k in 0..m {
                let i = data.rows.index[k];
                r.o_sub[k] = pts[i];
                r.sx[k] = data.rows.mx[k];
                r.sy[k] = data.rows.my[k];
            }
        }
        m
    }

    /// How well `c_m_o` explains the packed points: the RMS residual per
    /// coordinate, or with robust weights the median of the point residual
    /// norms over sqrt(2) (the same unit, blind to a minority of outliers).
    /// `None` when a point is at or behind the camera.
    fn score_packed(&self, data: &mut EstimatorData, m: usize, c_m_o: &Pose) -> Option<f64> {
        let robust = self.robust();
        let r = &mut data.recovery;
        let mut sq = 0.0;
        for k in 0..m {
            let c_p = c_m_o.transform_point(&r.o_sub[k]);
            if !(c_p.z > MIN_DEPTH) {
                return None;
            }
            let (ex, ey) = (r.sx[k] - c_p.x / c_p.z, r.sy[k] - c_p.y / c_p.z);
            let e2 = ex * ex + ey * ey;
            sq += e2;
            r.res[k] = e2;
        }
        if robust.is_some() {
            let buf = &mut r.res[..m];
            let med = *buf
                .select_nth_unstable_by(m.div_ceil(2) - 1, f64::total_cmp)
                .1;
            Some((med / 2.0).sqrt())
        } else {
            Some((sq / (2 * m) as f64).sqrt())
        }
    }

    /// The closed-form pose of the `m` measured points (see the module docs)
    /// and its score, when it explains them better than `current` (whose score
    /// is computed here; `None` for "any pose is better"). Sets the planar
    /// alternative. No allocation.
    fn closed_form(
        &self,
        data: &mut EstimatorData,
        meas: &Measurements,
        m: usize,
        current: Option<&Pose>,
    ) -> Option<(Pose, f64)> {
        let m = self.pack_measured(data, meas, m);
        let r = &data.recovery;
        let sol = solve_pnp(&r.o_sub[..m], &r.sx[..m], &r.sy[..m]).ok()?;
        let cands = sol.as_slice();
        let near = |p: &Pose| {
            current.map_or(0.0, |c| {
                let (dt, dr) = c.distance(p);
                dt + dr
            })
        };
        let (chosen, alt) = if m == 3 {
            // every P3P pose explains three points: the one nearest the model
            let best = cands
                .iter()
                .min_by(|a, b| near(&a.c_m_o).total_cmp(&near(&b.c_m_o)))?;
            (best.c_m_o, None)
        } else {
            let best = sol.best();
            let alt = (sol.planar() && cands.len() > 1)
                .then(|| cands[1])
                .filter(|a| a.rms <= AMBIGUOUS_RMS.max(3.0 * best.rms))
                .map(|a| a.c_m_o);
            (best.c_m_o, alt)
        };
        let score = self.score_packed(data, m, &chosen)?;
        if let Some(c) = current
            && self
                .score_packed(data, m, c)
                .is_some_and(|cur| cur <= score)
        {
            return None;
        }
        data.recovery.alt = alt;
        data.recovery.alt_losses = 0;
        data.recovery.unresolved = sol.planar().then_some(0);
        Some((chosen, score))
    }

    /// The planar alternative against the model on this frame's `m` measured
    /// points: refined by one Levenberg-Marquardt step; swapped in when it
    /// explains them at least twice better; dropped after losing
    /// `ALT_LOSSES` frames in a row. Returns whether the model changed.
    fn weigh_alternative(&self, data: &mut EstimatorData, meas: &Measurements, m: usize) -> bool {
        if m < 4 {
            return false;
        }
        let m = self.pack_measured(data, meas, m);
        if data.recovery.alt.is_none() {
            let Some(k) = data.recovery.unresolved else {
                return false;
            };
            data.recovery.unresolved = (k < AMBIGUITY_WINDOW).then_some(k + 1);
            if k % AMBIGUITY_PERIOD != AMBIGUITY_PERIOD - 1 {
                return false;
            }
            // the closed form again: a second minimum, the one farther from
            // the model, becomes the alternative
            let r = &data.recovery;
            let Ok(sol) = solve_pnp(&r.o_sub[..m], &r.sx[..m], &r.sy[..m]) else {
                return false;
            };
            let model = data.c_m_o_m;
            let far = |p: &Pose| {
                let (dt, dr) = model.distance(p);
                dt + dr
            };
            data.recovery.alt = sol
                .as_slice()
                .iter()
                .max_by(|a, b| far(&a.c_m_o).total_cmp(&far(&b.c_m_o)))
                .filter(|a| far(&a.c_m_o) > 1e-3 && sol.as_slice().len() > 1)
                .map(|a| a.c_m_o);
            data.recovery.alt_losses = 0;
        }
        let Some(alt) = data.recovery.alt else {
            return false;
        };
        let r = &data.recovery;
        let Ok(refined) = refine_pose(&alt, &r.o_sub[..m], &r.sx[..m], &r.sy[..m], None, 1) else {
            data.recovery.alt = None;
            return false;
        };
        let model = data.c_m_o_m;
        let (Some(sa), Some(sm)) = (
            self.score_packed(data, m, &refined.c_m_o),
            self.score_packed(data, m, &model),
        ) else {
            data.recovery.alt = None;
            return false;
        };
        if sa < 0.5 * sm && sm > 1e-9 {
            data.recovery.alt = Some(model);
            data.recovery.alt_losses = 0;
            data.c_m_o_m = refined.c_m_o;
            return true;
        }
        data.recovery.alt = Some(refined.c_m_o);
        if sa > 2.0 * sm {
            data.recovery.alt_losses += 1;
            if data.recovery.alt_losses >= ALT_LOSSES {
                // resolved: the alternative lost decisively
                data.recovery.alt = None;
                data.recovery.unresolved = None;
            }
        } else {
            data.recovery.alt_losses = 0;
        }
        false
    }
}

impl Estimator {
    /// Makes `pose` the model: projected into `bufs.current` (over the
    /// iterate's projection when `in_place`, else through `bufs.next`), and
    /// the features shown as that projection (all flagged predicted until the
    /// commit of (11)).
    fn adopt(&self, data: &mut EstimatorData, pose: Pose, in_place: bool) -> Result<()> {
        let out = if in_place {
            &mut data.bufs.current
        } else {
            data.bufs.free_next()
        };
        self.target()
            .project_soa(&pose, out)
            .map_err(|e| PredictError::geom("closed-form pose model", e))?;
        data.c_m_o_m = pose;
        data.depths_only = false;
        if in_place {
            data.bufs.show_current();
        } else {
            data.bufs.show_next();
        }
        Ok(())
    }

    /// After this frame's update: counts refusals, and when the residual says
    /// the model is inconsistent (above
    /// [`crate::PoseCorrectionThresholds::reinit_residual`]) replaces it by the
    /// closed-form pose if that explains the measurements better.
    pub(super) fn recover_after(
        &self,
        data: &mut EstimatorData,
        meas: &Measurements,
        m: usize,
        outcome: PoseOutcome,
        report: &mut CorrectionReport,
    ) -> Result<PoseOutcome> {
        match outcome {
            Ok(_) => data.recovery.refusals = 0,
            Err(_) => data.recovery.refusals += 1,
        }
        if report.reinitialised {
            return Ok(outcome);
        }
        // after an update, `bufs.current` holds the iterate's projection,
        // which the closed form replaces
        let (res, current, in_place) = match &outcome {
            Ok(u) => (u.residual, u.c_m_o, true),
            Err(_) => (report.innovation, data.c_m_o_m, false),
        };
        // with 3 points every P3P pose explains them exactly: a closed form
        // would always look better than a tracked model, so it replaces one
        // only with 4 or more
        if res <= self.thresholds().reinit_residual || m < 4 {
            return Ok(outcome);
        }
        match self.closed_form(data, meas, m, Some(&current)) {
            Some((pose, score)) => {
                self.adopt(data, pose, in_place)?;
                data.recovery.refusals = 0;
                report.reinitialised = true;
                Ok(Ok(PoseUpdate {
                    c_m_o: pose,
                    residual: score,
                    iterations: 0,
                }))
            }
            None => Ok(outcome),
        }
    }
}
