//! Correction in the image, eq (9): the frame's measurements checked, counted
//! and packed, the innovation `s - s_m` summed over them, and `s_m <- s` where
//! measured.

use crate::error::{PredictError, Result};
use crate::estimator::{Estimator, EstimatorData};
use crate::measurements::Measurements;
use crate::workspace::Source;
use vs_geom::kernels::Xy;
use vs_geom::kernels::reduce::residual_sum_sq;

impl Estimator {
    /// Checks the visible measurements, counts them (M), packs them into
    /// `data.rows` and sums the squared innovation `|s - s_m|^2` over them.
    /// With every feature visible the pass is branch-free and vectorised; a
    /// non-finite value is then located by a second, scalar pass.
    pub(super) fn gather_measurements(
        data: &mut EstimatorData,
        meas: &Measurements,
        defer: bool,
    ) -> Result<(usize, Option<f64>)> {
        let n = meas.len();
        let f = data.bufs.get(data.bufs.xy);
        let (fx, fy) = (&f.x, &f.y);
        let rows = &mut data.rows;
        let (mx, my, visible) = (meas.x(), meas.y(), meas.visible());
        let m = visible.iter().filter(|&&v| v).count();
        rows.measured = m;
        if m == n && defer {
            return Ok((m, None));
        }
        let sq = if m == n {
            // the measurement arrays are read as they are (both of length N:
            // the measurements' checked above, the features' by construction)
            residual_sum_sq(Xy::truncated([fx, fy]), Xy::truncated([mx, my]))
                .map_err(|e| PredictError::geom("innovation", e))?
        } else {
            let mut sq = 0.0;
            let packed = (0..n).filter(|&i| visible[i]);
            for (k, i) in packed.enumerate() {
                rows.index[k] = i;
                rows.mx[k] = mx[i];
                rows.my[k] = my[i];
                let (ex, ey) = (mx[i] - fx[i], my[i] - fy[i]);
                sq += ex * ex + ey * ey;
            }
            sq
        };
        if !sq.is_finite() {
            Self::check_measurements(meas)?;
        }
        Ok((m, Some(sq)))
    }

    /// The error for the first non-finite visible measurement, if any. Called
    /// when a sum over the measurements is not finite: `s_m` is finite (an
    /// invariant of the data), so the cause is a measurement, or an overflow
    /// of finite ones (then `Ok`).
    #[cold]
    pub(super) fn check_measurements(meas: &Measurements) -> Result<()> {
        let (mx, my, visible) = (meas.x(), meas.y(), meas.visible());
        match (0..meas.len()).find(|&i| visible[i] && !(mx[i].is_finite() && my[i].is_finite())) {
            Some(index) => Err(PredictError::NonFinite {
                what: "measurement",
                index,
                value: if mx[index].is_finite() {
                    my[index]
                } else {
                    mx[index]
                },
            }),
            None => Ok(()),
        }
    }
}

/// Eq (9): points the features at the measured buffer, holding this frame's
/// measurements where visible and the `s_m` of buffer `from` elsewhere (with
/// every feature visible, the measurements alone: two copies), and sets the
/// measured flags. The visible rows are those packed by the frame's gather.
pub(super) fn show_measurements(data: &mut EstimatorData, meas: &Measurements, from: Source) {
    let m = data.rows.measured;
    if m == meas.len() {
        let b = &mut data.bufs.measured;
        b.x.copy_from_slice(meas.x());
        b.y.copy_from_slice(meas.y());
    } else {
        let b = data.bufs.measured_from(from);
        for (k, &i) in data.rows.index[..m].iter().enumerate() {
            b.x[i] = data.rows.mx[k];
            b.y[i] = data.rows.my[k];
        }
    }
    data.bufs.xy = Source::Measured;
    data.bufs.flags.copy_from_slice(meas.visible());
}
