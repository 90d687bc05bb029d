//! Interaction matrices: of a point feature (3), of its depth (7), stacked, and the
//! kinematics of the pose 6-vector (the consistent form of (8)).
//!
//! All matrices act on the camera twist `c_v = (v, w)` expressed in the camera
//! frame, for a static target.

use crate::camera::ImagePoint;
use crate::error::{GeomError, Result};
use crate::pose::Pose;
use crate::series::l_omega_coeff;
use crate::twist::Twist;
use nalgebra::{DMatrix, Matrix2x6, Matrix3, Matrix6, RowVector6, Vector3, Vector6};

/// Equation (3) of the paper: the interaction matrix of a normalized point,
/// `s_dot = L_s c_v`,
///
/// `L_s = [-1/Z, 0, x/Z, x y, -(1 + x^2), y ; 0, -1/Z, y/Z, 1 + y^2, -x y, -x]`.
///
/// ```
/// use vs_geom::{ImagePoint, point_interaction};
/// let l = point_interaction(&ImagePoint::new(0.0, 0.0), 0.5);
/// assert!((l[(0, 0)] + 2.0).abs() < 1e-15 && (l[(1, 3)] - 1.0).abs() < 1e-15);
/// ```
#[inline]
pub fn point_interaction(s: &ImagePoint, z: f64) -> Matrix2x6<f64> {
    let (x, y) = (s.x, s.y);
    let iz = 1.0 / z;
    Matrix2x6::new(
        -iz,
        0.0,
        x * iz,
        x * y,
        -(1.0 + x * x),
        y,
        0.0,
        -iz,
        y * iz,
        1.0 + y * y,
        -x * y,
        -x,
    )
}

/// Equation (7) of the paper: the interaction matrix of a point's depth,
/// `Z_dot = L_Z c_v`, `L_Z = [0, 0, -1, -y Z, x Z, 0]`.
#[inline]
pub fn depth_interaction(s: &ImagePoint, z: f64) -> RowVector6<f64> {
    RowVector6::new(0.0, 0.0, -1.0, -s.y * z, s.x * z, 0.0)
}

fn check_lengths(s: &[ImagePoint], z: &[f64], rows: usize, out: &DMatrix<f64>) -> Result<()> {
    let n = s.len();
    if n == 0 {
        return Err(GeomError::EmptyFeatureSet);
    }
    if z.len() != n {
        return Err(GeomError::DimensionMismatch {
            what: "depths",
            expected: n,
            got: z.len(),
        });
    }
    if out.nrows() != rows {
        return Err(GeomError::DimensionMismatch {
            what: "interaction matrix rows",
            expected: rows,
            got: out.nrows(),
        });
    }
    if out.ncols() != 6 {
        return Err(GeomError::DimensionMismatch {
            what: "interaction matrix columns",
            expected: 6,
            got: out.ncols(),
        });
    }
    Ok(())
}

/// Equation (3) stacked for N points into a caller-provided `2N x 6` matrix,
/// rows point by point `(x0, y0, x1, y1, ...)` as ViSP orders them. No allocation.
pub fn stack_point_interaction(s: &[ImagePoint], z: &[f64], out: &mut DMatrix<f64>) -> Result<()> {
    check_lengths(s, z, 2 * s.len(), out)?;
    for (i, (si, &zi)) in s.iter().zip(z).enumerate() {
        out.fixed_view_mut::<2, 6>(2 * i, 0)
            .copy_from(&point_interaction(si, zi));
    }
    Ok(())
}

/// Equation (6): the depth interaction rows (7) stacked into a caller-provided
/// `N x 6` matrix. No allocation.
pub fn stack_depth_interaction(s: &[ImagePoint], z: &[f64], out: &mut DMatrix<f64>) -> Result<()> {
    check_lengths(s, z, s.len(), out)?;
    for (i, (si, &zi)) in s.iter().zip(z).enumerate() {
        out.fixed_view_mut::<1, 6>(i, 0)
            .copy_from(&depth_interaction(si, zi));
    }
    Ok(())
}

/// `L_omega(u, theta) = I - (theta/2) [u]x + (1 - sinc(theta)/sinc^2(theta/2)) [u]x^2`
/// of the paper's eq (8), from the theta-u vector `theta u`.
///
/// Written as `I - [theta u]x / 2 + c(theta) [theta u]x^2` with
/// [`crate::series::l_omega_coeff`], exact at theta = 0. It is the inverse of the
/// left Jacobian of SO(3): for `cRo` moved by the camera rotation,
/// `d/dt theta u(cRo) = -L_omega(theta u(cRo)) w`.
pub fn l_omega(theta_u: &Vector3<f64>) -> Matrix3<f64> {
    let k = theta_u.cross_matrix();
    Matrix3::identity() - k * 0.5 + k * k * l_omega_coeff(theta_u.norm())
}

/// The paper's `L_x` of eq (8) with its frames made consistent: the rate of the
/// 6-vector of `oMc`, `x = (o t_c, theta u(oRc))`, under the camera twist `c_v`,
///
/// `x_dot = [oRc, 0; 0, L_omega(theta u(cRo))] c_v`.
///
/// `oRc` is what the paper prints; `L_omega` must be evaluated at the angle-axis
/// of `cRo` (not `oRc`) for the rate to be right (see `docs/conventions.md`).
pub fn l_x_o_m_c(c_m_o: &Pose) -> Matrix6<f64> {
    let o_r_c = c_m_o.rotation_matrix().transpose();
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&o_r_c);
    m.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&l_omega(&c_m_o.theta_u()));
    m
}

/// The rate of the 6-vector of `cMo`, `x = (c t_o, theta u(cRo))`, under the
/// camera twist `c_v` (target static):
///
/// `x_dot = [-I, [c t_o]x; 0, -L_omega(theta u(cRo))] c_v`.
pub fn l_x_c_m_o(c_m_o: &Pose) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(-Matrix3::identity()));
    m.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&c_m_o.translation().cross_matrix());
    m.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(-l_omega(&c_m_o.theta_u())));
    m
}

/// Exact rate of the 6-vector of `oMc` under `c_v`: `d/dt (o t_c) = oRc v`,
/// `d/dt theta u(oRc) = L_omega(theta u(cRo)) w` (equals `l_x_o_m_c(c_m_o) * c_v`
/// without the 6 x 6 product).
pub fn o_m_c_rate(c_m_o: &Pose, c_v: &Twist) -> Vector6<f64> {
    let dt = c_m_o.rotation().inverse() * c_v.v;
    let dr = l_omega(&c_m_o.theta_u()) * c_v.w;
    Vector6::new(dt.x, dt.y, dt.z, dr.x, dr.y, dr.z)
}

/// Exact rate of the 6-vector of `cMo` under `c_v`: `d/dt (c t_o) = -v + [c t_o]x w`,
/// `d/dt theta u(cRo) = -L_omega(theta u(cRo)) w`.
pub fn c_m_o_rate(c_m_o: &Pose, c_v: &Twist) -> Vector6<f64> {
    let dt = -c_v.v + c_m_o.translation().cross(&c_v.w);
    let dr = -(l_omega(&c_m_o.theta_u()) * c_v.w);
    Vector6::new(dt.x, dt.y, dt.z, dr.x, dr.y, dr.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::projection::project_point;
    use nalgebra::Point3;
    use proptest::prelude::*;

    fn pose(x: [f64; 6]) -> Pose {
        Pose::from_vector6(&x).expect("finite")
    }

    /// Central finite difference of f(exp(-h c_v) cMo) at h = 0 (exact motion of
    /// the target seen by a camera moving with c_v).
    fn fd<F: Fn(&Pose) -> Vector6<f64>>(c_m_o: &Pose, c_v: &Twist, f: F) -> Vector6<f64> {
        let h = 1e-6;
        let plus = c_v.exp(h).inverse() * *c_m_o;
        let minus = c_v.exp(-h).inverse() * *c_m_o;
        (f(&plus) - f(&minus)) / (2.0 * h)
    }

    fn project(c_m_o: &Pose, o_p: &Point3<f64>) -> Vector6<f64> {
        let (s, z) = project_point(c_m_o, o_p, 0).expect("in front");
        Vector6::new(s.x, s.y, z, 0.0, 0.0, 0.0)
    }

    proptest! {
        /// (3) and (7) against central differences of the projection under small
        /// exact camera motions. h = 1e-6: truncation ~h^2 |f'''| ~ 1e-11, rounding
        /// ~eps/h ~ 1e-10; 1e-7 leaves a wide margin for the 1/Z^2 growth at Z = 0.3.
        #[test]
        fn point_and_depth_interaction_match_fd(
            t in prop::array::uniform2(-0.2..0.2f64), z0 in 0.3..3.0f64,
            r in prop::array::uniform3(-0.6..0.6f64),
            p in prop::array::uniform3(-0.1..0.1f64),
            v in prop::array::uniform3(-1.0..1.0f64), w in prop::array::uniform3(-1.0..1.0f64)) {
            let c_m_o = pose([t[0], t[1], z0, r[0], r[1], r[2]]);
            let o_p = Point3::new(p[0], p[1], p[2]);
            let c_v = Twist::new(v, w);
            let (s, z) = project_point(&c_m_o, &o_p, 0).expect("in front");
            let d = fd(&c_m_o, &c_v, |m| project(m, &o_p));
            let ls = point_interaction(&s, z) * c_v.to_vector6();
            let lz = depth_interaction(&s, z) * c_v.to_vector6();
            prop_assert!((ls[0] - d[0]).abs() < 1e-7 && (ls[1] - d[1]).abs() < 1e-7);
            prop_assert!((lz[0] - d[2]).abs() < 1e-7);
        }

        /// The pose 6-vector kinematics (both states, matrix and direct forms)
        /// against central differences of the exact motion; angles kept below 2.8
        /// rad so that the difference does not straddle the pi wrap.
        #[test]
        fn pose_vector_kinematics_match_fd(
            t in prop::array::uniform3(-1.0..1.0f64), r in prop::array::uniform3(-1.6..1.6f64),
            v in prop::array::uniform3(-1.0..1.0f64), w in prop::array::uniform3(-1.0..1.0f64)) {
            let c_m_o = pose([t[0], t[1], t[2], r[0], r[1], r[2]]);
            prop_assume!(c_m_o.theta_u().norm() < 2.8);
            let c_v = Twist::new(v, w);
            let d_cmo = fd(&c_m_o, &c_v, |m| m.to_vector6());
            let d_omc = fd(&c_m_o, &c_v, |m| m.inverse().to_vector6());
            prop_assert!((c_m_o_rate(&c_m_o, &c_v) - d_cmo).norm() < 1e-7);
            prop_assert!((l_x_c_m_o(&c_m_o) * c_v.to_vector6() - d_cmo).norm() < 1e-7);
            prop_assert!((o_m_c_rate(&c_m_o, &c_v) - d_omc).norm() < 1e-7);
            prop_assert!((l_x_o_m_c(&c_m_o) * c_v.to_vector6() - d_omc).norm() < 1e-7);
        }
    }

    /// The paper's eq (8) read literally (L_omega at theta u(oRc)) is wrong: the
    /// rotation rate differs from the truth. This pins the frame choice.
    #[test]
    fn l_omega_at_o_r_c_is_wrong() {
        let c_m_o = pose([-0.072, -0.035, 1.21, -0.35, 0.34, 0.050]);
        let c_v = Twist::new([0.0; 3], [0.3, -0.2, 0.5]);
        let d = fd(&c_m_o, &c_v, |m| m.inverse().to_vector6());
        let literal = l_omega(&c_m_o.inverse().theta_u()) * c_v.w;
        let wrong = (literal - Vector3::new(d[3], d[4], d[5])).norm();
        assert!(wrong > 1e-2, "literal form error {wrong}");
    }

    /// L_omega is the identity at theta = 0 and has det 1/sinc^2(theta/2).
    #[test]
    fn l_omega_determinant() {
        assert!((l_omega(&Vector3::zeros()) - Matrix3::identity()).norm() < 1e-16);
        for &th in &[1e-9_f64, 0.3, 1.5, 3.0] {
            let tu = Vector3::new(0.48, 0.6, 0.64) * th;
            let h = (th / 2.0).sin() / (th / 2.0);
            assert!((l_omega(&tu).determinant() - 1.0 / (h * h)).abs() < 1e-12);
        }
    }

    #[test]
    fn stacked_matrices() {
        let s = [ImagePoint::new(0.1, 0.2), ImagePoint::new(-0.1, 0.05)];
        let z = [0.5, 0.7];
        let mut l = DMatrix::zeros(4, 6);
        stack_point_interaction(&s, &z, &mut l).expect("sizes");
        assert!((l.fixed_view::<2, 6>(2, 0) - point_interaction(&s[1], z[1])).norm() < 1e-16);
        let mut lz = DMatrix::zeros(2, 6);
        stack_depth_interaction(&s, &z, &mut lz).expect("sizes");
        assert!((lz.row(1) - depth_interaction(&s[1], z[1])).norm() < 1e-16);
        let mut bad = DMatrix::zeros(3, 6);
        assert!(stack_point_interaction(&s, &z, &mut bad).is_err());
        assert!(matches!(
            stack_point_interaction(&[], &[], &mut bad),
            Err(GeomError::EmptyFeatureSet)
        ));
    }
}
