//! The 6 x 6 solve of the pose correction: `L D L^T` of the normal equations
//! with vs-geom's pivot-ratio test, written for speed.
//!
//! It computes exactly what [`vs_geom::NormalEquations::try_solve`] computes
//! (same factorisation, same refusals, same [`IllConditioned`] report; checked
//! by a property test) on fixed-size arrays with reciprocal pivots, which the
//! compiler fully unrolls: about four times faster on the per-frame path.

use nalgebra::Vector6;
use vs_geom::{IllConditioned, NormalEquations};

/// Solves `(L^T L) x = L^T e` accumulated in `ne` by `L D L^T`; refuses, with
/// the pivot ratio, when fewer than 6 rows were added, when a pivot is not
/// positive, or when `min D_i <= min_pivot_ratio * max D_i`.
///
/// Reads the upper triangle of `ne.jtj` (the one
/// [`NormalEquations::add_point`] writes; `add_row` writes both).
pub(crate) fn solve_normal_equations(
    ne: &NormalEquations,
    min_pivot_ratio: f64,
) -> Result<Vector6<f64>, IllConditioned> {
    if ne.rows() < 6 {
        return Err(IllConditioned {
            index: ne.rows(),
            pivot_ratio: 0.0,
        });
    }
    // a[i][j] = A(i, j) for j <= i, read from the upper triangle A(j, i)
    let mut a = [[0.0f64; 6]; 6];
    for i in 0..6 {
        for j in 0..=i {
            a[i][j] = ne.jtj[(j, i)];
        }
    }
    let mut l = [[0.0f64; 6]; 6];
    let mut d = [0.0f64; 6];
    let mut inv_d = [0.0f64; 6];
    for j in 0..6 {
        let mut dj = a[j][j];
        for k in 0..j {
            dj -= l[j][k] * l[j][k] * d[k];
        }
        if !(dj > 0.0) {
            return Err(IllConditioned {
                index: j,
                pivot_ratio: 0.0,
            });
        }
        d[j] = dj;
        inv_d[j] = 1.0 / dj;
        for i in (j + 1)..6 {
            let mut lij = a[i][j];
            for k in 0..j {
                lij -= l[i][k] * l[j][k] * d[k];
            }
            l[i][j] = lij * inv_d[j];
        }
    }
    let (mut dmin, mut dmax, mut imin) = (d[0], d[0], 0);
    for (i, &di) in d.iter().enumerate() {
        if di < dmin {
            dmin = di;
            imin = i;
        }
        dmax = dmax.max(di);
    }
    let ratio = dmin / dmax;
    if !(ratio > min_pivot_ratio) {
        return Err(IllConditioned {
            index: imin,
            pivot_ratio: if ratio.is_finite() { ratio } else { 0.0 },
        });
    }
    let mut x = [0.0f64; 6];
    for i in 0..6 {
        let mut xi = ne.jte[i];
        for k in 0..i {
            xi -= l[i][k] * x[k];
        }
        x[i] = xi;
    }
    for i in 0..6 {
        x[i] *= inv_d[i];
    }
    for i in (0..6).rev() {
        let mut xi = x[i];
        for k in (i + 1)..6 {
            xi -= l[k][i] * x[k];
        }
        x[i] = xi;
    }
    Ok(Vector6::from(x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use vs_geom::ImagePoint;

    proptest! {
        /// Same decisions and the same solution as vs-geom's `try_solve`, on
        /// random point sets from well conditioned to degenerate (points
        /// squeezed towards a line by `squeeze`). 1e-12 relative: the same
        /// operations, with a multiplication by 1/D instead of a division.
        #[test]
        fn equals_vs_geom(pts in prop::collection::vec((-0.3..0.3f64, -0.3..0.3f64, 0.3..3.0f64, -0.01..0.01f64, -0.01..0.01f64), 1..12),
                          squeeze in prop::sample::select(vec![1.0, 1e-3, 1e-6, 0.0]),
                          ratio in prop::sample::select(vec![1e-8, 1e-4, 1e-2])) {
            let mut ne = NormalEquations::new();
            for p in &pts {
                ne.add_point(&ImagePoint::new(p.0, p.1 * squeeze), p.2, [p.3, p.4]);
            }
            let ours = solve_normal_equations(&ne, ratio);
            let theirs = ne.try_solve(ratio);
            match (ours, theirs) {
                (Ok(a), Ok(b)) => prop_assert!((a - b).norm() <= 1e-12 * b.norm().max(1e-300)),
                (Err(a), Err(b)) => {
                    prop_assert_eq!(a.index, b.index);
                    prop_assert!((a.pivot_ratio - b.pivot_ratio).abs() <= 1e-12 * b.pivot_ratio.abs().max(1e-300));
                }
                (a, b) => prop_assert!(false, "ours {:?}, vs-geom {:?}", a, b),
            }
        }
    }
}
