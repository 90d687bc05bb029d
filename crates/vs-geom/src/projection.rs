//! Perspective projection of object points through `cMo`.

use crate::camera::ImagePoint;
use crate::error::{GeomError, Result};
use crate::kernels::projection::{MIN_DEPTH, ProjectionOut};
use crate::kernels::{self, Xyz, XyzMut};
use crate::pose::Pose;
use nalgebra::Point3;

/// `Err` when a camera-frame point is non-finite or at or behind the camera plane.
#[inline]
fn check_camera_point(c_p: &Point3<f64>, index: usize) -> Result<()> {
    if let Some(&value) = c_p.coords.iter().find(|v| !v.is_finite()) {
        return Err(GeomError::NonFinite {
            what: "projected point",
            index,
            value,
        });
    }
    if c_p.z <= MIN_DEPTH {
        return Err(GeomError::PointBehindCamera {
            index,
            z: c_p.z,
            min: MIN_DEPTH,
        });
    }
    Ok(())
}

/// Equation (1) of the paper for one point: `cP = cMo oP`, `s = (X/Z, Y/Z)`.
///
/// Returns the normalized point and its depth `Z` (m). `index` is only used to
/// name the point in the error.
///
/// ```
/// use nalgebra::Point3;
/// use vs_geom::{Pose, project_point};
/// # fn main() -> Result<(), vs_geom::GeomError> {
/// let c_m_o = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0])?;
/// let (s, z) = project_point(&c_m_o, &Point3::new(0.05, -0.05, 0.0), 0)?;
/// assert!((s.x - 0.1).abs() < 1e-15 && (s.y + 0.1).abs() < 1e-15 && (z - 0.5).abs() < 1e-15);
/// # Ok(()) }
/// ```
#[inline]
pub fn project_point(c_m_o: &Pose, o_p: &Point3<f64>, index: usize) -> Result<(ImagePoint, f64)> {
    let c_p = c_m_o.transform_point(o_p);
    check_camera_point(&c_p, index)?;
    let inv_z = 1.0 / c_p.z;
    let s = ImagePoint::new(c_p.x * inv_z, c_p.y * inv_z);
    Ok((s, c_p.z))
}

/// Equations (1)(2) for a set of points: writes `s_i` and `Z_i` into the
/// caller's buffers (no allocation). The first point at or behind the camera
/// is an error naming its index; the buffers are then partly written.
pub fn project_points(
    c_m_o: &Pose,
    o_points: &[Point3<f64>],
    s: &mut [ImagePoint],
    z: &mut [f64],
) -> Result<()> {
    let n = o_points.len();
    if s.len() != n {
        return Err(GeomError::DimensionMismatch {
            what: "features buffer",
            expected: n,
            got: s.len(),
        });
    }
    if z.len() != n {
        return Err(GeomError::DimensionMismatch {
            what: "depths buffer",
            expected: n,
            got: z.len(),
        });
    }
    // One rotation matrix per call: rotating by a quaternion costs about twice
    // as many flops per point.
    let r = c_m_o.rotation_matrix();
    let t = c_m_o.translation();
    for (i, o_p) in o_points.iter().enumerate() {
        let c_p = r * o_p.coords + t;
        if !(c_p.z > MIN_DEPTH && c_p.x.is_finite() && c_p.y.is_finite() && c_p.z.is_finite()) {
            check_camera_point(&Point3::from(c_p), i)?;
        }
        let inv_z = 1.0 / c_p.z;
        s[i] = ImagePoint::new(c_p.x * inv_z, c_p.y * inv_z);
        z[i] = c_p.z;
    }
    Ok(())
}

/// Equations (1)(2) for points stored as separate x / y / z arrays (object
/// frame): writes `s_x[i] = X_i/Z_i`, `s_y[i] = Y_i/Z_i` and `z[i] = Z_i` of
/// `cP_i = cMo oP_i`, vectorised ([`crate::kernels::projection::project`]).
/// No allocation.
///
/// Errors: slices of different lengths (`DimensionMismatch`); the first point
/// (lowest index) at or behind the camera plane (`PointBehindCamera`) or with
/// a non-finite projection (`NonFinite`), as [`project_points`]. On error the
/// output buffers are written (entirely) but meaningless.
///
/// ```
/// use vs_geom::{Pose, project_points_soa};
/// # fn main() -> Result<(), vs_geom::GeomError> {
/// let c_m_o = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0])?;
/// let (ox, oy, oz) = ([0.05, -0.05], [-0.05, 0.05], [0.0, 0.0]);
/// let (mut sx, mut sy, mut z) = ([0.0; 2], [0.0; 2], [0.0; 2]);
/// project_points_soa(&c_m_o, &ox, &oy, &oz, &mut sx, &mut sy, &mut z)?;
/// assert!((sx[0] - 0.1).abs() < 1e-15 && (sy[1] - 0.1).abs() < 1e-15 && (z[1] - 0.5).abs() < 1e-15);
/// # Ok(()) }
/// ```
pub fn project_points_soa(
    c_m_o: &Pose,
    o_x: &[f64],
    o_y: &[f64],
    o_z: &[f64],
    s_x: &mut [f64],
    s_y: &mut [f64],
    z: &mut [f64],
) -> Result<()> {
    let o = object_points(o_x, o_y, o_z)?;
    let out = ProjectionOut::Features(features_buffer(o.len(), s_x, s_y, z)?);
    kernels::projection::project(c_m_o, o, out, None).map(|_| ())
}

/// The view of the object points, named in a length error.
#[inline(always)]
fn object_points<'a>(o_x: &'a [f64], o_y: &'a [f64], o_z: &'a [f64]) -> Result<Xyz<'a>> {
    check_lengths!(
        o_x.len(),
        [
            ("object points y", o_y.len()),
            ("object points z", o_z.len())
        ],
    )?;
    Ok(Xyz::truncated([o_x, o_y, o_z]))
}

/// The view of the feature buffers for `n` points, named in a length error.
#[inline(always)]
fn features_buffer<'a>(
    n: usize,
    s_x: &'a mut [f64],
    s_y: &'a mut [f64],
    z: &'a mut [f64],
) -> Result<XyzMut<'a>> {
    check_lengths!(
        n,
        [
            ("features buffer x", s_x.len()),
            ("features buffer y", s_y.len()),
            ("depths buffer", z.len()),
        ],
    )?;
    Ok(XyzMut::truncated([s_x, s_y, z]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The vectorised projection equals `project_point` for every point,
        /// for counts that exercise the lane groups and the scalar tail (1e-15
        /// relative: the same products, fused or not, on values of order 1).
        #[test]
        fn soa_equals_project_point(x in prop::array::uniform6(-0.5..0.5f64),
                                    pts in prop::collection::vec(prop::array::uniform3(-0.3..0.3f64), 1..23)) {
            let c_m_o = Pose::from_vector6(&[x[0], x[1], 1.5, x[3], x[4], x[5]]).expect("finite");
            let ox: Vec<f64> = pts.iter().map(|p| p[0]).collect();
            let oy: Vec<f64> = pts.iter().map(|p| p[1]).collect();
            let oz: Vec<f64> = pts.iter().map(|p| p[2]).collect();
            let n = pts.len();
            let (mut sx, mut sy, mut z) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            project_points_soa(&c_m_o, &ox, &oy, &oz, &mut sx, &mut sy, &mut z).expect("in front");
            for i in 0..n {
                let (s, zi) = project_point(&c_m_o, &Point3::new(ox[i], oy[i], oz[i]), i).expect("in front");
                prop_assert!((sx[i] - s.x).abs() <= 1e-15 * (1.0 + s.x.abs()));
                prop_assert!((sy[i] - s.y).abs() <= 1e-15 * (1.0 + s.y.abs()));
                prop_assert!((z[i] - zi).abs() <= 1e-15 * zi);
            }
        }

        /// A point behind the camera anywhere (in a lane group or in the tail)
        /// is reported with its index, the first one when there are two.
        #[test]
        fn soa_reports_the_first_point_behind(n in 1usize..19, k in 0usize..19, two in any::<bool>()) {
            let k = k % n;
            let c_m_o = Pose::from_vector6(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]).expect("finite");
            let ox = vec![0.01; n];
            let oy = vec![-0.02; n];
            let mut oz = vec![0.0; n];
            oz[k] = -1.0;
            if two && k + 1 < n {
                oz[k + 1] = -3.0;
            }
            let (mut sx, mut sy, mut z) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let e = project_points_soa(&c_m_o, &ox, &oy, &oz, &mut sx, &mut sy, &mut z).unwrap_err();
            prop_assert!(matches!(e, GeomError::PointBehindCamera { index, .. } if index == k), "{}", e);
        }
    }

    #[test]
    fn soa_nan_and_sizes() {
        let c_m_o = Pose::from_vector6(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]).expect("finite");
        let (mut sx, mut sy, mut z) = ([0.0; 5], [0.0; 5], [0.0; 5]);
        let ox = [0.0, 0.0, 0.0, 0.0, 0.0];
        let mut oy = [0.0; 5];
        oy[4] = f64::NAN;
        let e = project_points_soa(&c_m_o, &ox, &oy, &ox, &mut sx, &mut sy, &mut z).unwrap_err();
        assert!(matches!(e, GeomError::NonFinite { index: 4, .. }), "{e}");
        oy[4] = 0.0;
        oy[1] = f64::INFINITY;
        let e = project_points_soa(&c_m_o, &ox, &oy, &ox, &mut sx, &mut sy, &mut z).unwrap_err();
        assert!(matches!(e, GeomError::NonFinite { index: 1, .. }), "{e}");
        let e =
            project_points_soa(&c_m_o, &ox, &oy[..4], &ox, &mut sx, &mut sy, &mut z).unwrap_err();
        assert!(
            matches!(e, GeomError::DimensionMismatch { got: 4, .. }),
            "{e}"
        );
    }

    #[test]
    fn behind_and_at_the_plane_are_errors() {
        let c_m_o = Pose::identity();
        let pts = [
            Point3::new(0.0, 0.0, 1.0),
            Point3::new(0.1, 0.0, 0.0),
            Point3::new(0.0, 0.0, -1.0),
        ];
        let mut s = [ImagePoint::default(); 3];
        let mut z = [0.0; 3];
        let e = project_points(&c_m_o, &pts, &mut s, &mut z).unwrap_err();
        assert!(
            matches!(e, GeomError::PointBehindCamera { index: 1, .. }),
            "{e}"
        );
        let e = project_point(&c_m_o, &pts[2], 2).unwrap_err();
        assert!(matches!(e, GeomError::PointBehindCamera { index: 2, .. }));
    }

    #[test]
    fn nan_is_an_error_not_a_nan() {
        let c_m_o = Pose::identity();
        for p in [
            Point3::new(f64::NAN, 0.0, 1.0),
            Point3::new(0.0, 0.0, f64::NAN),
            Point3::new(f64::INFINITY, 0.0, 1.0),
        ] {
            let e = project_point(&c_m_o, &p, 7).unwrap_err();
            assert!(matches!(e, GeomError::NonFinite { index: 7, .. }), "{e}");
        }
    }

    #[test]
    fn buffer_sizes_checked() {
        let pts = [Point3::new(0.0, 0.0, 1.0)];
        let mut s = [ImagePoint::default(); 2];
        let mut z = [0.0; 1];
        assert!(project_points(&Pose::identity(), &pts, &mut s, &mut z).is_err());
    }
}
