//! The prediction step: (4)(5) or (8) over one frame period.

use crate::error::{PredictError, Result};
use crate::estimator::{Estimator, EstimatorData};
use crate::image::{image_step, image_step_all};
use crate::pose_model::integrate_pose;
use crate::scheme::{PoseIntegrator, Prediction};
use vs_geom::{GeomError, MIN_DEPTH, Twist};

impl Estimator {
    /// Prediction between frames with the camera twist actually applied,
    /// `c_v` (camera frame, m/s and rad/s), over the period `tau > 0` seconds.
    ///
    /// - [`Prediction::Image`], eqs (4)(5): one Euler step of every `s_m` and
    ///   `Z_m` with `L_s(s_m, Z_m)` and `L_Z(s_m, Z_m)`. A scheme that corrects
    ///   the pose also moves its pose model by the exact motion,
    ///   `cMo_m <- exp(-tau c_v^) cMo_m`.
    /// - [`Prediction::Pose`], eq (8): `cMo_m` is integrated
    ///   ([`crate::integrate_pose`]), then `s_m = f_s(x_m)`, `Z_m = f_Z(x_m)`.
    ///
    /// Every feature is flagged predicted afterwards. No allocation.
    ///
    /// # Errors
    ///
    /// A non-finite twist ([`PredictError::NonFinite`] naming the component),
    /// `tau <= 0` or non-finite ([`PredictError::BadPeriod`]), data built for
    /// another estimator, a predicted depth at or below
    /// [`vs_geom::MIN_DEPTH`] or a pose model that puts a point there
    /// ([`PredictError::Geom`] with [`GeomError::PointBehindCamera`] and the
    /// point's index), a non-finite prediction (Euler (4)(5) can blow up, for
    /// example after a long rotation with all features missing). On error
    /// `data` is unchanged.
    pub fn predict(&self, data: &mut EstimatorData, c_v: &Twist, tau: f64) -> Result<()> {
        self.check_data(data)?;
        if !(tau.is_finite() && tau > 0.0) {
            return Err(PredictError::BadPeriod { tau });
        }
        let v6 = c_v.to_vector6();
        if let Some(index) = v6.iter().position(|x| !x.is_finite()) {
            return Err(PredictError::NonFinite {
                what: "camera twist",
                index,
                value: v6[index],
            });
        }
        match self.scheme().prediction {
            Prediction::Image => {
                let f = data.feat.view();
                if let Err(i) =
                    image_step_all(f.x(), f.y(), f.z(), &mut data.scratch, &v6, tau, MIN_DEPTH)
                {
                    let (s, z) = image_step(&f.point(i), f.z()[i], &v6, tau);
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
                    let next = integrate_pose(&data.c_m_o_m, c_v, tau, PoseIntegrator::Exact)?;
                    let k = data.free_proj();
                    self.target()
                        .project_soa(&next, &mut data.proj[k])
                        .map_err(|e| {
                            PredictError::geom("pose model moved with the image prediction", e)
                        })?;
                    data.c_m_o_m = next;
                    data.proj_valid = Some(k);
                }
                let (x, y, z, measured) = data.feat.parts_mut();
                x.copy_from_slice(&data.scratch.x);
                y.copy_from_slice(&data.scratch.y);
                z.copy_from_slice(&data.scratch.z);
                measured.fill(false);
            }
            Prediction::Pose(integrator) => {
                let next = integrate_pose(&data.c_m_o_m, c_v, tau, integrator)?;
                let k = data.free_proj();
                self.target()
                    .project_soa(&next, &mut data.proj[k])
                    .map_err(|e| PredictError::geom("pose prediction (8)", e))?;
                data.proj[k].write_features(&mut data.feat);
                data.c_m_o_m = next;
                data.proj_valid = Some(k);
            }
        }
        Ok(())
    }
}
