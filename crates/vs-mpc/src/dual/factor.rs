//! The factors of the dual active-set method: the Cholesky factor of `H`,
//! `J = L^{-T}`, and the updates of `J` and `R` (`J^T N = [R; 0]`, `N` the
//! active rows' normals) by Givens rotations when a row is added or dropped
//! (Goldfarb and Idnani 1983, section 4). Matrices are dense, column-major,
//! `n x n` in slices: entry `(r, c)` at `c * n + r`.

/// The size `d` of the leading block of `H` past which `H` is diagonal:
/// every column `c >= d` has no non-zero off its diagonal in the lower
/// triangle that [`cholesky`] reads (column `c` below the diagonal, row `c`
/// left of it). The soft QP's slacks are such a block (`H = diag(P, 2 beta
/// I)`).
fn dense_size(h: &[f64], n: usize) -> usize {
    for c in (0..n).rev() {
        let below = h[c * n + c + 1..(c + 1) * n].iter().any(|&v| v != 0.0);
        let left = (0..c).any(|k| h[k * n + c] != 0.0);
        if below || left {
            return c + 1;
        }
    }
    0
}

/// The Cholesky factor `L` of `H` (`H = L L^T`, lower triangular), written
/// into `l`; returns the size of its dense leading block ([`dense_size`]).
/// `Err(index)` at the first pivot that is not positive, not finite, or at
/// most `n eps max_i H_ii` (a matrix singular to working precision: the
/// rounding of the elimination is of that order).
///
/// Left-looking by columns: column `c` of `L` is `h[c.., c]` less
/// `l[c.., k] l[c, k]` for `k = 0..c` in that order (the order of the
/// textbook's dot products, so the same roundings), on contiguous columns;
/// a term with `l[c, k] = 0` is skipped (it subtracts an exact zero). Past
/// the dense block `L` is `sqrt(H_cc)` on the diagonal and zero elsewhere,
/// which is what the elimination gives there (its terms are exact zeros).
pub(super) fn cholesky(h: &[f64], n: usize, l: &mut [f64]) -> Result<usize, (usize, f64)> {
    let scale = (0..n).fold(0.0f64, |a, i| a.max(h[i * n + i].abs()));
    let floor = n as f64 * f64::EPSILON * scale;
    let nd = dense_size(h, n);
    l.fill(0.0);
    for c in 0..n {
        let d = if c < nd {
            let (done, rest) = l.split_at_mut(c * n);
            let col = &mut rest[c..nd];
            col.copy_from_slice(&h[c * n + c..c * n + nd]);
            for k in 0..c {
                let lck = done[k * n + c];
                if lck == 0.0 {
                    continue;
                }
                for (v, &lrk) in col.iter_mut().zip(&done[k * n + c..k * n + nd]) {
                    *v -= lrk * lck;
                }
            }
            col[0]
        } else {
            h[c * n + c]
        };
        if !(d.is_finite() && d > floor) {
            return Err((c, d));
        }
        let d = d.sqrt();
        l[c * n + c] = d;
        if c < nd {
            for v in &mut l[c * n + c + 1..c * n + nd] {
                *v /= d;
            }
        }
    }
    Ok(nd)
}

/// `J = L^{-T}` (upper triangular) from the Cholesky factor `l` whose
/// leading `nd x nd` block is dense and the rest diagonal: column `c` of
/// `X = L^{-1}` by forward substitution, stored as row `c` of `J`. The
/// substitution runs by columns of `L` (`acc[r] += l[r, k] x_k`, `k`
/// ascending: the same sums in the same order as the dot products
/// `sum_k l[r, k] x_k`), skipping `x_k = 0` (exact zeros); past the dense
/// block `J` is `1 / L_cc` on the diagonal.
pub(super) fn inverse_transpose(l: &[f64], n: usize, nd: usize, j: &mut [f64], acc: &mut [f64]) {
    j.fill(0.0);
    for c in 0..n {
        if c >= nd {
            j[c * n + c] = 1.0 / l[c * n + c];
            continue;
        }
        acc[c..nd].fill(0.0);
        for k in c..nd {
            // X[k, c]; J[c, k] = X[k, c], at k * n + c
            let x = if k == c {
                1.0 / l[c * n + c]
            } else {
                -acc[k] / l[k * n + k]
            };
            j[k * n + c] = x;
            if x == 0.0 {
                continue;
            }
            for (a, &lrk) in acc[k + 1..nd].iter_mut().zip(&l[k * n + k + 1..k * n + nd]) {
                *a += lrk * x;
            }
        }
    }
}

/// The rotation `(c, s)` with `[c s; -s c] (a, b) = (hypot(a, b), 0)`.
pub(super) fn givens(a: f64, b: f64) -> (f64, f64, f64) {
    let h = a.hypot(b);
    if h > 0.0 {
        (a / h, b / h, h)
    } else {
        (1.0, 0.0, 0.0)
    }
}

/// Columns `c0` and `c0 + 1` of `J` (`n` rows) rotated: `J <- J G^T`, so
/// that `J^T v` is rotated by `G`.
pub(super) fn rotate_columns(j: &mut [f64], n: usize, c0: usize, c: f64, s: f64) {
    let (left, right) = j.split_at_mut((c0 + 1) * n);
    let a = &mut left[c0 * n..];
    let b = &mut right[..n];
    for (x, y) in a.iter_mut().zip(b.iter_mut()) {
        let (xv, yv) = (*x, *y);
        *x = c * xv + s * yv;
        *y = -s * xv + c * yv;
    }
}

/// Columns `c0` and `c0 + 1` of `J` exchanged with signs: the rotation
/// `(0, s)`, `s = +-1`.
fn swap_columns(j: &mut [f64], n: usize, c0: usize, s: f64) {
    let (left, right) = j.split_at_mut((c0 + 1) * n);
    let a = &mut left[c0 * n..];
    let b = &mut right[..n];
    for (x, y) in a.iter_mut().zip(b.iter_mut()) {
        let (xv, yv) = (*x, *y);
        *x = s * yv;
        *y = -s * xv;
    }
}

/// Adds the normal `v` whose `d = J^T v` is given to the factorisation of
/// `q` active rows: rotations zero `d[q+1..n]` from the bottom (columns of
/// `J` from `q` on, so `J_1` and `R` are unchanged), then `d[0..=q]` is the
/// new column `q` of `R`.
pub(super) fn add_column(j: &mut [f64], r: &mut [f64], d: &mut [f64], n: usize, q: usize) {
    for i in (q + 1..n).rev() {
        if d[i] == 0.0 {
            continue;
        }
        if d[i - 1] == 0.0 {
            // givens(0, b) = (0, sign b, |b|): the rotation is the exchange
            // x' = s y, y' = -s x, the same values without the products
            let s = d[i].signum();
            d[i - 1] = d[i].abs();
            d[i] = 0.0;
            swap_columns(j, n, i - 1, s);
            continue;
        }
        let (c, s, h) = givens(d[i - 1], d[i]);
        d[i - 1] = h;
        d[i] = 0.0;
        rotate_columns(j, n, i - 1, c, s);
    }
    r[q * n..q * n + q + 1].copy_from_slice(&d[..=q]);
}

/// Drops active column `k` of `q`: columns `k+1..q` of `R` move left, and
/// rotations on rows `c, c + 1` (and the same columns of `J`) bring the
/// Hessenberg part back to triangular.
pub(super) fn drop_column(j: &mut [f64], r: &mut [f64], n: usize, q: usize, k: usize) {
    for c in k..q - 1 {
        r.copy_within((c + 1) * n..(c + 1) * n + c + 2, c * n);
    }
    for v in &mut r[(q - 1) * n..q * n] {
        *v = 0.0;
    }
    for c in k..q - 1 {
        let (a, b) = (r[c * n + c], r[c * n + c + 1]);
        if b == 0.0 {
            continue;
        }
        let (cs, sn, h) = givens(a, b);
        r[c * n + c] = h;
        r[c * n + c + 1] = 0.0;
        for col in c + 1..q - 1 {
            let (x, y) = (r[col * n + c], r[col * n + c + 1]);
            r[col * n + c] = cs * x + sn * y;
            r[col * n + c + 1] = -sn * x + cs * y;
        }
        rotate_columns(j, n, c, cs, sn);
    }
}

/// `R_q y = v` (back substitution on the leading `q x q` block).
pub(super) fn solve_upper(r: &[f64], n: usize, q: usize, v: &[f64], y: &mut [f64]) {
    for i in (0..q).rev() {
        let mut t = v[i];
        for k in i + 1..q {
            t -= r[k * n + i] * y[k];
        }
        y[i] = t / r[i * n + i];
    }
}

/// `R_q^T y = v` (forward substitution).
pub(super) fn solve_upper_transpose(r: &[f64], n: usize, q: usize, v: &[f64], y: &mut [f64]) {
    for i in 0..q {
        let mut t = v[i];
        for k in 0..i {
            t -= r[i * n + k] * y[k];
        }
        y[i] = t / r[i * n + i];
    }
}
