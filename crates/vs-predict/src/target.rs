//! The target model: the object points `oP_i`, and their projection through a
//! pose model, `s = f_s(x)`, `Z = f_Z(x)` (eqs (1)(2)).

use crate::error::{PredictError, Result};
use crate::workspace::Projection;
use nalgebra::Point3;
use vs_geom::kernels::projection::{ProjectionOut, project};
use vs_geom::kernels::{Xy, Xyz, XyzMut};
use vs_geom::{FeatureEstimate, GeomError, ImagePoint, MIN_DEPTH, Pose};

/// The N points of the target in the object frame, stored both as points and as
/// separate x / y / z arrays (the layout the projection loop reads).
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    points: Vec<Point3<f64>>,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
}

impl Target {
    /// A target from its points (object frame, metres): at least one point, all
    /// coordinates finite.
    pub fn new(o_points: Vec<Point3<f64>>) -> Result<Self> {
        if o_points.is_empty() {
            return Err(PredictError::EmptyTarget);
        }
        for (index, p) in o_points.iter().enumerate() {
            if let Some(&value) = p.coords.iter().find(|v| !v.is_finite()) {
                return Err(PredictError::NonFinite {
                    what: "object point",
                    index,
                    value,
                });
            }
        }
        let x = o_points.iter().map(|p| p.x).collect();
        let y = o_points.iter().map(|p| p.y).collect();
        let z = o_points.iter().map(|p| p.z).collect();
        Ok(Self {
            points: o_points,
            x,
            y,
            z,
        })
    }

    /// Number of points N.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Never true: a target has at least one point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The points `oP_i`, object frame.
    pub fn points(&self) -> &[Point3<f64>] {
        &self.points
    }

    /// Eqs (1)(2): writes `s_i = f_s(x)`, `Z_i = f_Z(x)` of every point seen
    /// through `c_m_o` into `out`, with `measured` cleared.
    ///
    /// A point at or behind the camera plane (`Z <= MIN_DEPTH`) or a non-finite
    /// projection is an error naming the first such point; `out` is then partly
    /// written. No allocation. `out` must hold N entries (checked by the caller).
    pub fn project(
        &self,
        c_m_o: &Pose,
        out: &mut [FeatureEstimate],
    ) -> core::result::Result<(), GeomError> {
        let r = c_m_o.rotation_matrix();
        let t = c_m_o.translation();
        let (r00, r01, r02) = (r[(0, 0)], r[(0, 1)], r[(0, 2)]);
        let (r10, r11, r12) = (r[(1, 0)], r[(1, 1)], r[(1, 2)]);
        let (r20, r21, r22) = (r[(2, 0)], r[(2, 1)], r[(2, 2)]);
        let n = self.points.len().min(out.len());
        let (xs, ys, zs) = (&self.x[..n], &self.y[..n], &self.z[..n]);
        for i in 0..n {
            let (ox, oy, oz) = (xs[i], ys[i], zs[i]);
            let cz = r20 * ox + r21 * oy + r22 * oz + t.z;
            if !(cz > MIN_DEPTH) {
                return Err(behind_or_nan(i, cz));
            }
            let cx = r00 * ox + r01 * oy + r02 * oz + t.x;
            let cy = r10 * ox + r11 * oy + r12 * oz + t.y;
            let inv_z = 1.0 / cz;
            let s = ImagePoint::new(cx * inv_z, cy * inv_z);
            if !s.is_finite() {
                return Err(GeomError::NonFinite {
                    what: "projected point",
                    index: i,
                    value: if s.x.is_finite() { s.y } else { s.x },
                });
            }
            out[i] = FeatureEstimate {
                s,
                z: cz,
                measured: false,
            };
        }
        Ok(())
    }

    /// The object points as separate x / y / z arrays (one length by
    /// construction).
    #[inline(always)]
    fn soa(&self) -> Xyz<'_> {
        Xyz::truncated([&self.x, &self.y, &self.z])
    }

    /// Eqs (1)(2) into separate arrays (the vectorised path of
    /// [`vs_geom::kernels::projection::project`], with the inverse depths), with the errors of [`Self::project`].
    pub(crate) fn project_soa(
        &self,
        c_m_o: &Pose,
        out: &mut Projection,
    ) -> core::result::Result<(), GeomError> {
        let features = XyzMut::new([&mut out.x, &mut out.y, &mut out.z])?;
        let out = ProjectionOut::FeaturesInvDepth(features, &mut out.iz);
        project(c_m_o, self.soa(), out, None).map(|_| ())
    }

    /// The depths of [`Self::project_soa`] into `out.z` only, with the squared
    /// norm of the residual to the measurements `(mx, my)` (one pass; the
    /// features are not stored).
    pub(crate) fn project_depths_measured(
        &self,
        c_m_o: &Pose,
        out: &mut Projection,
        mx: &[f64],
        my: &[f64],
    ) -> core::result::Result<f64, GeomError> {
        let measurements = Xy::new([mx, my])?;
        project(
            c_m_o,
            self.soa(),
            ProjectionOut::Depths(&mut out.z),
            Some(measurements),
        )
    }

    /// Eq (2) for the depths only: writes `Z_i = f_Z(x)` into `out[i].z`, with
    /// the checks of [`Self::project`].
    pub fn project_depths(
        &self,
        c_m_o: &Pose,
        out: &mut [FeatureEstimate],
    ) -> core::result::Result<(), GeomError> {
        let r = c_m_o.rotation_matrix();
        let tz = c_m_o.translation().z;
        let (r20, r21, r22) = (r[(2, 0)], r[(2, 1)], r[(2, 2)]);
        let n = self.points.len().min(out.len());
        let (xs, ys, zs) = (&self.x[..n], &self.y[..n], &self.z[..n]);
        for i in 0..n {
            let cz = r20 * xs[i] + r21 * ys[i] + r22 * zs[i] + tz;
            if !(cz > MIN_DEPTH) {
                return Err(behind_or_nan(i, cz));
            }
            out[i].z = cz;
        }
        Ok(())
    }

    /// Checks that every point is in front of the camera at `c_m_o`, without
    /// writing anything.
    pub fn check_in_front(&self, c_m_o: &Pose) -> core::result::Result<(), GeomError> {
        let r = c_m_o.rotation_matrix();
        let tz = c_m_o.translation().z;
        let (r20, r21, r22) = (r[(2, 0)], r[(2, 1)], r[(2, 2)]);
        for i in 0..self.points.len() {
            let cz = r20 * self.x[i] + r21 * self.y[i] + r22 * self.z[i] + tz;
            if !(cz > MIN_DEPTH) {
                return Err(behind_or_nan(i, cz));
            }
        }
        Ok(())
    }
}

fn behind_or_nan(index: usize, z: f64) -> GeomError {
    if z.is_nan() {
        GeomError::NonFinite {
            what: "projected point depth",
            index,
            value: z,
        }
    } else {
        GeomError::PointBehindCamera {
            index,
            z,
            min: MIN_DEPTH,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The structure-of-arrays projection equals vs-geom's `project_point`
        /// (1e-14: the same products summed in another order, values of order 1).
        #[test]
        fn matches_vs_geom(x in prop::array::uniform6(-0.5..0.5f64),
                           pts in prop::collection::vec(prop::array::uniform3(-0.2..0.2f64), 1..10)) {
            let c_m_o = Pose::from_vector6(&[x[0], x[1], 1.5, x[3], x[4], x[5]]).expect("finite");
            let points: Vec<Point3<f64>> = pts.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
            let target = Target::new(points.clone()).expect("valid");
            let mut out = vec![FeatureEstimate::default(); points.len()];
            target.project(&c_m_o, &mut out).expect("in front");
            for (i, p) in points.iter().enumerate() {
                let (s, z) = vs_geom::project_point(&c_m_o, p, i).expect("in front");
                prop_assert!((out[i].s.x - s.x).abs() < 1e-14 && (out[i].s.y - s.y).abs() < 1e-14);
                prop_assert!((out[i].z - z).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn behind_is_an_error_with_index() {
        let target = Target::new(vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.0, 0.0, -2.0),
        ])
        .expect("valid");
        let c_m_o = Pose::from_vector6(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]).expect("finite");
        let mut out = vec![FeatureEstimate::default(); 2];
        let e = target.project(&c_m_o, &mut out).unwrap_err();
        assert!(
            matches!(e, GeomError::PointBehindCamera { index: 1, .. }),
            "{e}"
        );
        assert!(target.project_depths(&c_m_o, &mut out).is_err());
        assert!(target.check_in_front(&c_m_o).is_err());
        assert!(matches!(
            Target::new(vec![]),
            Err(PredictError::EmptyTarget)
        ));
        assert!(matches!(
            Target::new(vec![Point3::new(0.0, f64::NAN, 0.0)]),
            Err(PredictError::NonFinite { index: 0, .. })
        ));
    }
}
