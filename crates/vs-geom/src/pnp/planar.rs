//! The two poses of a planar target from a homography (the planar ambiguity),
//! after Collins and Bartoli, "Infinitesimal Plane-based Pose Estimation"
//! (IPPE, IJCV 2014).
//!
//! The target points are first written in a plane frame `p` (origin at their
//! centroid, third axis normal to the plane), `pP_i = (X_i, Y_i, 0)`. The
//! homography `H` with `(x_i, y_i, 1) ~ H (X_i, Y_i, 1)` is the direct linear
//! transform on Hartley-normalized points: the unit vector `h` minimising
//! `|A h|` over the two rows per point
//!
//! `[-X, -Y, -1, 0, 0, 0, x X, x Y, x]`, `[0, 0, 0, -X, -Y, -1, y X, y Y, y]`,
//!
//! the eigenvector of the least eigenvalue of `A^T A` (9 x 9).
//!
//! IPPE reads the pose from the homography at the plane origin: its image
//! `v = H(0, 0)` and the Jacobian `J` of `(X, Y) -> H(X, Y)` there. With `R_v`
//! the rotation taking the optical axis onto the ray of `v`,
//! `B = [I_2, -v] R_v[:, 0..2]` and `A = B^-1 J`, let `gamma` be the largest
//! singular value of `A`, `R22 = A / gamma`, `b = (sqrt(1 - |R22 col 0|^2 ...))`
//! the completion of `R22` to the top-left of a rotation, `(c, a)` the third
//! column from the cross product of the first two. The two rotations
//!
//! `cRp = R_v [R22, c; b^T, a]` and `cRp' = R_v [R22, -c; -b^T, a]`
//!
//! are the two solutions, exact for an affine camera and the two local minima
//! of the reprojection error under perspective; each translation is the linear
//! least-squares solution given its rotation.

use crate::pose::Pose;
use nalgebra::{
    Matrix2, Matrix3, Point3, Rotation3, SMatrix, SVector, UnitQuaternion, Vector2, Vector3,
};

/// The Hartley normalisation of 2D points: centroid to the origin, mean
/// distance sqrt(2). Returns (centre, scale) or `None` if all coincide.
fn normalization(pts: impl Iterator<Item = Vector2<f64>> + Clone) -> Option<(Vector2<f64>, f64)> {
    let n = pts.clone().count() as f64;
    let c = pts.clone().fold(Vector2::zeros(), |a, p| a + p) / n;
    let d = pts.map(|p| (p - c).norm()).sum::<f64>() / n;
    (d > 1e-300 && d.is_finite()).then(|| (c, core::f64::consts::SQRT_2 / d))
}

/// The homography `(x, y, 1) ~ H (X, Y, 1)` by the normalized DLT, where
/// `(X, Y)` are the first two coordinates of `pMo oP_i`; `None` when the points
/// do not determine it (the least two eigenvalues of `A^T A` both negligible:
/// collinear points).
pub(crate) fn homography(
    p_m_o: &Pose,
    o_points: &[Point3<f64>],
    x: &[f64],
    y: &[f64],
) -> Option<Matrix3<f64>> {
    let plane = o_points.iter().map(|o_p| {
        let q = p_m_o.transform_point(o_p);
        Vector2::new(q.x, q.y)
    });
    let img = (0..x.len()).map(|i| Vector2::new(x[i], y[i]));
    let (co, so) = normalization(plane.clone())?;
    let (ci, si) = normalization(img.clone())?;
    let mut ata = SMatrix::<f64, 9, 9>::zeros();
    for (p, q) in plane.zip(img) {
        let (px, py) = ((p.x - co.x) * so, (p.y - co.y) * so);
        let (qx, qy) = ((q.x - ci.x) * si, (q.y - ci.y) * si);
        let r1 = SVector::<f64, 9>::from_column_slice(&[
            -px,
            -py,
            -1.0,
            0.0,
            0.0,
            0.0,
            qx * px,
            qx * py,
            qx,
        ]);
        let r2 = SVector::<f64, 9>::from_column_slice(&[
            0.0,
            0.0,
            0.0,
            -px,
            -py,
            -1.0,
            qy * px,
            qy * py,
            qy,
        ]);
        ata += r1 * r1.transpose() + r2 * r2.transpose();
    }
    let eig = ata.symmetric_eigen();
    let mut order = [0usize; 9];
    for (k, o) in order.iter_mut().enumerate() {
        *o = k;
    }
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let (l0, l1, lmax) = (
        eig.eigenvalues[order[0]],
        eig.eigenvalues[order[1]],
        eig.eigenvalues[order[8]],
    );
    // a one-dimensional null space: the second least eigenvalue must stand
    // clear of rounding (1e-10 of the largest, normalized points being O(1))
    if !(l1 > 1e-10 * lmax) || !(l0 < l1) {
        return None;
    }
    let h = eig.eigenvectors.column(order[0]);
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let t_o = Matrix3::new(so, 0.0, -so * co.x, 0.0, so, -so * co.y, 0.0, 0.0, 1.0);
    let t_i_inv = Matrix3::new(1.0 / si, 0.0, ci.x, 0.0, 1.0 / si, ci.y, 0.0, 0.0, 1.0);
    let hm = t_i_inv * hn * t_o;
    hm.iter().all(|v| v.is_finite()).then_some(hm)
}

/// The two rotations `cRp` of IPPE from the homography (see the module docs),
/// or `None` when `H` maps the plane origin to infinity.
pub(crate) fn ippe_rotations(h: &Matrix3<f64>) -> Option<[Matrix3<f64>; 2]> {
    let w = h[(2, 2)];
    if !(w.abs() > 1e-300) {
        return None;
    }
    let v = Vector2::new(h[(0, 2)] / w, h[(1, 2)] / w);
    let j = Matrix2::new(
        h[(0, 0)] - h[(2, 0)] * v.x,
        h[(0, 1)] - h[(2, 1)] * v.x,
        h[(1, 0)] - h[(2, 0)] * v.y,
        h[(1, 1)] - h[(2, 1)] * v.y,
    ) / w;
    // R_v: the rotation taking (0, 0, 1) onto the ray (v, 1), Rodrigues
    let t = v.norm();
    let r_v = if t < 1e-300 {
        Matrix3::identity()
    } else {
        let s = (1.0 + t * t).sqrt();
        let (cos, sin) = (1.0 / s, t / s);
        let k = Matrix3::new(0.0, 0.0, v.x, 0.0, 0.0, v.y, -v.x, -v.y, 0.0) / t;
        Matrix3::identity() + k * sin + k * k * (1.0 - cos)
    };
    let b = Matrix2::new(
        r_v[(0, 0)] - v.x * r_v[(2, 0)],
        r_v[(0, 1)] - v.x * r_v[(2, 1)],
        r_v[(1, 0)] - v.y * r_v[(2, 0)],
        r_v[(1, 1)] - v.y * r_v[(2, 1)],
    );
    let a = b.try_inverse()? * j;
    let aat = a * a.transpose();
    let gamma = (0.5
        * (aat[(0, 0)]
            + aat[(1, 1)]
            + ((aat[(0, 0)] - aat[(1, 1)]).powi(2) + 4.0 * aat[(0, 1)].powi(2)).sqrt()))
    .sqrt();
    if !(gamma > 0.0) || !gamma.is_finite() {
        return None;
    }
    let r22 = a / gamma;
    let hh = Matrix2::identity() - r22.transpose() * r22;
    let mut bv = Vector2::new(hh[(0, 0)].max(0.0).sqrt(), hh[(1, 1)].max(0.0).sqrt());
    if hh[(0, 1)] < 0.0 {
        bv.y = -bv.y;
    }
    let d = Vector3::new(r22[(0, 0)], r22[(1, 0)], bv.x).cross(&Vector3::new(
        r22[(0, 1)],
        r22[(1, 1)],
        bv.y,
    ));
    let (c, a3) = (Vector2::new(d.x, d.y), d.z);
    let m1 = Matrix3::new(
        r22[(0, 0)],
        r22[(0, 1)],
        c.x,
        r22[(1, 0)],
        r22[(1, 1)],
        c.y,
        bv.x,
        bv.y,
        a3,
    );
    let m2 = Matrix3::new(
        r22[(0, 0)],
        r22[(0, 1)],
        -c.x,
        r22[(1, 0)],
        r22[(1, 1)],
        -c.y,
        -bv.x,
        -bv.y,
        a3,
    );
    Some([r_v * m1, r_v * m2])
}

/// The translation minimising the algebraic reprojection error given the
/// rotation: per point, `t_x - x t_z = x Q_z - Q_x` and `t_y - y t_z = y Q_z - Q_y`
/// with `Q = cRo oP`, solved by the 3 x 3 normal equations.
pub(crate) fn translation_given_rotation(
    c_r_o: &UnitQuaternion<f64>,
    o_points: &[Point3<f64>],
    x: &[f64],
    y: &[f64],
) -> Option<Vector3<f64>> {
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for (i, p) in o_points.iter().enumerate() {
        let q = c_r_o * p.coords;
        for (row, rhs) in [
            (Vector3::new(1.0, 0.0, -x[i]), x[i] * q.z - q.x),
            (Vector3::new(0.0, 1.0, -y[i]), y[i] * q.z - q.y),
        ] {
            ata += row * row.transpose();
            atb += row * rhs;
        }
    }
    let t = ata.cholesky()?.solve(&atb);
    t.iter().all(|v| v.is_finite()).then_some(t)
}

/// The two candidate poses `cMo` of a planar target; `p_m_o` takes object
/// coordinates to the plane frame (the plane is `Z = 0` there).
pub(crate) fn planar_candidates(
    p_m_o: &Pose,
    o_points: &[Point3<f64>],
    x: &[f64],
    y: &[f64],
) -> Option<[Pose; 2]> {
    let h = homography(p_m_o, o_points, x, y)?;
    let rs = ippe_rotations(&h)?;
    let p_r_o = p_m_o.rotation();
    let mut out = [Pose::identity(); 2];
    for (k, c_r_p) in rs.iter().enumerate() {
        let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*c_r_p));
        // cRo = cRp pRo; the translation is solved in the object frame directly
        let c_r_o = rot * p_r_o;
        let t = translation_given_rotation(&c_r_o, o_points, x, y)?;
        out[k] = Pose::from_parts(t, c_r_o);
    }
    Some(out)
}
