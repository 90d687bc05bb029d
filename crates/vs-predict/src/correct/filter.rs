//! The filter correction: the pose filter's update ([`crate::PoseFilter::update`])
//! with every measured point, then (11) on its estimate: `s_m <- s` where
//! measured, `f_s(x_m)` elsewhere, `Z_m <- f_Z(x_m)`.

use super::image::show_measurements;
use crate::error::{PredictError, Result};
use crate::estimator::{Estimator, EstimatorData};
use crate::filter::UpdateStart;
use crate::measurements::Measurements;
use crate::report::{CorrectionReport, FallbackReason};
use crate::workspace::Source;
use vs_geom::GeomError;

impl Estimator {
    /// The filter's update over this frame's measurements (`m` of them,
    /// gathered), and the commit of its estimate as the pose model. An
    /// estimate that would put a model point at or behind the camera is not
    /// taken: the filter is put back to its prediction and the frame falls
    /// back to (9) with [`FallbackReason::StepBehindCamera`].
    pub(super) fn filter_correction(
        &self,
        data: &mut EstimatorData,
        meas: &Measurements,
        report: &mut CorrectionReport,
    ) -> Result<()> {
        let (Some(filter), Some(fd)) = (self.filter(), data.filter.as_mut()) else {
            return Err(PredictError::DimensionMismatch {
                what: "estimator data (built for another estimator)",
                expected: 1,
                got: 0,
            });
        };
        let (before, p_before) = (*fd.c_m_o(), *fd.covariance());
        let update = filter.update(fd, meas)?;
        let pose = *fd.c_m_o();
        let moved = update.accepted > 0 || update.start != UpdateStart::Prediction;
        if !moved {
            return Ok(());
        }
        if let Err(e) = self.target().project_soa(&pose, data.bufs.free_next()) {
            fd.restore(&before, &p_before);
            report.fallback = Some(match e {
                GeomError::PointBehindCamera { index, z, .. } => {
                    FallbackReason::StepBehindCamera { index, z }
                }
                _ => FallbackReason::StepBehindCamera {
                    index: 0,
                    z: f64::NAN,
                },
            });
            return Ok(());
        }
        data.c_m_o_m = pose;
        data.depths_only = false;
        data.bufs.show_next();
        // the residual of the measured points at the new estimate
        let (cur, visible) = (&data.bufs.current, meas.visible());
        let sq: f64 = (0..meas.len())
            .filter(|&i| visible[i])
            .map(|i| (meas.x()[i] - cur.x[i]).powi(2) + (meas.y()[i] - cur.y[i]).powi(2))
            .sum();
        report.residual = (sq / (2 * report.measured) as f64).sqrt();
        report.pose_corrected = true;
        report.iterations = update.iterations;
        report.reinitialised = update.start == UpdateStart::Reinitialised;
        show_measurements(data, meas, Source::Current);
        data.bufs.z = Source::Current;
        Ok(())
    }
}
