//! Moore-Penrose pseudo-inverses by SVD, with an explicit relative threshold.
//!
//! A singular value `sigma_i` is kept when `sigma_i > rcond * sigma_max`; the
//! number kept is the numerical rank, returned with the inverse. The default
//! `rcond` is [`DEFAULT_RCOND`] = 1e-6, ViSP's `vpMatrix::pseudoInverse` default,
//! so that inverses agree with ViSP's.
//!
//! Two implementations:
//! - [`pinv_8x6`]: the 4-point case on faer's SVD with its factors and scratch
//!   on the stack (no allocation);
//! - [`PinvWorkspace`]: any `m x n`, on faer's SVD with its scratch memory sized
//!   once, so that [`PinvWorkspace::compute`] allocates nothing.

use crate::error::{GeomError, Result, check_finite};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::svd::{self, ComputeSvdVectors};
use faer::{Mat, MatMut, MatRef, Par};
use nalgebra::{DMatrix, SMatrix};

/// Default relative threshold on singular values (ViSP's default).
pub const DEFAULT_RCOND: f64 = 1e-6;

/// Bytes of stack scratch [`pinv_8x6`] gives faer's SVD (with room for its
/// alignment); a test checks faer asks for no more, else the call would fall
/// back to a heap buffer (still correct, but allocating).
const PINV_8X6_SCRATCH: usize = 16 * 1024;

/// Pseudo-inverse of an `8 x 6` matrix (4 points) on faer's SVD, with the
/// factors and the scratch memory on the stack (no allocation).
///
/// Returns `(A^+, rank)`. Non-finite input is an error.
///
/// nalgebra's SVD (used here before) is not: with `eps = f64::EPSILON` it
/// returns, for some rank-deficient 8 x 6 interaction matrices (4 coincident
/// points, two coincident pairs), factors with `|U S V^T - A|` up to 0.3; the
/// tests keep such matrices and check the four Penrose identities on ranks 1
/// to 6.
///
/// ```
/// use nalgebra::SMatrix;
/// let a = SMatrix::<f64, 8, 6>::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 + if i == j { 4.0 } else { 0.0 });
/// let (p, rank) = vs_geom::pinv_8x6(&a, vs_geom::DEFAULT_RCOND).unwrap();
/// assert_eq!(rank, 6);
/// assert!((p * a - SMatrix::<f64, 6, 6>::identity()).norm() < 1e-12);
/// ```
pub fn pinv_8x6(a: &SMatrix<f64, 8, 6>, rcond: f64) -> Result<(SMatrix<f64, 6, 8>, usize)> {
    check_finite("matrix to invert", a.as_slice())?;
    let mut u = [0.0_f64; 8 * 6];
    let mut v = [0.0_f64; 6 * 6];
    let mut s = [0.0_f64; 6];
    let req = svd::svd_scratch::<f64>(
        8,
        6,
        ComputeSvdVectors::Thin,
        ComputeSvdVectors::Thin,
        Par::Seq,
        Default::default(),
    );
    let mut buf = [core::mem::MaybeUninit::<u8>::uninit(); PINV_8X6_SCRATCH];
    let mut heap;
    let stack = if req.unaligned_bytes_required() <= PINV_8X6_SCRATCH {
        MemStack::new(&mut buf)
    } else {
        heap = MemBuffer::new(req);
        MemStack::new(&mut heap)
    };
    // nalgebra and faer are both column-major
    svd::svd(
        MatRef::from_column_major_slice(a.as_slice(), 8, 6),
        faer::diag::DiagMut::from_slice_mut(&mut s),
        Some(MatMut::from_column_major_slice_mut(&mut u, 8, 6)),
        Some(MatMut::from_column_major_slice_mut(&mut v, 6, 6)),
        Par::Seq,
        stack,
        Default::default(),
    )
    .map_err(|_| GeomError::SvdNoConvergence)?;
    let smax = s.iter().fold(0.0_f64, |m, &x| m.max(x));
    let mut out = SMatrix::<f64, 6, 8>::zeros();
    let mut rank = 0;
    for k in 0..6 {
        if s[k] > rcond * smax && s[k] > 0.0 {
            rank += 1;
            let inv = 1.0 / s[k];
            // A^+ += v_k (1/s_k) u_k^T
            for i in 0..8 {
                let ui = u[k * 8 + i] * inv;
                for j in 0..6 {
                    out[(j, i)] += v[k * 6 + j] * ui;
                }
            }
        }
    }
    Ok((out, rank))
}

/// Reusable workspace for the pseudo-inverse of `m x n` matrices on faer's SVD.
///
/// Everything is sized in [`Self::new`]; [`Self::compute`] does no allocation.
///
/// ```
/// use nalgebra::DMatrix;
/// use vs_geom::PinvWorkspace;
/// let a = DMatrix::from_fn(10, 6, |i, j| ((i + 2 * j) % 7) as f64 + if i == j { 3.0 } else { 0.0 });
/// let mut ws = PinvWorkspace::new(10, 6);
/// let mut a_pinv = DMatrix::zeros(6, 10);
/// let rank = ws.compute(&a, vs_geom::DEFAULT_RCOND, &mut a_pinv).unwrap();
/// assert_eq!(rank, 6);
/// assert!((&a_pinv * &a - DMatrix::<f64>::identity(6, 6)).norm() < 1e-12);
/// ```
pub struct PinvWorkspace {
    nrows: usize,
    ncols: usize,
    u: Mat<f64>,
    v: Mat<f64>,
    s: faer::diag::Diag<f64>,
    mem: MemBuffer,
}

impl core::fmt::Debug for PinvWorkspace {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("PinvWorkspace")
            .field("nrows", &self.nrows)
            .field("ncols", &self.ncols)
            .finish_non_exhaustive()
    }
}

impl PinvWorkspace {
    /// A workspace for `nrows x ncols` matrices.
    pub fn new(nrows: usize, ncols: usize) -> Self {
        let k = nrows.min(ncols);
        let req = svd::svd_scratch::<f64>(
            nrows,
            ncols,
            ComputeSvdVectors::Thin,
            ComputeSvdVectors::Thin,
            Par::Seq,
            Default::default(),
        );
        Self {
            nrows,
            ncols,
            u: Mat::zeros(nrows, k),
            v: Mat::zeros(ncols, k),
            s: faer::diag::Diag::zeros(k),
            mem: MemBuffer::new(req),
        }
    }

    /// Matrix shape this workspace was sized for.
    pub fn shape(&self) -> (usize, usize) {
        (self.nrows, self.ncols)
    }

    /// Writes `A^+` (`ncols x nrows`) into `out` and returns the numerical rank
    /// (singular values above `rcond * sigma_max`). No allocation.
    pub fn compute(
        &mut self,
        a: &DMatrix<f64>,
        rcond: f64,
        out: &mut DMatrix<f64>,
    ) -> Result<usize> {
        let (m, n) = (self.nrows, self.ncols);
        if a.shape() != (m, n) {
            return Err(GeomError::DimensionMismatch {
                what: "matrix rows (pseudo-inverse workspace)",
                expected: m * n,
                got: a.nrows() * a.ncols(),
            });
        }
        if out.shape() != (n, m) {
            return Err(GeomError::DimensionMismatch {
                what: "pseudo-inverse output",
                expected: n * m,
                got: out.nrows() * out.ncols(),
            });
        }
        check_finite("matrix to invert", a.as_slice())?;
        let a_ref = MatRef::from_column_major_slice(a.as_slice(), m, n);
        let stack = MemStack::new(&mut self.mem);
        svd::svd(
            a_ref,
            self.s.as_mut(),
            Some(self.u.as_mut()),
            Some(self.v.as_mut()),
            Par::Seq,
            stack,
            Default::default(),
        )
        .map_err(|_| GeomError::SvdNoConvergence)?;
        let k = m.min(n);
        let s = self.s.column_vector();
        let mut smax = 0.0_f64;
        for i in 0..k {
            smax = smax.max(s[i]);
        }
        out.fill(0.0);
        let mut rank = 0;
        for kk in 0..k {
            let sk = s[kk];
            if !(sk > rcond * smax && sk > 0.0) {
                continue;
            }
            rank += 1;
            let inv = 1.0 / sk;
            for i in 0..m {
                let ui = self.u[(i, kk)] * inv;
                for j in 0..n {
                    out[(j, i)] += self.v[(j, kk)] * ui;
                }
            }
        }
        Ok(rank)
    }
}

/// Allocating convenience: `(A^+, rank)` for any matrix (faer SVD).
pub fn pinv(a: &DMatrix<f64>, rcond: f64) -> Result<(DMatrix<f64>, usize)> {
    let mut ws = PinvWorkspace::new(a.nrows(), a.ncols());
    let mut out = DMatrix::zeros(a.ncols(), a.nrows());
    let rank = ws.compute(a, rcond, &mut out)?;
    Ok((out, rank))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A random m x 6 matrix of a given rank: product of m x r and r x 6 factors.
    fn rank_r(m: usize, r: usize, seed: &[f64]) -> DMatrix<f64> {
        let a = DMatrix::from_fn(m, r, |i, j| {
            seed[(i * 5 + j * 3) % seed.len()] + (i as f64 * 0.37 + j as f64).sin()
        });
        let b = DMatrix::from_fn(r, 6, |i, j| {
            seed[(i * 2 + j * 7 + 1) % seed.len()] - (j as f64 * 0.61 + i as f64).cos()
        });
        a * b
    }

    /// The four Moore-Penrose identities, with a tolerance of 1e-9 relative to
    /// |A||A^+|: rank-deficient inverses amplify rounding by the conditioning of
    /// the kept part (here below ~1e4).
    fn check_penrose(a: &DMatrix<f64>, p: &DMatrix<f64>) -> std::result::Result<(), TestCaseError> {
        let scale = (a.norm() * p.norm()).max(1.0);
        let tol = 1e-9 * scale * scale;
        prop_assert!((a * p * a - a).norm() < tol * a.norm().max(1.0));
        prop_assert!((p * a * p - p).norm() < tol * p.norm().max(1.0));
        let ap = a * p;
        let pa = p * a;
        prop_assert!((&ap - ap.transpose()).norm() < tol);
        prop_assert!((&pa - pa.transpose()).norm() < tol);
        Ok(())
    }

    proptest! {
        #[test]
        fn penrose_full_rank_5_and_3(seed in prop::collection::vec(-1.0..1.0f64, 16), m in 6usize..20) {
            for r in [6usize, 5, 3] {
                let a = rank_r(m, r, &seed);
                let (p, rank) = pinv(&a, DEFAULT_RCOND).expect("finite");
                // A random product of rank-r factors has rank r unless the draw is
                // degenerate; skip those draws.
                prop_assume!(rank == r);
                check_penrose(&a, &p)?;
            }
        }

        /// The fixed 8 x 6 path agrees with faer's.
        #[test]
        fn fixed_matches_dynamic(seed in prop::collection::vec(-1.0..1.0f64, 16)) {
            let a = rank_r(8, 6, &seed);
            let a8 = SMatrix::<f64, 8, 6>::from_iterator(a.iter().copied());
            let (p8, r8) = pinv_8x6(&a8, DEFAULT_RCOND).expect("finite");
            let (p, r) = pinv(&a, DEFAULT_RCOND).expect("finite");
            prop_assert_eq!(r8, r);
            let scale = p.norm().max(1.0);
            prop_assert!((DMatrix::from_iterator(6, 8, p8.iter().copied()) - p).norm() < 1e-9 * scale * scale);
        }
    }

    /// The interaction matrix (3) of 4 points, stacked.
    fn four_points(p: [[f64; 3]; 4]) -> SMatrix<f64, 8, 6> {
        let mut a = SMatrix::<f64, 8, 6>::zeros();
        for (k, p) in p.iter().enumerate() {
            let s = crate::ImagePoint::new(p[0] / p[2], p[1] / p[2]);
            let l = crate::point_interaction(&s, p[2]);
            a.fixed_view_mut::<2, 6>(2 * k, 0).copy_from(&l);
        }
        a
    }

    fn to_dyn<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>) -> DMatrix<f64> {
        DMatrix::from_iterator(R, C, a.iter().copied())
    }

    /// 4-point matrices of every rank a 4-point task meets: 4 coincident points
    /// (rank 2), two coincident pairs (rank 4), 4 collinear points (rank 5),
    /// 4 points in general position (rank 6), and their translation columns
    /// only (rank 3: a translation-only task). `d` is the direction along
    /// which the points are spread.
    fn four_point_cases(
        p0: [f64; 3],
        d: [f64; 3],
        t: [f64; 4],
    ) -> Vec<(SMatrix<f64, 8, 6>, usize)> {
        let at = |t: f64| [p0[0] + t * d[0], p0[1] + t * d[1], p0[2] + t * d[2]];
        let coincident = four_points([at(0.0); 4]);
        let pairs = four_points([at(0.0), at(0.0), at(0.1), at(0.1)]);
        let collinear = four_points([at(t[0]), at(t[1]), at(t[2]), at(t[3])]);
        let general = four_points([
            at(0.0),
            [p0[0] + 0.1, p0[1], p0[2]],
            [p0[0], p0[1] + 0.1, p0[2] + 0.05],
            [p0[0] + 0.1, p0[1] + 0.1, p0[2] - 0.05],
        ]);
        let mut translation = general;
        translation.fixed_columns_mut::<3>(3).fill(0.0);
        vec![
            (coincident, 2),
            (pairs, 4),
            (collinear, 5),
            (general, 6),
            (translation, 3),
        ]
    }

    /// The four Penrose identities of `pinv_8x6` on one matrix of known rank,
    /// with the tolerance of [`check_penrose`].
    fn check_fixed(a: &SMatrix<f64, 8, 6>, rank: usize) -> std::result::Result<(), TestCaseError> {
        let (p, r) = pinv_8x6(a, DEFAULT_RCOND).expect("finite");
        prop_assert_eq!(r, rank, "rank of {:?}", a.as_slice());
        check_penrose(&to_dyn(a), &to_dyn(&p))
    }

    /// Matrices on which nalgebra's SVD with `eps = f64::EPSILON` (the former
    /// implementation) returned `|U S V^T - A|` of 0.30, 0.24 (4 coincident
    /// points, rank 2) and 0.061 (two coincident pairs, rank 4), and
    /// `|A A^+ A - A|` of the same order: found by a search over 200,000
    /// random 4-point configurations.
    #[test]
    fn former_svd_failures_satisfy_penrose() {
        let cases = [
            (
                [0.006280568246088625, 0.2274720001000906, 1.0954119827797808],
                [0.0; 3],
            ),
            (
                [
                    0.28119563488300187,
                    -0.004190300020511106,
                    1.341402819338374,
                ],
                [0.0; 3],
            ),
            (
                [0.05116211000131763, 0.18873725714662556, 1.1559546344167477],
                [0.6100219742511899, -0.1771437551439934, -0.1550268667922461],
            ),
        ];
        for (p0, d) in cases {
            let coincident = four_points([p0; 4]);
            check_fixed(&coincident, 2).unwrap();
            let at = |t: f64| [p0[0] + t * d[0], p0[1] + t * d[1], p0[2] + t * d[2]];
            if d != [0.0; 3] {
                check_fixed(&four_points([at(0.0), at(0.0), at(0.1), at(0.1)]), 4).unwrap();
            }
        }
    }

    /// faer asks for no more scratch than the stack buffer holds, so
    /// `pinv_8x6` never takes its heap fall-back.
    #[test]
    fn scratch_fits_on_the_stack() {
        let req = svd::svd_scratch::<f64>(
            8,
            6,
            ComputeSvdVectors::Thin,
            ComputeSvdVectors::Thin,
            Par::Seq,
            Default::default(),
        );
        assert!(
            req.unaligned_bytes_required() <= PINV_8X6_SCRATCH,
            "{req:?}"
        );
    }

    proptest! {
        /// Ranks 1 to 6 from random factors `B C` (8 x r times r x 6).
        #[test]
        fn penrose_8x6_ranks_1_to_6(seed in prop::collection::vec(-1.0..1.0f64, 16)) {
            for r in 1..=6usize {
                let a = rank_r(8, r, &seed);
                let a8 = SMatrix::<f64, 8, 6>::from_iterator(a.iter().copied());
                let (p, rank) = pinv_8x6(&a8, DEFAULT_RCOND).expect("finite");
                // a degenerate draw can have a lower rank; skip it
                prop_assume!(rank == r);
                check_penrose(&a, &to_dyn(&p))?;
            }
        }

        /// 4-point interaction matrices of ranks 2 to 6 (coincident, paired,
        /// collinear, general points, translation only), at random positions in
        /// front of the camera.
        #[test]
        fn penrose_8x6_four_points(
            p0 in prop::array::uniform3(-0.3..0.3f64),
            z in 0.5..2.0f64,
            d in prop::array::uniform3(-1.0..1.0f64),
            t in prop::array::uniform4(-0.2..0.2f64),
        ) {
            let d_norm = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            prop_assume!(d_norm > 0.2);
            // distinct collinear points, none crossing the camera plane
            prop_assume!((0..4).all(|i| (0..i).all(|j| (t[i] - t[j]).abs() > 0.02)));
            let d = [d[0], d[1], d[2] * 0.5];
            for (a, rank) in four_point_cases([p0[0], p0[1], z], d, t) {
                check_fixed(&a, rank)?;
            }
        }
    }

    #[test]
    fn rank_deficient_fixed() {
        let seed: Vec<f64> = (0..16).map(|i| (i as f64 * 1.3).sin()).collect();
        let a = rank_r(8, 3, &seed);
        let a8 = SMatrix::<f64, 8, 6>::from_iterator(a.iter().copied());
        let (_, r) = pinv_8x6(&a8, DEFAULT_RCOND).expect("finite");
        assert_eq!(r, 3);
    }

    #[test]
    fn nan_and_shape_are_errors() {
        let mut a = DMatrix::<f64>::identity(8, 6);
        a[(3, 2)] = f64::NAN;
        assert!(matches!(
            pinv(&a, DEFAULT_RCOND),
            Err(GeomError::NonFinite { .. })
        ));
        let mut ws = PinvWorkspace::new(8, 6);
        let mut out = DMatrix::zeros(6, 8);
        assert!(
            ws.compute(&DMatrix::identity(6, 6), DEFAULT_RCOND, &mut out)
                .is_err()
        );
        let zero = DMatrix::<f64>::zeros(8, 6);
        assert_eq!(
            ws.compute(&zero, DEFAULT_RCOND, &mut out).expect("finite"),
            0
        );
        assert!(out.norm() < 1e-300);
    }

    /// A wide matrix (fewer rows than columns: 2 points) works too.
    #[test]
    fn wide_matrix() {
        let a = DMatrix::from_fn(4, 6, |i, j| {
            ((i * 3 + j) % 5) as f64 + if i == j { 2.0 } else { 0.0 }
        });
        let (p, r) = pinv(&a, DEFAULT_RCOND).expect("finite");
        assert_eq!(r, 4);
        assert!((&a * &p - DMatrix::<f64>::identity(4, 4)).norm() < 1e-12);
    }
}
