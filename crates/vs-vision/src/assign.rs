//! The global assignment: the Hungarian algorithm (Kuhn-Munkres, in the
//! shortest-augmenting-path form with row and column potentials, O(n^2 m)),
//! on buffers sized once so that a frame allocates nothing.
//!
//! It solves `min sum_i c(i, sigma(i))` over injective maps `sigma` from the
//! `n` rows to the `m >= n` columns. The tests check it against
//! `pathfinding::kuhn_munkres_min` on random integer matrices.

use crate::error::{Result, VisionError};

/// The Hungarian algorithm's workspace for up to `max_rows x max_cols`.
#[derive(Clone, Debug)]
pub struct Hungarian {
    max_rows: usize,
    max_cols: usize,
    u: Vec<f64>,
    v: Vec<f64>,
    p: Vec<usize>,
    way: Vec<usize>,
    minv: Vec<f64>,
    used: Vec<bool>,
    assignment: Vec<usize>,
}

impl Hungarian {
    /// A workspace for at most `max_rows` rows and `max_cols` columns.
    pub fn new(max_rows: usize, max_cols: usize) -> Self {
        Self {
            max_rows,
            max_cols,
            u: vec![0.0; max_rows + 1],
            v: vec![0.0; max_cols + 1],
            p: vec![0; max_cols + 1],
            way: vec![0; max_cols + 1],
            minv: vec![0.0; max_cols + 1],
            used: vec![false; max_cols + 1],
            assignment: vec![0; max_rows],
        }
    }

    /// The minimum-cost assignment of `rows` rows to `cols >= rows` columns
    /// with costs `cost(i, j)` (finite): the column of each row. Returns the
    /// total cost too. Allocates nothing.
    pub fn solve(
        &mut self,
        rows: usize,
        cols: usize,
        cost: impl Fn(usize, usize) -> f64,
    ) -> Result<(f64, &[usize])> {
        if rows > self.max_rows || cols > self.max_cols || rows > cols {
            return Err(VisionError::InvalidParameter {
                what: "assignment size (rows <= cols, both within the workspace)",
                value: rows as f64,
            });
        }
        let n = rows;
        let m = cols;
        self.u[..=n].fill(0.0);
        self.v[..=m].fill(0.0);
        self.p[..=m].fill(0);
        self.way[..=m].fill(0);
        for i in 1..=n {
            self.p[0] = i;
            let mut j0 = 0usize;
            self.minv[..=m].fill(f64::INFINITY);
            self.used[..=m].fill(false);
            loop {
                self.used[j0] = true;
                let i0 = self.p[j0];
                let mut delta = f64::INFINITY;
                let mut j1 = 0usize;
                for j in 1..=m {
                    if !self.used[j] {
                        let c = cost(i0 - 1, j - 1);
                        if !c.is_finite() {
                            return Err(VisionError::InvalidParameter {
                                what: "assignment cost (not finite)",
                                value: c,
                            });
                        }
                        let cur = c - self.u[i0] - self.v[j];
                        if cur < self.minv[j] {
                            self.minv[j] = cur;
                            self.way[j] = j0;
                        }
                        if self.minv[j] < delta {
                            delta = self.minv[j];
                            j1 = j;
                        }
                    }
                }
                for j in 0..=m {
                    if self.used[j] {
                        self.u[self.p[j]] += delta;
                        self.v[j] -= delta;
                    } else {
                        self.minv[j] -= delta;
                    }
                }
                j0 = j1;
                if self.p[j0] == 0 {
                    break;
                }
            }
            loop {
                let j1 = self.way[j0];
                self.p[j0] = self.p[j1];
                j0 = j1;
                if j0 == 0 {
                    break;
                }
            }
        }
        let mut total = 0.0;
        for j in 1..=m {
            if self.p[j] != 0 {
                self.assignment[self.p[j] - 1] = j - 1;
                total += cost(self.p[j] - 1, j - 1);
            }
        }
        Ok((total, &self.assignment[..n]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathfinding::prelude::{Matrix, kuhn_munkres_min};
    use proptest::prelude::*;

    proptest! {
        /// Same optimum as pathfinding's Kuhn-Munkres, and a valid injective map.
        #[test]
        fn matches_pathfinding(n in 1usize..7, extra in 0usize..5, seed in any::<u64>()) {
            let m = n + extra;
            let mut state = seed | 1;
            let mut next = || { state ^= state << 13; state ^= state >> 7; state ^= state << 17; (state % 1000) as i64 };
            let rows: Vec<Vec<i64>> = (0..n).map(|_| (0..m).map(|_| next()).collect()).collect();
            let matrix = Matrix::from_rows(rows.clone()).unwrap();
            let (best, _) = kuhn_munkres_min(&matrix);
            let mut h = Hungarian::new(8, 12);
            let (total, a) = h.solve(n, m, |i, j| rows[i][j] as f64).unwrap();
            // integer costs below 1e4 in f64: the sums are exact
            prop_assert!((total - best as f64).abs() < 1e-9, "{total} vs {best}");
            let mut seen = [false; 12];
            for &j in a { prop_assert!(!seen[j]); seen[j] = true; }
            let recomputed: f64 = a.iter().enumerate().map(|(i, &j)| rows[i][j] as f64).sum();
            prop_assert!((recomputed - total).abs() < 1e-9);
        }
    }

    #[test]
    fn bad_sizes_and_costs() {
        let mut h = Hungarian::new(2, 3);
        assert!(h.solve(3, 3, |_, _| 0.0).is_err(), "too many rows");
        assert!(h.solve(2, 1, |_, _| 0.0).is_err(), "rows > cols");
        assert!(h.solve(1, 2, |_, _| f64::NAN).is_err(), "NaN cost");
    }
}
