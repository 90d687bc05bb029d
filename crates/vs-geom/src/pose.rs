//! Rigid transformations `aMb` (SE(3)) and their 6-vector `(t, theta u)`.

use crate::error::{GeomError, Result, check_finite};
use crate::theta_u::{quaternion_from_theta_u, theta_u_from_quaternion};
use nalgebra::{
    Isometry3, Matrix3, Matrix4, Point3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6,
};

/// A rigid transformation `aMb`: it maps coordinates in frame b to frame a,
/// `aP = aMb * bP`.
///
/// It wraps nalgebra's [`Isometry3<f64>`] (a translation and a unit quaternion),
/// reachable as the public field `iso`. Name values after their frames:
/// `c_m_o` for cMo, the target object in the camera frame.
///
/// # Example
///
/// ```
/// use nalgebra::Point3;
/// use vs_geom::Pose;
/// # fn main() -> Result<(), vs_geom::GeomError> {
/// // x(t0) of the paper: the target 1.21 m in front of the camera.
/// let c_m_o = Pose::from_vector6(&[-0.072, -0.035, 1.21, -0.35, 0.34, 0.050])?;
/// let o_m_c = c_m_o.inverse();
/// let o_p = Point3::new(0.05, -0.05, 0.0);
/// let back = o_m_c.transform_point(&c_m_o.transform_point(&o_p));
/// assert!((back - o_p).norm() < 1e-15);
/// // round trip through the 6-vector
/// let v = c_m_o.to_vector6();
/// assert!((v[2] - 1.21).abs() < 1e-15 && (v[3] + 0.35).abs() < 1e-15);
/// # Ok(()) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// The underlying isometry.
    pub iso: Isometry3<f64>,
}

impl Default for Pose {
    fn default() -> Self {
        Self::identity()
    }
}

impl Pose {
    /// The identity transformation.
    pub fn identity() -> Self {
        Self {
            iso: Isometry3::identity(),
        }
    }

    /// Wraps an isometry.
    pub fn from_isometry(iso: Isometry3<f64>) -> Self {
        Self { iso }
    }

    /// Builds `aMb` from the translation `a t_b` and the rotation `aRb`.
    pub fn from_parts(t: Vector3<f64>, r: UnitQuaternion<f64>) -> Self {
        Self {
            iso: Isometry3::from_parts(Translation3::from(t), r),
        }
    }

    /// Builds `aMb` from the translation `a t_b` and the theta-u vector of `aRb`.
    ///
    /// Non-finite components are an error naming their index (0..3 for `t`, 3..6
    /// for theta-u); so is a theta-u whose norm overflows (components above
    /// about 1e154: `theta^2` is `inf` and the quaternion NaN), a
    /// [`GeomError::Degenerate`].
    pub fn from_translation_theta_u(t: Vector3<f64>, theta_u: Vector3<f64>) -> Result<Self> {
        check_finite(
            "pose vector",
            &[t.x, t.y, t.z, theta_u.x, theta_u.y, theta_u.z],
        )?;
        let q = quaternion_from_theta_u(&theta_u);
        if !q.coords.iter().all(|c| c.is_finite()) {
            return Err(GeomError::Degenerate {
                what: "pose vector: the norm of theta u overflows (components above about 1e154)",
            });
        }
        Ok(Self::from_parts(t, q))
    }

    /// Builds a pose from the 6-vector `(tx, ty, tz, theta ux, theta uy, theta uz)`.
    pub fn from_vector6(x: &[f64; 6]) -> Result<Self> {
        Self::from_translation_theta_u(
            Vector3::new(x[0], x[1], x[2]),
            Vector3::new(x[3], x[4], x[5]),
        )
    }

    /// Builds a pose from the 6-vector `(t, theta u)` as an nalgebra vector.
    pub fn from_vector(x: &Vector6<f64>) -> Result<Self> {
        Self::from_vector6(&[x[0], x[1], x[2], x[3], x[4], x[5]])
    }

    /// The tolerance of [`Pose::from_homogeneous`]: the largest entry of
    /// `|R^T R - I|`, of `|det R - 1|` and of the bottom row's distance to
    /// `[0, 0, 0, 1]` that is still a rigid transformation.
    ///
    /// A rotation computed in f64 (products of rotations, a quaternion or
    /// theta-u turned into a matrix) is orthonormal to a few 1e-16; one stored
    /// in f32 (eps 6e-8) or printed with 8 significant digits (numpy's default,
    /// each entry within 5e-9) to a few 1e-8: 1e-6 accepts all of them with a
    /// margin of 30. Above it the block is a scale, a shear or an edited
    /// matrix rather than a rounded rotation: for `R = Q (I + S)` with `Q` a
    /// rotation and `S` symmetric, `R^T R - I = 2 S + S^2`, so an accepted
    /// block is within about 5e-7 of its rotation, and the rotation kept moves
    /// a point 1 m away by under a micrometre. A rotation written with only 6
    /// decimals (each entry within 5e-7) can exceed it (up to about 1.7e-6):
    /// give 7 or more significant digits.
    pub const HOMOGENEOUS_TOLERANCE: f64 = 1e-6;

    /// Builds a pose from a homogeneous 4 x 4 matrix `[R t; 0 0 0 1]`.
    ///
    /// The matrix is checked, not repaired: every entry finite
    /// ([`GeomError::NonFinite`], the index column-major as in
    /// `Matrix4::as_slice`), the bottom row `[0, 0, 0, 1]`, `R` orthonormal
    /// (`max |R^T R - I|` and `|det R - 1|` at most
    /// [`Pose::HOMOGENEOUS_TOLERANCE`]) and not a reflection; the others are a
    /// [`GeomError::Degenerate`] naming what is wrong. A transposed matrix
    /// (the translation in the bottom row), a scaled or sheared block and a
    /// mirror are refused. Within the tolerance, the rotation kept is the
    /// normalised quaternion of `R` (Shepperd's method: exact for a rotation,
    /// half turns included).
    pub fn from_homogeneous(m: &Matrix4<f64>) -> Result<Self> {
        check_finite("homogeneous matrix", m.as_slice())?;
        let tol = Self::HOMOGENEOUS_TOLERANCE;
        let bottom = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)] - 1.0];
        if bottom.iter().any(|v| v.abs() > tol) {
            return Err(GeomError::Degenerate {
                what: "homogeneous matrix: the bottom row is not [0, 0, 0, 1] \
                       (a transposed matrix has its translation there)",
            });
        }
        let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
        let det = r.determinant();
        if det < 0.0 {
            return Err(GeomError::Degenerate {
                what: "homogeneous matrix: the 3 x 3 block is a reflection (det R < 0), not a rotation",
            });
        }
        let gram = r.transpose() * r - Matrix3::identity();
        if gram.amax() > tol || (det - 1.0).abs() > tol {
            return Err(GeomError::Degenerate {
                what: "homogeneous matrix: the 3 x 3 block is not a rotation \
                       (max |R^T R - I| or |det R - 1| above 1e-6: a scale, a shear or a perturbed rotation)",
            });
        }
        // Shepperd's method picks the best-conditioned of the four quaternion
        // formulas, so it is exact at half turns too; the block's residual
        // non-orthonormality (<= tol) shows as a quaternion norm 1 +- tol,
        // removed by the normalisation.
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        Ok(Self::from_parts(
            Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
            UnitQuaternion::new_normalize(q.into_inner()),
        ))
    }

    /// The 6-vector `(a t_b, theta u(aRb))`, theta in `[0, pi]`.
    pub fn to_vector6(&self) -> Vector6<f64> {
        let t = self.iso.translation.vector;
        let tu = self.theta_u();
        Vector6::new(t.x, t.y, t.z, tu.x, tu.y, tu.z)
    }

    /// The translation `a t_b`.
    pub fn translation(&self) -> Vector3<f64> {
        self.iso.translation.vector
    }

    /// The rotation `aRb` as a unit quaternion.
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        self.iso.rotation
    }

    /// The rotation `aRb` as a 3 x 3 matrix.
    pub fn rotation_matrix(&self) -> Matrix3<f64> {
        self.iso.rotation.to_rotation_matrix().into_inner()
    }

    /// The theta-u vector of `aRb`.
    pub fn theta_u(&self) -> Vector3<f64> {
        theta_u_from_quaternion(&self.iso.rotation)
    }

    /// The homogeneous 4 x 4 matrix.
    pub fn to_homogeneous(&self) -> Matrix4<f64> {
        self.iso.to_homogeneous()
    }

    /// The inverse `bMa`.
    #[must_use = "inverse() returns the inverse and leaves self unchanged"]
    pub fn inverse(&self) -> Self {
        Self {
            iso: self.iso.inverse(),
        }
    }

    /// `aP = aMb * bP`.
    pub fn transform_point(&self, b_p: &Point3<f64>) -> Point3<f64> {
        self.iso.transform_point(b_p)
    }

    /// `aMb^-1 * cP` without forming the inverse (`bP` from `aP`).
    pub fn inverse_transform_point(&self, a_p: &Point3<f64>) -> Point3<f64> {
        self.iso.inverse_transform_point(a_p)
    }

    /// Rotates a free vector: `a u = aRb * b u`.
    pub fn transform_vector(&self, b_u: &Vector3<f64>) -> Vector3<f64> {
        self.iso.rotation * b_u
    }

    /// `aMb^-1 * aMc = bMc`, without forming the inverse.
    pub fn inv_mul(&self, a_m_c: &Pose) -> Pose {
        Self {
            iso: self.iso.inv_mul(&a_m_c.iso),
        }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        let t = self.iso.translation.vector;
        let q = self.iso.rotation.quaternion().coords;
        t.iter().chain(q.iter()).all(|v| v.is_finite())
    }

    /// The distance to another pose: translation norm (m) and rotation angle (rad)
    /// of `self^-1 * other`.
    pub fn distance(&self, other: &Pose) -> (f64, f64) {
        let d = self.inv_mul(other);
        (d.translation().norm(), d.theta_u().norm())
    }
}

impl core::ops::Mul<Pose> for Pose {
    type Output = Pose;
    /// Composition `aMc = aMb * bMc`.
    fn mul(self, rhs: Pose) -> Pose {
        Pose {
            iso: self.iso * rhs.iso,
        }
    }
}

impl core::ops::Mul<&Pose> for &Pose {
    type Output = Pose;
    /// Composition `aMc = aMb * bMc`.
    fn mul(self, rhs: &Pose) -> Pose {
        Pose {
            iso: self.iso * rhs.iso,
        }
    }
}

impl From<Isometry3<f64>> for Pose {
    fn from(iso: Isometry3<f64>) -> Self {
        Self { iso }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn vector_round_trip() {
        let x = [0.307, -0.522, 0.753, -1.155, -0.776, -0.977];
        let p = Pose::from_vector6(&x).expect("finite");
        let v = p.to_vector6();
        for i in 0..6 {
            // one quaternion round trip: a few eps on values of order 1
            assert!((v[i] - x[i]).abs() < 1e-15, "{i}: {} vs {}", v[i], x[i]);
        }
    }

    #[test]
    fn nan_is_an_error() {
        let e = Pose::from_vector6(&[0.0, 0.0, 1.0, f64::NAN, 0.0, 0.0]).unwrap_err();
        assert!(matches!(e, GeomError::NonFinite { index: 3, .. }));
        let e = Pose::from_vector6(&[0.0, f64::INFINITY, 1.0, 0.0, 0.0, 0.0]).unwrap_err();
        assert!(matches!(e, GeomError::NonFinite { index: 1, .. }));
    }

    #[test]
    fn huge_theta_u_is_an_error() {
        let e = Pose::from_vector6(&[0.0, 0.0, 1.0, 1e154, 1e154, 1e154]).unwrap_err();
        assert!(matches!(e, GeomError::Degenerate { .. }), "{e:?}");
        // large but representable: a rotation (the angle taken modulo 2 pi)
        let p = Pose::from_vector6(&[0.0, 0.0, 1.0, 1e150, 0.0, 0.0]).expect("finite norm");
        assert!(p.is_finite());
    }

    #[test]
    fn homogeneous_round_trip() {
        let p = Pose::from_vector6(&[0.1, 0.2, 0.3, 0.4, -0.5, 0.6]).expect("finite");
        let q = Pose::from_homogeneous(&p.to_homogeneous()).expect("a rotation");
        let (dt, dr) = p.distance(&q);
        assert!(dt < 1e-15 && dr < 1e-14);
    }

    /// A half turn has `trace R = -1` and `w = 0`: the quaternion comes from
    /// one of the diagonal formulas, not the trace one.
    #[test]
    fn half_turns_round_trip() {
        for axis in [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.6, 0.0, 0.8],
        ] {
            let tu = Vector3::from(axis) * core::f64::consts::PI;
            let p =
                Pose::from_translation_theta_u(Vector3::new(0.1, -0.2, 1.0), tu).expect("finite");
            let q = Pose::from_homogeneous(&p.to_homogeneous()).expect("a rotation");
            let (dt, dr) = p.distance(&q);
            assert!(dt < 1e-15 && dr < 1e-14, "{axis:?}: {dt} {dr}");
        }
    }

    fn degenerate(m: &Matrix4<f64>) -> &'static str {
        match Pose::from_homogeneous(m) {
            Err(GeomError::Degenerate { what }) => what,
            other => panic!("expected Degenerate, got {other:?}"),
        }
    }

    #[test]
    fn homogeneous_bottom_row_is_checked() {
        let mut m = Matrix4::identity();
        m[(3, 0)] = 5.0;
        assert!(degenerate(&m).contains("bottom row"));
        assert!(degenerate(&Matrix4::repeat(1.0)).contains("bottom row"));
        let mut m = Matrix4::identity();
        m[(3, 3)] = 2.0;
        assert!(degenerate(&m).contains("bottom row"));
        // a transposed pose: the translation in the bottom row
        let p = Pose::from_vector6(&[0.1, 0.2, 0.3, 0.4, -0.5, 0.6]).expect("finite");
        assert!(degenerate(&p.to_homogeneous().transpose()).contains("bottom row"));
        // noise of an inverse computed by elimination is accepted
        let mut m = p.to_homogeneous();
        m[(3, 1)] = 1e-17;
        m[(3, 3)] = 1.0 - 2e-16;
        assert!(Pose::from_homogeneous(&m).is_ok());
    }

    #[test]
    fn homogeneous_rotation_block_is_checked() {
        let p = Pose::from_vector6(&[0.1, 0.2, 0.3, 0.4, -0.5, 0.6]).expect("finite");
        let m = p.to_homogeneous();
        // a scale of the block
        let mut scaled = m;
        scaled.fixed_view_mut::<3, 3>(0, 0).scale_mut(1.001);
        assert!(degenerate(&scaled).contains("not a rotation"));
        // a shear
        let mut sheared = m;
        sheared[(0, 1)] += 1e-3;
        assert!(degenerate(&sheared).contains("not a rotation"));
        // a mirror: one axis flipped
        let mut mirrored = m;
        mirrored.fixed_view_mut::<3, 1>(0, 2).neg_mut();
        assert!(degenerate(&mirrored).contains("reflection"));
        // the zero block
        let mut zero = m;
        zero.fixed_view_mut::<3, 3>(0, 0).fill(0.0);
        assert!(degenerate(&zero).contains("not a rotation"));
        // rounded to 8 significant digits (numpy's default print): accepted,
        // and the rotation kept is within 1e-7 rad of the exact one
        let mut rounded = m;
        for v in rounded.iter_mut() {
            *v = format!("{v:.7e}").parse().expect("a number");
        }
        let q = Pose::from_homogeneous(&rounded).expect("a rounded rotation");
        let (_, dr) = p.distance(&q);
        assert!(dr < 1e-7, "{dr}");
    }

    #[test]
    fn homogeneous_non_finite_names_the_entry() {
        let mut m = Matrix4::identity();
        m[(2, 3)] = f64::NAN; // column-major index 3 * 4 + 2
        let e = Pose::from_homogeneous(&m).unwrap_err();
        assert!(matches!(e, GeomError::NonFinite { index: 14, .. }), "{e:?}");
        let mut m = Matrix4::identity();
        m[(1, 1)] = f64::INFINITY;
        assert!(matches!(
            Pose::from_homogeneous(&m),
            Err(GeomError::NonFinite { index: 5, .. })
        ));
    }

    proptest! {
        /// Composition with the inverse is the identity (1e-12: products of
        /// translations up to 10 m with rotations accumulate ~10 eps per entry).
        #[test]
        fn inverse_composes_to_identity(t in prop::array::uniform3(-10.0..10.0f64),
                                        r in prop::array::uniform3(-3.0..3.0f64)) {
            let p = Pose::from_vector6(&[t[0], t[1], t[2], r[0], r[1], r[2]]).expect("finite");
            let id = p * p.inverse();
            prop_assert!(id.translation().norm() < 1e-12);
            prop_assert!(id.theta_u().norm() < 1e-12);
            let id2 = p.inv_mul(&p);
            prop_assert!(id2.translation().norm() < 1e-12);
        }

        /// Valid poses are accepted and come back (1e-14: one matrix to
        /// quaternion conversion, a few eps on entries of order 1).
        #[test]
        fn homogeneous_accepts_rotations(t in prop::array::uniform3(-10.0..10.0f64),
                                         r in prop::array::uniform3(-3.2..3.2f64)) {
            let p = Pose::from_vector6(&[t[0], t[1], t[2], r[0], r[1], r[2]]).expect("finite");
            let q = Pose::from_homogeneous(&p.to_homogeneous());
            prop_assert!(q.is_ok(), "{:?}", q);
            let (dt, dr) = p.distance(&q.expect("checked"));
            prop_assert!(dt < 1e-14 * (1.0 + p.translation().norm()) && dr < 1e-14, "{} {}", dt, dr);
        }

        /// Scaled blocks (by 1 +- 1e-4 or more), transposed matrices with a
        /// translation, symmetric perturbations `R (I + S)` with
        /// `max |S| >= 1e-4` (100 times the tolerance) and mirrors are
        /// refused.
        #[test]
        fn homogeneous_refuses_non_rotations(
            t in prop::array::uniform3(-10.0..10.0f64),
            r in prop::array::uniform3(-3.2..3.2f64),
            scale in prop_oneof![0.1..0.9999f64, 1.0001..10.0f64],
            s in prop::array::uniform6(-1.0..1.0f64),
            size in 1e-4..0.3f64,
            flip in 0..3usize,
        ) {
            let p = Pose::from_vector6(&[t[0], t[1], t[2], r[0], r[1], r[2]]).expect("finite");
            let m = p.to_homogeneous();

            let mut scaled = m;
            scaled.fixed_view_mut::<3, 3>(0, 0).scale_mut(scale);
            prop_assert!(Pose::from_homogeneous(&scaled).is_err());
            prop_assert!(Pose::from_homogeneous(&(m * scale)).is_err());

            if p.translation().amax() > 1e-3 {
                prop_assert!(Pose::from_homogeneous(&m.transpose()).is_err());
            }

            let sym = Matrix3::new(s[0], s[3], s[4], s[3], s[1], s[5], s[4], s[5], s[2]);
            let amax = sym.amax();
            prop_assume!(amax > 1e-3);
            let sym = sym * (size / amax);
            let r_perturbed = p.rotation_matrix() * (Matrix3::identity() + sym);
            let mut perturbed = m;
            perturbed.fixed_view_mut::<3, 3>(0, 0).copy_from(&r_perturbed);
            prop_assert!(Pose::from_homogeneous(&perturbed).is_err());

            let mut mirrored = m;
            mirrored.fixed_view_mut::<3, 1>(0, flip).neg_mut();
            prop_assert!(Pose::from_homogeneous(&mirrored).is_err());
        }

        /// Composition is associative on points.
        #[test]
        fn composition_acts_on_points(a in prop::array::uniform6(-2.0..2.0f64),
                                      b in prop::array::uniform6(-2.0..2.0f64),
                                      p in prop::array::uniform3(-1.0..1.0f64)) {
            let a_m_b = Pose::from_vector6(&a).expect("finite");
            let b_m_c = Pose::from_vector6(&b).expect("finite");
            let c_p = Point3::new(p[0], p[1], p[2]);
            let lhs = (a_m_b * b_m_c).transform_point(&c_p);
            let rhs = a_m_b.transform_point(&b_m_c.transform_point(&c_p));
            prop_assert!((lhs - rhs).norm() < 1e-13);
        }
    }
}
