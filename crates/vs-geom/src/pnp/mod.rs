//! Closed-form pose from point correspondences (PnP), for 3 or more points,
//! coplanar or not, then refined; for initialising and re-initialising a pose
//! model without a guess.
//!
//! Given object points `oP_i` and their normalized images `(x_i, y_i)`,
//! [`solve_pnp`] returns the candidate poses `cMo`, each refined by
//! Levenberg-Marquardt on all points ([`refine_pose`]) and sorted by their RMS
//! reprojection residual:
//!
//! - 3 points: P3P (Grunert), up to 4 poses that all reproject exactly; the
//!   caller chooses (for example the one nearest a prediction);
//! - 4 or more coplanar points: the homography and its two IPPE poses, the two
//!   sides of the planar ambiguity (both kept, so that the caller can choose
//!   the one consistent with the motion);
//! - 4 or more points not coplanar: P3P on triples spread over the target,
//!   every candidate refined on all points, the distinct minima kept.
//!
//! The target is taken as planar when the least eigenvalue of the covariance of
//! its points is below `1e-10` of the largest (an out-of-plane spread under
//! 1e-5 of the in-plane one). No allocation: every buffer is a fixed-size
//! nalgebra matrix.
//!
//! A well-kept crate was checked first: `sqpnp` 0.4 depends on nalgebra 0.34
//! and glam, `lambda-twist` 0.7 on cv-core (an older nalgebra), so neither
//! shares our nalgebra 0.35 types.

mod p3p;
mod planar;
mod refine;

pub use refine::{Refined, refine_pose};

use crate::error::{GeomError, Result};
use crate::pose::Pose;
use nalgebra::{Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};

/// The most candidate poses [`solve_pnp`] returns.
pub const MAX_PNP_SOLUTIONS: usize = 4;

/// Levenberg-Marquardt steps for each candidate of [`solve_pnp`].
const REFINE_ITERATIONS: usize = 50;

/// One candidate pose of [`solve_pnp`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PnpSolution {
    /// The pose of the target in the camera frame.
    pub c_m_o: Pose,
    /// Its RMS reprojection residual per coordinate, normalized units:
    /// `sqrt(sum_i |s_i - f_s(cMo oP_i)|^2 / (2 n))`.
    pub rms: f64,
}

/// The candidates of [`solve_pnp`], best (least residual) first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PnpSolutions {
    len: usize,
    solutions: [PnpSolution; MAX_PNP_SOLUTIONS],
    planar: bool,
}

impl PnpSolutions {
    /// The candidates, least residual first (never empty when returned by
    /// [`solve_pnp`]).
    pub fn as_slice(&self) -> &[PnpSolution] {
        &self.solutions[..self.len]
    }

    /// The candidate of least residual.
    pub fn best(&self) -> &PnpSolution {
        &self.solutions[0]
    }

    /// Whether the target was treated as planar (then the second candidate,
    /// when there is one, is the other side of the planar ambiguity).
    pub fn planar(&self) -> bool {
        self.planar
    }

    fn insert(&mut self, c_m_o: Pose, rms: f64) {
        // a candidate already found (refined onto the same minimum) is kept once
        let dup = self.as_slice().iter().position(|s| {
            let (dt, dr) = s.c_m_o.distance(&c_m_o);
            dt < 1e-7 * (1.0 + c_m_o.translation().norm()) && dr < 1e-7
        });
        match dup {
            Some(k) if rms < self.solutions[k].rms => {
                self.solutions[k] = PnpSolution { c_m_o, rms }
            }
            Some(_) => return,
            None if self.len < MAX_PNP_SOLUTIONS => {
                self.solutions[self.len] = PnpSolution { c_m_o, rms };
                self.len += 1;
            }
            None => {
                let worst = &mut self.solutions[MAX_PNP_SOLUTIONS - 1];
                if rms < worst.rms {
                    *worst = PnpSolution { c_m_o, rms };
                } else {
                    return;
                }
            }
        }
        self.solutions[..self.len].sort_by(|a, b| a.rms.total_cmp(&b.rms));
    }
}

/// The shape of a point set: the plane frame `pMo` (origin at the centroid,
/// third axis along the least principal direction) and whether the points lie
/// in its plane `Z = 0`.
fn principal_frame(o_points: &[Point3<f64>]) -> Result<(Pose, bool)> {
    let n = o_points.len() as f64;
    let c = o_points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let mut cov = Matrix3::zeros();
    for p in o_points {
        let d = p.coords - c;
        cov += d * d.transpose();
    }
    let eig = cov.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let l = order.map(|k| eig.eigenvalues[k]);
    if !(l[2] > 0.0) {
        return Err(GeomError::Degenerate {
            what: "the object points coincide",
        });
    }
    if !(l[1] > 1e-12 * l[2]) {
        return Err(GeomError::Degenerate {
            what: "the object points are collinear",
        });
    }
    let e1: Vector3<f64> = eig.eigenvectors.column(order[2]).into();
    let e2: Vector3<f64> = eig.eigenvectors.column(order[1]).into();
    let e3 = e1.cross(&e2);
    // oRp has the principal axes as columns; pMo = (oMp)^-1
    let o_r_p = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[e1, e2, e3]));
    let o_m_p = Pose::from_parts(c, UnitQuaternion::from_rotation_matrix(&o_r_p));
    Ok((o_m_p.inverse(), l[0] <= 1e-10 * l[2]))
}

/// The candidate poses `cMo` for object points `oP_i` seen at normalized image
/// points `(x_i, y_i)` (see the module docs), least residual first. No
/// allocation.
///
/// # Errors
///
/// Lengths that differ, fewer than 3 points, a non-finite value, object points
/// that coincide or are collinear, or no candidate with every point in front of
/// the camera ([`GeomError::Degenerate`]).
///
/// ```
/// use nalgebra::Point3;
/// use vs_geom::{Pose, project_point, solve_pnp};
/// # fn main() -> Result<(), vs_geom::GeomError> {
/// let o_points = [
///     Point3::new(-0.05, -0.05, 0.0), Point3::new(0.05, -0.05, 0.0),
///     Point3::new(0.05, 0.05, 0.0), Point3::new(-0.05, 0.05, 0.0),
/// ];
/// let c_m_o = Pose::from_vector6(&[-0.072, -0.035, 1.21, -0.35, 0.34, 0.050])?;
/// let (mut x, mut y) = ([0.0; 4], [0.0; 4]);
/// for i in 0..4 {
///     let (s, _) = project_point(&c_m_o, &o_points[i], i)?;
///     (x[i], y[i]) = (s.x, s.y);
/// }
/// let sol = solve_pnp(&o_points, &x, &y)?;
/// let (dt, dr) = sol.best().c_m_o.distance(&c_m_o);
/// assert!(dt < 1e-9 && dr < 1e-9 && sol.planar());
/// # Ok(()) }
/// ```
pub fn solve_pnp(o_points: &[Point3<f64>], x: &[f64], y: &[f64]) -> Result<PnpSolutions> {
    let n = o_points.len();
    check_lengths!(n, [("image x", x.len()), ("image y", y.len())])?;
    if n < 3 {
        return Err(GeomError::TooFewPoints {
            what: "pose from points (PnP)",
            got: n,
            required: 3,
        });
    }
    for (i, p) in o_points.iter().enumerate() {
        crate::error::check_finite("object point", p.coords.as_slice()).map_err(|_| {
            GeomError::NonFinite {
                what: "object point",
                index: i,
                value: p
                    .coords
                    .iter()
                    .copied()
                    .find(|v| !v.is_finite())
                    .unwrap_or(f64::NAN),
            }
        })?;
    }
    crate::error::check_finite("image x", x)?;
    crate::error::check_finite("image y", y)?;
    let (p_m_o, planar) = principal_frame(o_points)?;
    let mut out = PnpSolutions {
        len: 0,
        solutions: [PnpSolution {
            c_m_o: Pose::identity(),
            rms: f64::INFINITY,
        }; MAX_PNP_SOLUTIONS],
        planar: planar && n >= 4,
    };
    let add = |out: &mut PnpSolutions, c_m_o: &Pose| {
        if let Ok(r) = refine_pose(c_m_o, o_points, x, y, None, REFINE_ITERATIONS)
            && r.sum_sq.is_finite()
            && r.c_m_o.is_finite()
        {
            out.insert(r.c_m_o, (r.sum_sq / (2 * n) as f64).sqrt());
        }
    };
    if out.planar
        && let Some(cands) = planar::planar_candidates(&p_m_o, o_points, x, y)
    {
        for c in &cands {
            add(&mut out, c);
        }
    }
    if out.len == 0 {
        // not planar, 3 points, or a planar set whose homography is degenerate
        let triples = Triples::new(o_points);
        let mut poses = [Pose::identity(); 4];
        for t in triples.iter() {
            let o3 = [o_points[t[0]], o_points[t[1]], o_points[t[2]]];
            let s3 = t.map(|i| [x[i], y[i]]);
            let k = p3p::p3p(&o3, &s3, &mut poses);
            for c in &poses[..k] {
                add(&mut out, c);
            }
        }
    }
    if out.len == 0 {
        return Err(GeomError::Degenerate {
            what: "no pose puts every point in front of the camera",
        });
    }
    Ok(out)
}

/// The triples P3P is tried on: every triple up to 6 points (at most 20);
/// beyond, the triples of four extreme points (the farthest from the
/// centroid, the farthest from it, the one spanning the largest triangle with
/// both, and the farthest from that triangle's plane).
struct Triples {
    len: usize,
    t: [[usize; 3]; 20],
}

impl Triples {
    fn new(o_points: &[Point3<f64>]) -> Self {
        let n = o_points.len();
        let mut t = [[0usize; 3]; 20];
        let mut len = 0;
        if n <= 6 {
            for a in 0..n {
                for b in a + 1..n {
                    for c in b + 1..n {
                        t[len] = [a, b, c];
                        len += 1;
                    }
                }
            }
        } else {
            let c = o_points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n as f64;
            let argmax = |f: &dyn Fn(&Vector3<f64>) -> f64| {
                (0..n)
                    .max_by(|&i, &j| f(&o_points[i].coords).total_cmp(&f(&o_points[j].coords)))
                    .unwrap_or(0)
            };
            let i0 = argmax(&|p| (p - c).norm_squared());
            let p0 = o_points[i0].coords;
            let i1 = argmax(&|p| (p - p0).norm_squared());
            let p1 = o_points[i1].coords;
            let i2 = argmax(&|p| (p1 - p0).cross(&(p - p0)).norm_squared());
            let p2 = o_points[i2].coords;
            let nrm = (p1 - p0).cross(&(p2 - p0));
            let mut i3 = argmax(&|p| nrm.dot(&(p - p0)).abs());
            if [i0, i1, i2].contains(&i3) {
                // a planar set: any fourth point
                i3 = (0..n).find(|i| ![i0, i1, i2].contains(i)).unwrap_or(0);
            }
            for tri in [[i0, i1, i2], [i0, i1, i3], [i0, i2, i3], [i1, i2, i3]] {
                t[len] = tri;
                len += 1;
            }
        }
        Self { len, t }
    }

    fn iter(&self) -> impl Iterator<Item = [usize; 3]> + '_ {
        self.t[..self.len].iter().copied()
    }
}

#[cfg(test)]
mod tests;
