//! The prediction step: (4)(5) or (8) over one frame period.

use crate::error::{PredictError, Result};
use crate::estimator::{Estimator, EstimatorData};
use crate::image::{image_step, image_step_all};
use crate::motion::Motion;
use crate::pose_model::integrate_pose;
use crate::scheme::Prediction;
use vs_geom::{GeomError, MIN_DEPTH};

impl Estimator {
    /// Prediction between frames with the camera's motion over the period
    /// ([`Motion`]: the twist applied over `tau`, or the measured displacement
    /// `c0Mc1` as it is).
    ///
    /// - [`Prediction::Image`], eqs (4)(5): one Euler step of every `s_m` and
    ///   `Z_m` with `L_s(s_m, Z_m)` and `L_Z(s_m, Z_m)` applied to `tau c_v`
    ///   (`log(c0Mc1)` for a displacement). A scheme that corrects the pose also
    ///   moves its pose model by the exact motion, `cMo_m <- c0Mc1^-1 cMo_m`.
    /// - [`Prediction::Pose`], eq (8): `cMo_m` is integrated
    ///   ([`crate::integrate_pose`]), then `s_m = f_s(x_m)`, `Z_m = f_Z(x_m)`;
    ///   with the filter correction the filter predicts too
    ///   ([`crate::PoseFilter::predict`]: the same pose, its covariance grown
    ///   by the motion's noise).
    ///
    /// Every feature is flagged predicted afterwards. No allocation.
    ///
    /// # Errors
    ///
    /// A bad motion (see [`Motion::validate`]: a non-finite twist or
    /// displacement, [`PredictError::NonFinite`] naming the component; `tau <= 0`
    /// or non-finite, [`PredictError::BadPeriod`]), data built for another
    /// estimator, a predicted depth at or below [`vs_geom::MIN_DEPTH`] or a
    /// pose model that puts a point there ([`PredictError::Geom`] with
    /// [`GeomError::PointBehindCamera`] and the point's index), a non-finite
    /// prediction (Euler (4)(5) can blow up, for example after a long rotation
    /// with all features missing). On error the estimate and the pose model
    /// are unchanged.
    ///
    /// # Recovery of a lost image model
    ///
    /// When the image prediction (4)(5) fails (a feature at or behind the
    /// camera plane, a non-finite value, or for a pose-correcting scheme the
    /// pose model moved with it putting a point there), the estimate is the
    /// last consistent one and the data records that its image model is
    /// lost: every later `predict` returns [`PredictError::ModelLost`] and
    /// changes nothing, so that a caller who ignores the error keeps finite
    /// features (the last consistent ones, with the measurements copied in by
    /// `correct`) instead of predicting from an inconsistent model, until
    /// [`EstimatorData::reset`] re-initialises it from a pose.
    pub fn predict(&self, data: &mut EstimatorData, motion: &Motion) -> Result<()> {
        self.check_data(data)?;
        match self.scheme().prediction {
            Prediction::Image => {
                // the motion is checked as its twist is formed
                let (v6, tau) = motion.checked_held_twist()?;
                refuse_lost(data)?;
                // the step goes into `image_next`, never a source
                let (out, xy, z) = data.bufs.image_step_buffers();
                let step = image_step_all(&xy.x, &xy.y, &z.z, out, &v6, tau, MIN_DEPTH);
                if let Err(i) = step {
                    let f = data.estimate();
                    let (s, z) = image_step(&f.point(i), f.z()[i], &v6, tau);
                    data.lost = Some((i, if z.is_finite() { z } else { s.x + s.y }));
                    return Err(if z.is_finite() && s.is_finite() {
                        PredictError::geom(
                            "image prediction (4)(5)",
                            GeomError::PointBehindCamera {
                                index: i,
                                z,
                                min: MIN_DEPTH,
                            },
                        )
                    } else {
                        PredictError::NonFinite {
                            what: "predicted feature (4)(5)",
                            index: i,
                            value: if z.is_finite() {
                                if s.x.is_finite() { s.y } else { s.x }
                            } else {
                                z
                            },
                        }
                    });
                }
                if data.has_pose {
                    // the pose model moves by the exact motion; its projection is
                    // kept for the next pose correction (10)
                    let next = motion.move_target(&data.c_m_o_m);
                    if let Err(e) = self.target().project_soa(&next, data.bufs.free_next()) {
                        let value = match e {
                            GeomError::PointBehindCamera { z, .. } => z,
                            GeomError::NonFinite { value, .. } => value,
                            _ => f64::NAN,
                        };
                        let index = match e {
                            GeomError::PointBehindCamera { index, .. }
                            | GeomError::NonFinite { index, .. } => index,
                            _ => 0,
                        };
                        data.lost = Some((index, value));
                        return Err(PredictError::geom(
                            "pose model moved with the image prediction",
                            e,
                        ));
                    }
                    data.c_m_o_m = next;
                    data.bufs.swap_pose();
                    data.bufs.current_valid = true;
                }
                data.bufs.show_image_step();
            }
            Prediction::Pose(integrator) => {
                motion.validate()?;
                refuse_lost(data)?;
                let next = integrate_pose(&data.c_m_o_m, motion, integrator)?;
                self.target()
                    .project_soa(&next, data.bufs.free_next())
                    .map_err(|e| PredictError::geom("pose prediction (8)", e))?;
                if let (Some(f), Some(d)) = (self.filter(), data.filter.as_mut()) {
                    // the same exact motion of the same pose (the filter's
                    // estimate is `c_m_o_m`), and its covariance grows by the
                    // motion's noise
                    f.predict(d, motion)?;
                }
                data.c_m_o_m = next;
                data.bufs.show_next();
            }
        }
        if let Some(alt) = data.recovery.alt {
            // the other side of the planar ambiguity moves with the camera too
            // (dropped if the motion puts a point behind it)
            let next = motion.move_target(&alt);
            data.recovery.alt = Some(next).filter(|p| {
                self.o_points()
                    .iter()
                    .all(|o_p| p.transform_point(o_p).z > MIN_DEPTH)
            });
        }
        Ok(())
    }
}

/// [`PredictError::ModelLost`] once an image prediction has failed.
fn refuse_lost(data: &EstimatorData) -> Result<()> {
    match data.lost {
        Some((index, value)) => Err(PredictError::ModelLost { index, value }),
        None => Ok(()),
    }
}
