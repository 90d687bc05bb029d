//! Levenberg-Marquardt refinement of a pose on point correspondences.
//!
//! Cost: `E(cMo) = sum_i w_i |s_i - f_s(cMo oP_i)|^2` over normalized image
//! points. With `L_i` the interaction matrix (3) at the projection, a camera
//! displacement `exp(delta^)` (target moved by `exp(-delta^)`) changes the
//! projection by `L_i delta` to first order, so the damped normal equations are
//!
//! `(J^T W J + mu diag(J^T W J)) delta = J^T W e`, `J = [L_1; ...; L_n]`,
//! `e = s - f_s(cMo)`, `cMo <- exp(-delta^) cMo`.
//!
//! A step is accepted only when it lowers `E` and keeps every point in front
//! of the camera; otherwise `mu` grows tenfold and the step is retried. So `E`
//! never increases.

use crate::camera::ImagePoint;
use crate::error::{GeomError, Result};
use crate::interaction::point_interaction;
use crate::kernels::projection::MIN_DEPTH;
use crate::pose::Pose;
use crate::twist::Twist;
use nalgebra::{Matrix6, Point3, Vector6};

/// The result of [`refine_pose`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refined {
    /// The refined pose.
    pub c_m_o: Pose,
    /// The weighted sum of squared residuals at it (normalized units squared).
    pub sum_sq: f64,
    /// Accepted steps.
    pub iterations: usize,
}

/// The weighted sum of squared reprojection residuals at `c_m_o`, or `None`
/// when a point is at or behind the camera (depth at most [`MIN_DEPTH`]).
pub(crate) fn cost(
    c_m_o: &Pose,
    o_points: &[Point3<f64>],
    x: &[f64],
    y: &[f64],
    w: Option<&[f64]>,
) -> Option<f64> {
    let mut sq = 0.0;
    for (i, o_p) in o_points.iter().enumerate() {
        let c_p = c_m_o.transform_point(o_p);
        if !(c_p.z > MIN_DEPTH) {
            return None;
        }
        let (ex, ey) = (x[i] - c_p.x / c_p.z, y[i] - c_p.y / c_p.z);
        sq += w.map_or(1.0, |w| w[i]) * (ex * ex + ey * ey);
    }
    Some(sq)
}

/// Refines `c_m_o` on the correspondences `oP_i <-> (x_i, y_i)` (optional
/// weights `w_i >= 0`) by at most `max_iterations` accepted Levenberg-Marquardt
/// steps (see the module docs); stops early when a step lowers the cost by less
/// than a relative 1e-12 or when no damping up to `1e8` finds a lower cost.
/// No allocation.
///
/// # Errors
///
/// Lengths that differ, no point, a non-finite input, or a point at or behind
/// the camera at the initial pose.
pub fn refine_pose(
    c_m_o: &Pose,
    o_points: &[Point3<f64>],
    x: &[f64],
    y: &[f64],
    weights: Option<&[f64]>,
    max_iterations: usize,
) -> Result<Refined> {
    let n = o_points.len();
    if n == 0 {
        return Err(GeomError::EmptyFeatureSet);
    }
    check_lengths!(n, [("image x", x.len()), ("image y", y.len())])?;
    if let Some(w) = weights {
        check_lengths!(n, [("weights", w.len())])?;
        crate::error::check_finite("weight", w)?;
    }
    crate::error::check_finite("image x", x)?;
    crate::error::check_finite("image y", y)?;
    let mut pose = *c_m_o;
    let mut e = cost(&pose, o_points, x, y, weights).ok_or_else(|| {
        let (index, z) = o_points
            .iter()
            .map(|p| c_m_o.transform_point(p).z)
            .enumerate()
            .find(|(_, z)| !(*z > MIN_DEPTH))
            .unwrap_or((0, f64::NAN));
        GeomError::PointBehindCamera {
            index,
            z,
            min: MIN_DEPTH,
        }
    })?;
    let mut mu = 1e-4;
    let mut iterations = 0;
    while iterations < max_iterations && e > 0.0 {
        let mut jtj = Matrix6::<f64>::zeros();
        let mut jte = Vector6::<f64>::zeros();
        for (i, o_p) in o_points.iter().enumerate() {
            let c_p = pose.transform_point(o_p);
            let s = ImagePoint::new(c_p.x / c_p.z, c_p.y / c_p.z);
            let l = point_interaction(&s, c_p.z);
            let wi = weights.map_or(1.0, |w| w[i]);
            let r = nalgebra::Vector2::new(x[i] - s.x, y[i] - s.y);
            jtj += l.transpose() * l * wi;
            jte += l.transpose() * r * wi;
        }
        let mut accepted = None;
        while mu <= 1e8 {
            let mut a = jtj;
            for k in 0..6 {
                // relative damping, plus an absolute floor for a zero diagonal
                a[(k, k)] += mu * jtj[(k, k)] + 1e-300;
            }
            let step = a.cholesky().map(|c| c.solve(&jte));
            if let Some(delta) = step.filter(|d| d.iter().all(|v| v.is_finite())) {
                let cand = Twist::from_vector6(&delta).exp(-1.0) * pose;
                if let Some(ec) = cost(&cand, o_points, x, y, weights).filter(|&ec| ec < e) {
                    accepted = Some((cand, ec));
                    break;
                }
            }
            mu *= 10.0;
        }
        let Some((cand, ec)) = accepted else { break };
        let gain = e - ec;
        pose = cand;
        e = ec;
        iterations += 1;
        mu = (mu * 0.1).max(1e-12);
        if gain <= 1e-12 * e.max(1e-300) {
            break;
        }
    }
    Ok(Refined {
        c_m_o: pose,
        sum_sq: e,
        iterations,
    })
}
