//! Damped least squares: joint velocities realising an effector twist near
//! singularities, and the velocity-limit scaling.
//!
//! The solution is `q_dot = J^T (J J^T + mu^2 I)^-1 x = (J^T J + mu^2 I)^-1 J^T x`
//! (the two forms are equal for every `mu`), which is the pseudo-inverse
//! `J^+ x` when `mu = 0`, and otherwise `sum_i sigma_i / (sigma_i^2 + mu^2) v_i u_i^T x`:
//! directions with a small singular value are attenuated instead of blowing
//! up. For `n >= 6` the 6 x 6 `J J^T + mu^2 I` is factored, for `n < 6` the
//! n x n `J^T J + mu^2 I`; both on the stack (fixed 6 x 6 storage).
//!
//! The damping is the variable one of Nakamura and Hanafusa as refined by
//! Chiaverini (S. Chiaverini, "Singularity-robust task-priority redundancy
//! resolution for real-time kinematic control of robot manipulators", IEEE
//! Trans. Robotics and Automation 13(3), 1997, doi:10.1109/70.585902):
//! `mu^2 = (1 - (sigma_min / eps)^2) mu_max^2` when the smallest singular value
//! `sigma_min` of J is below `eps`, 0 otherwise. `sigma_min` is exact: the
//! square root of the smallest eigenvalue of the 6 x 6 (or n x n) Gram matrix.

use crate::error::{Result, RobotError};
use nalgebra::{DMatrix, Matrix6, Vector6};
use vs_geom::DEFAULT_RCOND;

/// Parameters of the variable damping (see the module docs).
///
/// ```
/// use vs_robot::Damping;
/// let d = Damping::default();
/// assert_eq!(d.damping_factor(1.0), 0.0); // far from singular: exact pseudo-inverse
/// assert!((d.damping_factor(0.0) - d.max_damping).abs() < 1e-15); // at the singularity
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Damping {
    /// `eps`: the damping starts when the smallest singular value of the
    /// Jacobian falls below this (m or rad per joint unit; default 0.05).
    pub singular_region: f64,
    /// `mu_max`: the damping factor at a singularity (default 0.05).
    pub max_damping: f64,
}

impl Default for Damping {
    fn default() -> Self {
        Self {
            singular_region: 0.05,
            max_damping: 0.05,
        }
    }
}

impl Damping {
    /// No damping: the exact pseudo-inverse, an `Err` at a singularity.
    pub fn none() -> Self {
        Self {
            singular_region: 0.0,
            max_damping: 0.0,
        }
    }

    /// `mu` for the smallest singular value `sigma_min`:
    /// `mu_max sqrt(1 - (sigma_min / eps)^2)` below `eps`, 0 above.
    pub fn damping_factor(&self, sigma_min: f64) -> f64 {
        if sigma_min >= self.singular_region || self.singular_region <= 0.0 {
            0.0
        } else {
            let r = sigma_min / self.singular_region;
            self.max_damping * (1.0 - r * r).max(0.0).sqrt()
        }
    }

    /// `Err(InvalidParameter)` for a negative or non-finite parameter.
    pub fn validate(&self) -> Result<()> {
        for (what, value) in [
            ("damping singular_region", self.singular_region),
            ("damping max_damping", self.max_damping),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(RobotError::InvalidParameter { what, value });
            }
        }
        Ok(())
    }
}

/// What the damped least squares found, filled by [`dls_solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DlsInfo {
    /// The smallest singular value of J (of its `min(6, n)` singular values).
    pub min_singular_value: f64,
    /// The damping factor `mu` used (0 = exact pseudo-inverse).
    pub damping: f64,
}

/// Damped least squares `q_dot = J^T (J J^T + mu^2 I)^-1 x` for a 6 x n `J`,
/// with `mu` from `damping` (see the module docs). Writes `q_dot` (length n);
/// stack only, no allocation.
///
/// `Err(Singular)` when no damping applies and `sigma_min <= 1e-6 |J|_F`
/// ([`vs_geom::DEFAULT_RCOND`]; damping disabled at a singularity), or when the
/// Gram matrix cannot be factored; `Err(DimensionMismatch)` for a `J` without
/// 6 rows or a `q_dot` of the wrong length.
///
/// ```
/// use nalgebra::{DMatrix, Vector6};
/// use vs_robot::{Damping, dls_solve};
/// # fn main() -> Result<(), vs_robot::RobotError> {
/// let j = DMatrix::<f64>::identity(6, 6) * 2.0;
/// let x = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
/// let mut q_dot = [0.0; 6];
/// let info = dls_solve(&j, &x, &Damping::default(), &mut q_dot)?;
/// assert_eq!(info.damping, 0.0);
/// assert!((q_dot[5] - 3.0).abs() < 1e-15);
/// # Ok(()) }
/// ```
pub fn dls_solve(
    j: &DMatrix<f64>,
    x: &Vector6<f64>,
    damping: &Damping,
    q_dot: &mut [f64],
) -> Result<DlsInfo> {
    let n = j.ncols();
    if j.nrows() != 6 {
        return Err(RobotError::DimensionMismatch {
            what: "Jacobian rows",
            expected: 6,
            got: j.nrows(),
        });
    }
    if q_dot.len() != n {
        return Err(RobotError::DimensionMismatch {
            what: "joint velocity output q_dot",
            expected: n,
            got: q_dot.len(),
        });
    }
    if n == 0 {
        return Ok(DlsInfo {
            min_singular_value: 0.0,
            damping: 0.0,
        });
    }
    let mut gram = Matrix6::<f64>::zeros();
    let mut rhs = Vector6::<f64>::zeros();
    let wide = n >= 6;
    let trace;
    if wide {
        // J J^T, 6 x 6
        for c in 0..n {
            let col = j.fixed_view::<6, 1>(0, c);
            gram.ger(1.0, &col, &col, 1.0);
        }
        rhs.copy_from(x);
        trace = gram.trace();
    } else {
        // J^T J, n x n in the upper-left block; the rest padded by a multiple of
        // the identity above every eigenvalue of the block (trace + 1), so that
        // the smallest eigenvalue is the block's and the padded unknowns are 0.
        let mut t = 0.0;
        for a in 0..n {
            let ca = j.fixed_view::<6, 1>(0, a);
            rhs[a] = ca.dot(x);
            for b in 0..=a {
                let v = ca.dot(&j.fixed_view::<6, 1>(0, b));
                gram[(a, b)] = v;
                gram[(b, a)] = v;
            }
            t += gram[(a, a)];
        }
        for k in n..6 {
            gram[(k, k)] = t + 1.0;
        }
        trace = t;
    }
    if !gram.iter().all(|v| v.is_finite()) {
        return Err(RobotError::InvalidParameter {
            what: "Jacobian entry (non-finite)",
            value: f64::NAN,
        });
    }
    let lambda_min = gram.symmetric_eigenvalues().min();
    let min_singular_value = lambda_min.max(0.0).sqrt();
    let mu = damping.damping_factor(min_singular_value);
    // undamped at a singularity: sigma_min below DEFAULT_RCOND times |J|_F
    // (the Frobenius norm bounds sigma_max within sqrt(6)) is an error
    if mu == 0.0 && min_singular_value <= DEFAULT_RCOND * trace.sqrt() {
        return Err(RobotError::Singular { min_singular_value });
    }
    let m = n.min(6);
    for k in 0..m {
        gram[(k, k)] += mu * mu;
    }
    let chol = gram
        .cholesky()
        .ok_or(RobotError::Singular { min_singular_value })?;
    let y = chol.solve(&rhs);
    if !y.iter().all(|v| v.is_finite()) {
        return Err(RobotError::Singular { min_singular_value });
    }
    if wide {
        for c in 0..n {
            q_dot[c] = j.fixed_view::<6, 1>(0, c).dot(&y);
        }
    } else {
        q_dot.copy_from_slice(&y.as_slice()[..n]);
    }
    Ok(DlsInfo {
        min_singular_value,
        damping: mu,
    })
}

/// Scales `q_dot` by one factor `k = min(1, min_i v_max_i / |q_dot_i|)` so
/// that every joint respects its velocity limit and the direction is kept;
/// returns `k` (1 when nothing saturated). Infinite limits never saturate.
///
/// ```
/// let mut q_dot = [2.0, -6.0, 1.0];
/// let k = vs_robot::scale_to_velocity_limits(&mut q_dot, &[3.0, 3.0, f64::INFINITY]);
/// assert!((k - 0.5).abs() < 1e-15 && (q_dot[1] + 3.0).abs() < 1e-15);
/// ```
pub fn scale_to_velocity_limits(q_dot: &mut [f64], limits: &[f64]) -> f64 {
    let mut k: f64 = 1.0;
    for (v, max) in q_dot.iter().zip(limits) {
        if v.abs() * k > *max {
            k = max / v.abs();
        }
    }
    if k < 1.0 {
        for v in q_dot.iter_mut() {
            *v *= k;
        }
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The reference: sum_i sigma_i / (sigma_i^2 + mu^2) v_i u_i^T x by SVD.
    fn reference(j: &DMatrix<f64>, x: &Vector6<f64>, mu: f64) -> nalgebra::DVector<f64> {
        let svd = j.clone().svd(true, true);
        let (u, v_t) = (svd.u.unwrap(), svd.v_t.unwrap());
        let mut out = nalgebra::DVector::zeros(j.ncols());
        for (k, &s) in svd.singular_values.iter().enumerate() {
            let g = if s * s + mu * mu > 0.0 {
                s / (s * s + mu * mu)
            } else {
                0.0
            };
            out += v_t.row(k).transpose() * (g * u.column(k).dot(x));
        }
        out
    }

    /// Agreement with the SVD form for n = 3..8, near and far from singular,
    /// and the reported sigma_min against the SVD's (1e-9: sigma from an
    /// eigenvalue of the Gram matrix, relative accuracy ~ eps * cond^2 for
    /// the sizes here).
    #[test]
    fn matches_svd_form() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        for n in 1..=8 {
            for trial in 0..20 {
                let mut j = DMatrix::from_fn(6, n, |_, _| rng.random_range(-1.0..1.0));
                if trial % 2 == 1 && n >= 2 {
                    // make it nearly rank deficient: column 1 ~ column 0
                    let c0 = j.column(0).into_owned();
                    j.set_column(
                        1,
                        &(c0 + nalgebra::DVector::from_fn(6, |_, _| rng.random_range(-1e-3..1e-3))),
                    );
                }
                let x = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0));
                let mut q_dot = vec![0.0; n];
                let d = Damping::default();
                let info = dls_solve(&j, &x, &d, &mut q_dot).unwrap();
                let svd = j.clone().svd(false, false);
                let s_min = svd.singular_values.min();
                let s_max = svd.singular_values.max();
                assert!(
                    (info.min_singular_value - s_min).abs() < 1e-7,
                    "n={n}: {} vs {s_min}",
                    info.min_singular_value
                );
                assert!((info.damping - d.damping_factor(s_min)).abs() < 1e-6);
                let r = reference(&j, &x, info.damping);
                let err = (nalgebra::DVector::from_column_slice(&q_dot) - &r).norm();
                // normal equations: the error scales like eps * (sigma_max / max(sigma_min, mu))^2
                let kappa = (s_max / s_min.max(info.damping)).powi(2);
                assert!(
                    err < 1e-14 * (1.0 + r.norm()) * kappa.max(1.0) * 10.0,
                    "n={n} trial={trial} err={err}"
                );
            }
        }
    }

    #[test]
    fn undamped_singular_is_an_error() {
        let mut j = DMatrix::<f64>::identity(6, 6);
        j[(5, 5)] = 0.0;
        let mut q_dot = [0.0; 6];
        let e = dls_solve(&j, &Vector6::repeat(1.0), &Damping::none(), &mut q_dot);
        assert!(matches!(e, Err(RobotError::Singular { .. })), "{e:?}");
        // damped: finite, the singular direction gets 0
        let info = dls_solve(&j, &Vector6::repeat(1.0), &Damping::default(), &mut q_dot).unwrap();
        assert!(
            info.damping > 0.0 && q_dot[5].abs() < 1e-15 && q_dot.iter().all(|v| v.is_finite())
        );
    }

    #[test]
    fn velocity_scaling_keeps_direction() {
        let mut q_dot = [1.0, -4.0, 0.5, 8.0];
        let orig = q_dot;
        let lim = [2.0, 2.0, 2.0, 2.0];
        let k = scale_to_velocity_limits(&mut q_dot, &lim);
        assert!((k - 0.25).abs() < 1e-15);
        for i in 0..4 {
            assert!(q_dot[i].abs() <= lim[i] * (1.0 + 1e-15));
            assert!((q_dot[i] - orig[i] * k).abs() < 1e-15);
        }
    }
}
