//! P3P: the poses that put three object points on three viewing rays
//! (Grunert's solution, as reviewed by Haralick et al., IJCV 1994).
//!
//! With unit bearings `j_i = (x_i, y_i, 1) / |(x_i, y_i, 1)|`, the unknown
//! distances `s_i` along them, the sides `a = |P2 P3|`, `b = |P1 P3|`,
//! `c = |P1 P2|` and the cosines `c_alpha = j2.j3`, `c_beta = j1.j3`,
//! `c_gamma = j1.j2`, the law of cosines gives
//!
//! `a^2 = s2^2 + s3^2 - 2 s2 s3 c_alpha`, and likewise for `b` and `c`.
//!
//! With `u = s2 / s1`, `v = s3 / s1` and `K = (a^2 - c^2) / b^2`, eliminating
//! `s1` and then `u` leaves
//!
//! `u = N(v) / D(v)`, `N(v) = (K - 1) v^2 - 2 K c_beta v + 1 + K`,
//! `D(v) = 2 (c_gamma - v c_alpha)`,
//!
//! and the quartic `D^2 + N^2 - 2 c_gamma N D - (c^2 / b^2)(1 + v^2 - 2 v c_beta) D^2 = 0`
//! (the second cosine law multiplied by `D^2`), formed here by polynomial
//! products rather than expanded by hand. Each positive real root gives
//! `s1^2 = b^2 / (1 + v^2 - 2 v c_beta)`, the camera points `Q_i = s_i j_i`,
//! and the pose from the three pairs `P_i -> Q_i` (the frames of the two
//! triangles). The quartic's roots are the eigenvalues of its companion
//! matrix, each polished by Newton steps.

use crate::pose::Pose;
use nalgebra::{Matrix3, Matrix4, Point3, Rotation3, UnitQuaternion, Vector3};

/// A polynomial `c[0] + c[1] t + ...` of degree at most 4.
pub(crate) type Poly = [f64; 5];

fn mul(a: &Poly, b: &Poly) -> Poly {
    let mut r = [0.0; 5];
    for i in 0..5 {
        for j in 0..5 - i {
            r[i + j] += a[i] * b[j];
        }
    }
    r
}

pub(crate) fn eval(p: &Poly, t: f64) -> f64 {
    p.iter().rev().fold(0.0, |acc, &c| acc * t + c)
}

pub(crate) fn deriv(p: &Poly, t: f64) -> f64 {
    (1..5).rev().fold(0.0, |acc, k| acc * t + k as f64 * p[k])
}

/// The real roots of `p` (degree at most 4), polished by Newton steps; at most
/// 4, in `out`, their number returned. Complex pairs whose imaginary part is
/// within 1e-6 of their modulus are kept as real (a double root found as a
/// near-real pair).
pub(crate) fn real_roots(p: &Poly, out: &mut [f64; 4]) -> usize {
    let scale = p.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    if !(scale > 0.0) || !scale.is_finite() {
        return 0;
    }
    let deg = (1..5)
        .rev()
        .find(|&k| p[k].abs() > 1e-13 * scale)
        .unwrap_or(0);
    let mut n = 0;
    let mut push = |r: f64, n: &mut usize| {
        if r.is_finite() && *n < 4 {
            // Newton polish (the companion eigenvalues are accurate to a few
            // ulps of the largest root only)
            out[*n] = polish(p, r);
            *n += 1;
        }
    };
    match deg {
        0 => {}
        1 => push(-p[0] / p[1], &mut n),
        2 => {
            let (a, b, c) = (p[2], p[1], p[0]);
            let disc = b * b - 4.0 * a * c;
            if disc >= -1e-12 * (b * b).max((4.0 * a * c).abs()) {
                let sq = disc.max(0.0).sqrt();
                let q = -0.5 * (b + b.signum() * sq);
                if q.abs() > 0.0 {
                    push(q / a, &mut n);
                    push(c / q, &mut n);
                } else {
                    push(0.0, &mut n);
                }
            }
        }
        3 => {
            let mut m = Matrix3::zeros();
            for k in 0..3 {
                m[(0, k)] = -p[2 - k] / p[3];
            }
            m[(1, 0)] = 1.0;
            m[(2, 1)] = 1.0;
            for z in m.complex_eigenvalues().iter() {
                if z.im.abs() <= 1e-6 * z.norm().max(1.0) {
                    push(z.re, &mut n);
                }
            }
        }
        _ => {
            let mut m = Matrix4::zeros();
            for k in 0..4 {
                m[(0, k)] = -p[3 - k] / p[4];
            }
            m[(1, 0)] = 1.0;
            m[(2, 1)] = 1.0;
            m[(3, 2)] = 1.0;
            for z in m.complex_eigenvalues().iter() {
                if z.im.abs() <= 1e-6 * z.norm().max(1.0) {
                    push(z.re, &mut n);
                } else if z.im > 0.0 && z.im <= 1e-5 * z.norm().max(1.0) {
                    // a near-double real root can come out of the eigenvalue
                    // solver as a complex pair whose imaginary part is the
                    // square root of the rounding (about 1e-8 relative, up to
                    // ~1e-6 as the conditioning worsens; a genuinely complex
                    // pair is far wider): its real part, polished, is kept
                    // when the quartic vanishes there to rounding
                    let t = polish(p, z.re);
                    let size = p.iter().rev().fold(0.0, |acc, c| acc * t.abs() + c.abs());
                    if eval(p, t).abs() <= 1e-12 * size {
                        push(t, &mut n);
                    }
                }
            }
        }
    }
    n
}

/// Up to four Newton steps on `p` from `t`, each kept only if it lowers
/// `|p|` (near a double root the derivative vanishes and a step can jump
/// away).
fn polish(p: &Poly, t: f64) -> f64 {
    let mut t = t;
    let mut r = eval(p, t).abs();
    for _ in 0..4 {
        let d = deriv(p, t);
        if !(d.abs() > 0.0) {
            break;
        }
        let nt = t - eval(p, t) / d;
        let nr = eval(p, nt).abs();
        if !(nt.is_finite() && nr < r) {
            break;
        }
        (t, r) = (nt, nr);
    }
    t
}

/// The orthonormal frame of a triangle: first axis along `p1 - p0`, third
/// normal to the triangle. `None` for a degenerate (collinear) triangle.
fn triangle_frame(p0: &Vector3<f64>, p1: &Vector3<f64>, p2: &Vector3<f64>) -> Option<Matrix3<f64>> {
    let e1 = (p1 - p0).try_normalize(1e-300)?;
    let n = (p1 - p0).cross(&(p2 - p0));
    // relative collinearity test: |cross| against the product of the sides
    if !(n.norm() > 1e-10 * (p1 - p0).norm() * (p2 - p0).norm()) {
        return None;
    }
    let e3 = n.normalize();
    let e2 = e3.cross(&e1);
    Some(Matrix3::from_columns(&[e1, e2, e3]))
}

/// Grunert's system (module docs) for the object points and the unit
/// bearings `j`: the squared sides, `c_beta`, `N(v)`, `D(v)`
/// and the quartic in `v = s3 / s1`.
pub(crate) struct Grunert {
    /// `a^2 = |P2 P3|^2`, `b^2 = |P1 P3|^2`, `c^2 = |P1 P2|^2`.
    pub(crate) a2: f64,
    pub(crate) b2: f64,
    pub(crate) c2: f64,
    /// `c_beta = j1.j3` (`c_alpha` and `c_gamma` enter `N`, `D` and the
    /// quartic only).
    pub(crate) cb: f64,
    /// `u = N(v) / D(v)`.
    pub(crate) np: Poly,
    pub(crate) dp: Poly,
    /// The quartic whose positive roots are the solutions' `v`.
    pub(crate) quartic: Poly,
}

impl Grunert {
    pub(crate) fn new(o_p: &[Point3<f64>; 3], j: &[Vector3<f64>; 3]) -> Self {
        let p = o_p.map(|q| q.coords);
        let a2 = (p[1] - p[2]).norm_squared();
        let b2 = (p[0] - p[2]).norm_squared();
        let c2 = (p[0] - p[1]).norm_squared();
        let (ca, cb, cg) = (j[1].dot(&j[2]), j[0].dot(&j[2]), j[1].dot(&j[0]));
        let k = (a2 - c2) / b2;
        let np: Poly = [1.0 + k, -2.0 * k * cb, k - 1.0, 0.0, 0.0];
        let dp: Poly = [2.0 * cg, -2.0 * ca, 0.0, 0.0, 0.0];
        let b_v: Poly = [1.0, -2.0 * cb, 1.0, 0.0, 0.0];
        let d2 = mul(&dp, &dp);
        let n2 = mul(&np, &np);
        let nd = mul(&np, &dp);
        let bd2 = mul(&b_v, &d2);
        let mut quartic = [0.0; 5];
        for i in 0..5 {
            quartic[i] = d2[i] + n2[i] - 2.0 * cg * nd[i] - (c2 / b2) * bd2[i];
        }
        Self {
            a2,
            b2,
            c2,
            cb,
            np,
            dp,
            quartic,
        }
    }
}

/// The poses `cMo` with `cMo P_i` on the ray of `(x_i, y_i)`, i = 0, 1, 2, in
/// front of the camera: at most 4, written to `out`, their number returned.
/// Zero for collinear object points or coincident rays.
pub(crate) fn p3p(o_p: &[Point3<f64>; 3], s: &[[f64; 2]; 3], out: &mut [Pose; 4]) -> usize {
    let j = s.map(|[x, y]| Vector3::new(x, y, 1.0).normalize());
    let p = o_p.map(|q| q.coords);
    let Some(f_o) = triangle_frame(&p[0], &p[1], &p[2]) else {
        return 0;
    };
    let g = Grunert::new(o_p, &j);
    let mut roots = [0.0; 4];
    let nr = real_roots(&g.quartic, &mut roots);
    let mut count = 0;
    for &v in &roots[..nr] {
        let den = 1.0 + v * v - 2.0 * v * g.cb;
        if !(v > 0.0) || !(den > 0.0) {
            continue;
        }
        let d = eval(&g.dp, v);
        if !(d.abs() > 1e-14) {
            continue;
        }
        let u = eval(&g.np, v) / d;
        if !(u > 0.0) {
            continue;
        }
        let s1 = (g.b2 / den).sqrt();
        let q = [j[0] * s1, j[1] * (u * s1), j[2] * (v * s1)];
        // the camera triangle must have the object triangle's sides: to
        // rounding for a simple root, to ~sqrt(eps) for a near-double one
        // taken from a complex pair (a genuinely complex pair's real part
        // is no solution, and fails this by orders of magnitude)
        let sides = [(0, 1, g.c2), (1, 2, g.a2), (0, 2, g.b2)];
        if !sides
            .iter()
            .all(|&(i, k, d2)| ((q[i] - q[k]).norm_squared() - d2).abs() <= 1e-6 * d2)
        {
            continue;
        }
        let Some(f_c) = triangle_frame(&q[0], &q[1], &q[2]) else {
            continue;
        };
        // cRo maps the object triangle's frame onto the camera's
        let r = f_c * f_o.transpose();
        let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        let t = q[0] - rot * p[0];
        let pose = Pose::from_parts(t, rot);
        if pose.is_finite() && count < 4 {
            out[count] = pose;
            count += 1;
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (t - 1)(t - 2)(t + 3)(t - 0.5): all four roots to 1e-12 (polished).
    #[test]
    fn quartic_roots() {
        let f = |r: f64| -> Poly { [-r, 1.0, 0.0, 0.0, 0.0] };
        let p = mul(&mul(&f(1.0), &f(2.0)), &mul(&f(-3.0), &f(0.5)));
        let mut out = [0.0; 4];
        let n = real_roots(&p, &mut out);
        assert_eq!(n, 4);
        let mut r = out;
        r.sort_by(f64::total_cmp);
        for (a, b) in r.iter().zip([-3.0, 0.5, 1.0, 2.0]) {
            assert!((a - b).abs() < 1e-12, "{r:?}");
        }
        // t^2 + 1 times (t - 1)(t + 1): two real roots only
        let q = mul(&[1.0, 0.0, 1.0, 0.0, 0.0], &mul(&f(1.0), &f(-1.0)));
        assert_eq!(real_roots(&q, &mut out), 2);
        // a leading coefficient of zero: the cubic's roots
        let c = mul(&f(1.0), &mul(&f(2.0), &f(3.0)));
        assert_eq!(real_roots(&c, &mut out), 3);
        assert_eq!(real_roots(&[0.0; 5], &mut out), 0);
    }
}
