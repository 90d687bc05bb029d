//! Perspective projection of object points through `cMo`.

use crate::camera::ImagePoint;
use crate::error::{GeomError, Result};
use crate::pose::Pose;
use nalgebra::Point3;

/// A point is "at or behind the camera plane" when its depth is at most this
/// (metres). 1 micrometre: far below any real working distance, far above the
/// depths at which `1/Z` in the interaction matrix overflows the error budget.
pub const MIN_DEPTH: f64 = 1e-6;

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

#[cfg(test)]
mod tests {
    use super::*;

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
