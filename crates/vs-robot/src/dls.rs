//! Damped least squares: joint velocities realising an effector twist near
//! singularities, and the velocity-limit scaling.
//!
//! The solution is `q_dot = J^T (J J^T + mu^2 I)^-1 x = (J^T J + mu^2 I)^-1 J^T x`
//! (the two forms are equal for every `mu`), which is the pseudo-inverse
//! `J^+ x` when `mu = 0`, and otherwise `sum_i sigma_i / (sigma_i^2 + mu^2) v_i u_i^T x`:
//! directions with a small singular value are attenuated instead of blowing
//! up. For `n >= 6` the 6 x 6 `J J^T + mu^2 I` is factored, for `n < 6` the
//! n x n `J^T J + mu^2 I`; both by nalgebra's Cholesky factorisation of a
//! fixed-size matrix (on the stack), the one the rest of the workspace uses
//! for small SPD systems besides the 6 x 6 block `L D L^T` of
//! `vs_geom::ldlt_solve6` (one solve per factorisation; here the factor
//! serves the inverse iteration's solves too).
//!
//! The damping is the variable one of Nakamura and Hanafusa as refined by
//! Chiaverini (S. Chiaverini, "Singularity-robust task-priority redundancy
//! resolution for real-time kinematic control of robot manipulators", IEEE
//! Trans. Robotics and Automation 13(3), 1997, doi:10.1109/70.585902):
//! `mu^2 = (1 - (sigma_min / eps)^2) mu_max^2` when the smallest singular value
//! `sigma_min` of J is below `eps`, 0 otherwise. `sigma_min` is the square
//! root of the smallest eigenvalue of the 6 x 6 (or n x n) Gram matrix, found
//! by inverse iteration (see [`DlsWorkspace`]).

use crate::error::{Result, RobotError};
use nalgebra::{Cholesky, Const, DMatrix, SMatrix, SVector, Vector6};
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
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if ok(self.singular_region) && ok(self.max_damping) {
            return Ok(());
        }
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
    /// The smallest singular value of J (of its `min(6, n)` singular values),
    /// estimated as described at [`DlsWorkspace`]; 0 when the Gram matrix is
    /// numerically singular.
    pub min_singular_value: f64,
    /// The damping factor `mu` used (0 = exact pseudo-inverse).
    pub damping: f64,
    /// Solves spent by the inverse iteration on `sigma_min`.
    pub iterations: usize,
}

/// Iterations of the inverse iteration at most.
const MAX_ITERATIONS: usize = 60;
/// Relative residual `|G v - lambda v| / lambda` at which the iteration stops.
const TOLERANCE: f64 = 1e-2;

/// Scratch of [`dls_solve`]: the last eigenvector estimate, so that a robot
/// moving smoothly gets its smallest singular value in one or two iterations.
///
/// `sigma_min` is found by inverse iteration on the Gram matrix `G` (`J J^T`
/// or `J^T J`) through its Cholesky factor: for a unit `x`, `y = G^-1 x`,
/// and `v = y / |y|` is the next iterate. Its Rayleigh quotient comes without
/// another solve, `lambda = v^T G v = x.y / y.y` (as `G y = x`), and so does
/// its residual, `|G v - lambda v| = |x - lambda y| / |y|`. The iteration
/// stops when that residual is below 1e-2 `lambda` (at most 60 iterations).
/// Then `lambda >= lambda_min(G)` (a Rayleigh quotient) and, by the
/// Kato-Temple inequality, `lambda - lambda_min <= r^2 / (lambda_2 - lambda)`:
/// a relative error of at most `1e-4 lambda / (lambda_2 - lambda)`, about
/// 1e-4 when the smallest eigenvalue is well separated, and within the
/// residual (1e-2 relative) of an eigenvalue of the cluster when it is not,
/// which is immaterial for a damping schedule that varies smoothly with
/// `sigma_min`. Warm-started, one or two solves usually suffice. When `G`
/// cannot be factored it is singular to working precision and
/// `sigma_min = 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct DlsWorkspace {
    x: [f64; 6],
}

impl Default for DlsWorkspace {
    fn default() -> Self {
        Self::new()
    }
}

impl DlsWorkspace {
    /// A fresh workspace (starting vector with no special direction).
    pub fn new() -> Self {
        let x = [0.48, -0.37, 0.41, 0.29, -0.43, 0.45];
        let n = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        Self {
            x: x.map(|v| v / n),
        }
    }
}

/// The Cholesky factor `G = L L^T` of an `M x M` Gram matrix, nalgebra's
/// on the stack (`M` a constant).
type Factor<const M: usize> = Cholesky<f64, Const<M>>;

/// Factors `G` (its lower triangle read); `None` when a pivot is not
/// positive.
#[inline(always)]
fn cholesky<const M: usize>(g: &[[f64; M]; M]) -> Option<Factor<M>> {
    SMatrix::<f64, M, M>::from_fn(|i, j| if i >= j { g[i][j] } else { g[j][i] }).cholesky()
}

/// Solves `L L^T y = b`.
#[inline(always)]
fn chol_solve<const M: usize>(l: &Factor<M>, b: &[f64; M]) -> [f64; M] {
    l.solve(&SVector::<f64, M>::from(*b)).into()
}

/// [`chol_solve`] for two right-hand sides at once.
#[inline(always)]
fn chol_solve_pair<const M: usize>(l: &Factor<M>, b: &[[f64; 2]; M]) -> [[f64; 2]; M] {
    let y = l.solve(&SMatrix::<f64, M, 2>::from_fn(|i, k| b[i][k]));
    core::array::from_fn(|i| [y[(i, 0)], y[(i, 1)]])
}

#[inline(always)]
fn dot<const M: usize>(a: &[f64; M], b: &[f64; M]) -> f64 {
    let mut s = 0.0;
    for k in 0..M {
        s += a[k] * b[k];
    }
    s
}

/// `(lambda_min(G), solves, G^-1 rhs)` by inverse iteration through the
/// factor `l` (see [`DlsWorkspace`]); the first solve also solves for `rhs`
/// (the undamped least squares, used when no damping applies).
#[inline(always)]
fn min_eigenvalue<const M: usize>(
    ws: &mut DlsWorkspace,
    l: &Factor<M>,
    rhs: &[f64; M],
) -> (f64, usize, [f64; M]) {
    let mut x = [0.0; M];
    x.copy_from_slice(&ws.x[..M]);
    let mut nx = dot(&x, &x).sqrt();
    if !(nx > 1e-3) {
        x.copy_from_slice(&DlsWorkspace::new().x[..M]);
        nx = dot(&x, &x).sqrt();
    }
    let inv = 1.0 / nx;
    for v in &mut x {
        *v *= inv;
    }
    let mut lambda = 0.0;
    let mut iterations = 0;
    let mut solution = [0.0; M];
    for _ in 0..MAX_ITERATIONS {
        iterations += 1;
        let y = if iterations == 1 {
            let mut both = [[0.0; 2]; M];
            for k in 0..M {
                both[k] = [x[k], rhs[k]];
            }
            let both = chol_solve_pair(l, &both);
            let mut y = [0.0; M];
            for k in 0..M {
                y[k] = both[k][0];
                solution[k] = both[k][1];
            }
            y
        } else {
            chol_solve(l, &x)
        };
        let xy = dot(&x, &y);
        let yy = dot(&y, &y);
        if !(yy.is_finite() && yy > 0.0 && xy > 0.0) {
            return (0.0, iterations, solution);
        }
        // Rayleigh quotient and residual of the new iterate v = y / |y|
        lambda = xy / yy;
        let mut r2 = 0.0;
        for k in 0..M {
            let d = x[k] - lambda * y[k];
            r2 += d * d;
        }
        let inv = 1.0 / yy.sqrt();
        for k in 0..M {
            x[k] = y[k] * inv;
        }
        // |G v - lambda v|^2 = r2 / yy <= TOL^2 lambda^2
        if r2 <= TOLERANCE * TOLERANCE * lambda * lambda * yy {
            break;
        }
    }
    ws.x[..M].copy_from_slice(&x);
    (lambda, iterations, solution)
}

/// Damped least squares `q_dot = J^T (J J^T + mu^2 I)^-1 x` for a 6 x n `J`,
/// with `mu` from `damping` (see the module docs). Writes `q_dot` (length n);
/// stack only, no allocation.
///
/// `Err(Singular)` when no damping applies and `sigma_min <= 1e-6 |J|_F`
/// ([`vs_geom::DEFAULT_RCOND`]; damping disabled at a singularity);
/// `Err(DimensionMismatch)` for a `J` without 6 rows or a `q_dot` of the
/// wrong length.
///
/// ```
/// use nalgebra::{DMatrix, Vector6};
/// use vs_robot::{Damping, DlsWorkspace, dls_solve};
/// # fn main() -> Result<(), vs_robot::RobotError> {
/// let j = DMatrix::<f64>::identity(6, 6) * 2.0;
/// let x = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
/// let mut q_dot = [0.0; 6];
/// let mut ws = DlsWorkspace::new();
/// let info = dls_solve(&mut ws, &j, &x, &Damping::default(), &mut q_dot)?;
/// assert_eq!(info.damping, 0.0);
/// assert!((info.min_singular_value - 2.0).abs() < 1e-9);
/// assert!((q_dot[5] - 3.0).abs() < 1e-15);
/// # Ok(()) }
/// ```
pub fn dls_solve(
    ws: &mut DlsWorkspace,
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
    let x: &[f64; 6] = &x.data.0[0];
    // column-major, 6 rows
    let cols = j.as_slice();
    match n {
        0 => Ok(DlsInfo {
            min_singular_value: 0.0,
            damping: 0.0,
            iterations: 0,
        }),
        1 => solve_tall::<1>(ws, cols, x, damping, q_dot),
        2 => solve_tall::<2>(ws, cols, x, damping, q_dot),
        3 => solve_tall::<3>(ws, cols, x, damping, q_dot),
        4 => solve_tall::<4>(ws, cols, x, damping, q_dot),
        5 => solve_tall::<5>(ws, cols, x, damping, q_dot),
        _ => solve_wide(ws, cols, x, damping, q_dot),
    }
}

/// The columns of a column-major 6 x n matrix.
#[inline(always)]
fn columns(j: &[f64]) -> impl Iterator<Item = &[f64; 6]> {
    j.chunks_exact(6)
        .filter_map(|c| <&[f64; 6]>::try_from(c).ok())
}

/// `n >= 6`: factor the 6 x 6 `J J^T (+ mu^2 I)`, `q_dot = J^T y`.
fn solve_wide(
    ws: &mut DlsWorkspace,
    cols: &[f64],
    x: &[f64; 6],
    damping: &Damping,
    q_dot: &mut [f64],
) -> Result<DlsInfo> {
    if let Ok(square) = <&[f64; 36]>::try_from(cols) {
        // n = 6, the common arm: every index a constant
        let mut jc = [[0.0f64; 6]; 6];
        for (c, col) in jc.iter_mut().enumerate() {
            col.copy_from_slice(&square[6 * c..6 * c + 6]);
        }
        let mut g = gram(jc.iter());
        let (y, info) = factor_and_solve(ws, &mut g, x, damping)?;
        let mut out = [0.0; 6];
        for c in 0..6 {
            out[c] = dot(&jc[c], &y);
        }
        q_dot.copy_from_slice(&out);
        return check_output(q_dot, info);
    }
    let mut g = gram(columns(cols));
    let (y, info) = factor_and_solve(ws, &mut g, x, damping)?;
    for (out, v) in q_dot.iter_mut().zip(columns(cols)) {
        *out = dot(v, &y);
    }
    check_output(q_dot, info)
}

/// `J J^T` (lower triangle) from the columns of `J`.
#[inline(always)]
fn gram<'a>(cols: impl Iterator<Item = &'a [f64; 6]>) -> [[f64; 6]; 6] {
    // packed, with constant indices once unrolled: the sums stay in registers
    let mut packed = [0.0f64; 21];
    for v in cols {
        let mut k = 0;
        for a in 0..6 {
            for b in 0..a + 1 {
                packed[k] += v[a] * v[b];
                k += 1;
            }
        }
    }
    let mut g = [[0.0f64; 6]; 6];
    let mut k = 0;
    for a in 0..6 {
        for b in 0..a + 1 {
            g[a][b] = packed[k];
            k += 1;
        }
    }
    g
}

/// `n < 6`: factor the n x n `J^T J (+ mu^2 I)`, `q_dot = y`.
fn solve_tall<const M: usize>(
    ws: &mut DlsWorkspace,
    cols: &[f64],
    x: &[f64; 6],
    damping: &Damping,
    q_dot: &mut [f64],
) -> Result<DlsInfo> {
    // J^T J (lower triangle) and J^T x
    let mut g = [[0.0f64; M]; M];
    let mut rhs = [0.0f64; M];
    for (a, ca) in columns(cols).take(M).enumerate() {
        rhs[a] = dot(ca, x);
        for (b, cb) in columns(cols).take(a + 1).enumerate() {
            g[a][b] = dot(ca, cb);
        }
    }
    let (y, info) = factor_and_solve(ws, &mut g, &rhs, damping)?;
    q_dot.copy_from_slice(&y);
    check_output(q_dot, info)
}

/// The shared part: `sigma_min` of the Gram matrix `g` (lower triangle), the
/// damping, the solve of `(g + mu^2 I) y = rhs`.
#[inline(always)]
fn factor_and_solve<const M: usize>(
    ws: &mut DlsWorkspace,
    g: &mut [[f64; M]; M],
    rhs: &[f64; M],
    damping: &Damping,
) -> Result<([f64; M], DlsInfo)> {
    let mut trace = 0.0;
    for k in 0..M {
        trace += g[k][k];
    }
    if !trace.is_finite() || !rhs.iter().all(|v| v.is_finite()) {
        return Err(RobotError::InvalidParameter {
            what: "Jacobian or twist entry (non-finite)",
            value: trace,
        });
    }
    let (min_singular_value, iterations, undamped) = if let Some(l) = cholesky(g) {
        let (lambda, it, y) = min_eigenvalue(ws, &l, rhs);
        (lambda.max(0.0).sqrt(), it, y)
    } else {
        (0.0, 0, [0.0; M])
    };
    let mu = damping.damping_factor(min_singular_value);
    // undamped at a singularity: sigma_min below DEFAULT_RCOND times |J|_F
    // (the Frobenius norm bounds sigma_max within sqrt(6)) is an error
    if mu == 0.0 && min_singular_value <= DEFAULT_RCOND * trace.sqrt() {
        return Err(RobotError::Singular { min_singular_value });
    }
    let y = if mu > 0.0 {
        for k in 0..M {
            g[k][k] += mu * mu;
        }
        let Some(l) = cholesky(g) else {
            return Err(RobotError::Singular { min_singular_value });
        };
        chol_solve(&l, rhs)
    } else {
        undamped
    };
    Ok((
        y,
        DlsInfo {
            min_singular_value,
            damping: mu,
            iterations,
        },
    ))
}

/// `Err(Singular)` for a non-finite `q_dot`, else the info.
fn check_output(q_dot: &[f64], info: DlsInfo) -> Result<DlsInfo> {
    if !q_dot.iter().all(|v| v.is_finite()) {
        return Err(RobotError::Singular {
            min_singular_value: info.min_singular_value,
        });
    }
    Ok(info)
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
                let info = dls_solve(&mut DlsWorkspace::new(), &j, &x, &d, &mut q_dot).unwrap();
                let svd = j.clone().svd(false, false);
                let s_min = svd.singular_values.min();
                let s_max = svd.singular_values.max();
                // residual 1e-2 lambda: lambda to ~1e-4 / (relative gap)
                // (Kato-Temple, see the next test), sigma to half that; the
                // estimate bounds lambda_min from above (Rayleigh quotient).
                // (up to the Gram matrix's rounding, ~eps sigma_max^2 on sigma^2)
                let rounding = 1e-15 * s_max * s_max / s_min;
                assert!(
                    info.min_singular_value >= s_min - rounding,
                    "an upper bound: n={n} trial={trial} {} vs {s_min}",
                    info.min_singular_value
                );
                assert!(
                    (info.min_singular_value - s_min).abs() < 5e-4 * s_min.max(1e-9),
                    "n={n}: {} vs {s_min}",
                    info.min_singular_value
                );
                assert!((info.damping - d.damping_factor(info.min_singular_value)).abs() < 1e-15);
                assert!(info.iterations >= 1 && info.iterations <= 60);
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

    /// The documented bound on the estimate, against the SVD: with
    /// `lambda = sigma_est^2`, `lambda_min <= lambda` (Rayleigh quotient, up
    /// to the Gram matrix's rounding) and, when `lambda_2 > lambda`,
    /// `lambda - lambda_min <= (1e-2 lambda)^2 / (lambda_2 - lambda)`
    /// (Kato-Temple with the stopping residual), for cold starts on random
    /// matrices and for warm starts along a slowly turning one.
    #[test]
    fn estimate_obeys_the_kato_temple_bound() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut ws = DlsWorkspace::new();
        let mut drift = DMatrix::<f64>::zeros(6, 6);
        let mut stalled = 0;
        for trial in 0..400 {
            let n = 1 + trial % 8;
            let warm = trial >= 200;
            let j = if warm {
                // warm start: each matrix a small step from the previous one
                drift += DMatrix::from_fn(6, 6, |_, _| rng.random_range(-0.02..0.02));
                DMatrix::<f64>::identity(6, 6) * 0.3 + &drift
            } else {
                ws = DlsWorkspace::new();
                let mut j = DMatrix::from_fn(6, n, |_, _| rng.random_range(-1.0..1.0));
                if trial % 3 == 0 {
                    // a small singular value: scale a random direction down
                    let c0 = j.column(0) * 1e-3;
                    j.set_column(0, &c0);
                }
                j
            };
            let x = Vector6::from_fn(|_, _| rng.random_range(-1.0..1.0));
            let mut q_dot = vec![0.0; j.ncols()];
            let info = dls_solve(&mut ws, &j, &x, &Damping::default(), &mut q_dot).unwrap();
            let mut sv: Vec<f64> = j
                .clone()
                .svd(false, false)
                .singular_values
                .iter()
                .copied()
                .collect();
            sv.sort_by(f64::total_cmp);
            let (l1, lambda) = (sv[0] * sv[0], info.min_singular_value.powi(2));
            // rounding of the Gram matrix: ~ 10 eps sigma_max^2 on its eigenvalues
            let rounding = 10.0 * f64::EPSILON * sv[sv.len() - 1].powi(2);
            assert!(lambda >= l1 - rounding, "trial {trial}: {lambda} < {l1}");
            if info.iterations == MAX_ITERATIONS {
                // only a slow rate (lambda_1 / lambda_2)^k stalls it
                let ratio = (sv[1] / sv[0]).powi(2);
                assert!(ratio < 1.1, "trial {trial}: not converged, ratio {ratio}");
                stalled += 1;
            }
            // (the bound needs the stopping residual: not when the 60
            // iterations ran out, which happens for eigenvalues within a few
            // per cent of each other; the estimate is then still an upper
            // bound, and within the cluster)
            if sv.len() > 1 && info.iterations < MAX_ITERATIONS {
                let l2 = sv[1] * sv[1];
                if l2 > lambda {
                    let bound = (TOLERANCE * lambda).powi(2) / (l2 - lambda);
                    assert!(
                        lambda - l1 <= bound + rounding,
                        "trial {trial}: {lambda} - {l1} > {bound}"
                    );
                }
            }
        }
        assert!(stalled < 20, "{stalled} of 400 did not converge");
    }

    #[test]
    fn undamped_singular_is_an_error() {
        let mut j = DMatrix::<f64>::identity(6, 6);
        j[(5, 5)] = 0.0;
        let mut q_dot = [0.0; 6];
        let mut ws = DlsWorkspace::new();
        let e = dls_solve(
            &mut ws,
            &j,
            &Vector6::repeat(1.0),
            &Damping::none(),
            &mut q_dot,
        );
        assert!(matches!(e, Err(RobotError::Singular { .. })), "{e:?}");
        // damped: finite, the singular direction gets 0
        let info = dls_solve(
            &mut ws,
            &j,
            &Vector6::repeat(1.0),
            &Damping::default(),
            &mut q_dot,
        )
        .unwrap();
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
