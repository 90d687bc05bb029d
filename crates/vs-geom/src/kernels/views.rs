//! Typed borrowed views of structure-of-arrays data: K arrays of one length.

use crate::error::{GeomError, Result};
use pulp::Simd;

/// The name of array `k` of a view in a length error.
fn column_name(k: usize) -> &'static str {
    const NAMES: [&str; 8] = [
        "view array 0 (x)",
        "view array 1 (y)",
        "view array 2 (z)",
        "view array 3",
        "view array 4",
        "view array 5",
        "view array 6",
        "view array 7",
    ];
    NAMES.get(k).copied().unwrap_or("view array")
}

/// The first array whose length differs from the first one's.
#[cold]
fn mismatch(n: usize, lengths: impl Iterator<Item = usize>) -> GeomError {
    let (k, got) = lengths
        .enumerate()
        .find(|&(_, len)| len != n)
        .unwrap_or((0, n));
    GeomError::DimensionMismatch {
        what: column_name(k),
        expected: n,
        got,
    }
}

/// K arrays of one length N, borrowed: for N points, array `k` holds
/// coordinate `k` of every point (for example `x`, `y` and `Z` of N
/// features, or the object points `oX`, `oY`, `oZ`). The length is checked
/// once, when the view is made; copying the view copies K references.
///
/// ```
/// use vs_geom::kernels::Xyz;
/// let (x, y, z) = ([0.1, -0.1], [0.0, 0.05], [1.0, 1.2]);
/// let f = Xyz::new([&x, &y, &z])?;
/// assert_eq!((f.len(), f.y()[1], f.xy().x()[0]), (2, 0.05, 0.1));
/// assert!(Xyz::new([&x, &y[..1], &z]).is_err());
/// assert_eq!(Xyz::truncated([&x, &y[..1], &z]).len(), 1);
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Columns<'a, const K: usize> {
    cols: [&'a [f64]; K],
}

/// Two arrays of one length: the `x_i`, `y_i` of N points.
pub type Xy<'a> = Columns<'a, 2>;
/// Three arrays of one length: the `x_i`, `y_i`, `z_i` of N points.
pub type Xyz<'a> = Columns<'a, 3>;

impl<'a, const K: usize> Columns<'a, K> {
    /// The view of K arrays of one length (`DimensionMismatch` naming the
    /// first array whose length differs from the first one's).
    #[inline]
    pub fn new(cols: [&'a [f64]; K]) -> Result<Self> {
        let n = cols.first().map_or(0, |c| c.len());
        if cols.iter().all(|c| c.len() == n) {
            Ok(Self { cols })
        } else {
            Err(mismatch(n, cols.iter().map(|c| c.len())))
        }
    }

    /// The view of the first `min` of the K lengths entries of each array
    /// (for owners whose arrays have one length by construction: nothing to
    /// check, nothing to fail).
    #[inline]
    pub fn truncated(cols: [&'a [f64]; K]) -> Self {
        let n = cols.iter().map(|c| c.len()).min().unwrap_or(0);
        Self {
            cols: cols.map(|c| &c[..n]),
        }
    }

    /// Number of points N.
    #[inline]
    pub fn len(&self) -> usize {
        self.cols.first().map_or(0, |c| c.len())
    }

    /// True for N = 0.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The K arrays.
    #[inline]
    pub fn arrays(&self) -> [&'a [f64]; K] {
        self.cols
    }

    /// For a kernel over `S`: the lane groups of each array and the tail of
    /// `N mod lanes` values (every array splits at the same index).
    #[inline(always)]
    pub fn split_lanes<S: Simd>(&self) -> ([&'a [S::f64s]; K], [&'a [f64]; K]) {
        let parts = self.cols.map(|c| S::as_simd_f64s(c));
        (parts.map(|p| p.0), parts.map(|p| p.1))
    }
}

impl<'a> Columns<'a, 2> {
    /// The `x_i`.
    #[inline]
    pub fn x(&self) -> &'a [f64] {
        self.cols[0]
    }

    /// The `y_i`.
    #[inline]
    pub fn y(&self) -> &'a [f64] {
        self.cols[1]
    }
}

impl<'a> Columns<'a, 3> {
    /// The `x_i`.
    #[inline]
    pub fn x(&self) -> &'a [f64] {
        self.cols[0]
    }

    /// The `y_i`.
    #[inline]
    pub fn y(&self) -> &'a [f64] {
        self.cols[1]
    }

    /// The `z_i`.
    #[inline]
    pub fn z(&self) -> &'a [f64] {
        self.cols[2]
    }

    /// The view of the `x_i`, `y_i` only.
    #[inline]
    pub fn xy(&self) -> Xy<'a> {
        Columns {
            cols: [self.cols[0], self.cols[1]],
        }
    }
}

/// K mutable arrays of one length N: the outputs of a kernel, in the layout
/// of [`Columns`].
///
/// ```
/// use vs_geom::kernels::XyzMut;
/// let (mut x, mut y, mut z) = ([0.0; 2], [0.0; 2], [0.0; 2]);
/// let mut out = XyzMut::new([&mut x, &mut y, &mut z])?;
/// out.arrays_mut()[2][1] = 1.5;
/// assert_eq!((out.len(), out.view().z()[1]), (2, 1.5));
/// # Ok::<(), vs_geom::GeomError>(())
/// ```
#[derive(Debug, PartialEq)]
pub struct ColumnsMut<'a, const K: usize> {
    cols: [&'a mut [f64]; K],
}

/// Two mutable arrays of one length.
pub type XyMut<'a> = ColumnsMut<'a, 2>;
/// Three mutable arrays of one length.
pub type XyzMut<'a> = ColumnsMut<'a, 3>;

impl<'a, const K: usize> ColumnsMut<'a, K> {
    /// The view of K arrays of one length (`DimensionMismatch` naming the
    /// first array whose length differs from the first one's).
    #[inline]
    pub fn new(cols: [&'a mut [f64]; K]) -> Result<Self> {
        let n = cols.first().map_or(0, |c| c.len());
        if cols.iter().all(|c| c.len() == n) {
            Ok(Self { cols })
        } else {
            Err(mismatch(n, cols.iter().map(|c| c.len())))
        }
    }

    /// The view of the first `min` of the K lengths entries of each array.
    #[inline]
    pub fn truncated(cols: [&'a mut [f64]; K]) -> Self {
        let n = cols.iter().map(|c| c.len()).min().unwrap_or(0);
        Self {
            cols: cols.map(|c| &mut c[..n]),
        }
    }

    /// Number of points N.
    #[inline]
    pub fn len(&self) -> usize {
        self.cols.first().map_or(0, |c| c.len())
    }

    /// True for N = 0.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The K arrays, mutable.
    #[inline]
    pub fn arrays_mut(&mut self) -> [&mut [f64]; K] {
        self.cols.each_mut().map(|c| &mut **c)
    }

    /// The K arrays, with the view's lifetime.
    #[inline]
    pub fn into_arrays(self) -> [&'a mut [f64]; K] {
        self.cols
    }

    /// A shorter-lived view of the same arrays.
    #[inline]
    pub fn reborrow(&mut self) -> ColumnsMut<'_, K> {
        ColumnsMut {
            cols: self.arrays_mut(),
        }
    }

    /// The arrays, read-only.
    #[inline]
    pub fn view(&self) -> Columns<'_, K> {
        Columns {
            cols: self.cols.each_ref().map(|c| &**c),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_are_checked_and_named() {
        let (a, b) = ([0.0; 3], [0.0; 2]);
        let e = Columns::new([&a, &a, &b]).unwrap_err();
        assert!(
            matches!(
                e,
                GeomError::DimensionMismatch {
                    what: "view array 2 (z)",
                    expected: 3,
                    got: 2
                }
            ),
            "{e}"
        );
        let (mut c, mut d) = ([0.0; 3], [0.0; 4]);
        assert!(ColumnsMut::new([&mut c, &mut d]).is_err());
        assert_eq!(ColumnsMut::truncated([&mut c, &mut d]).len(), 3);
        let empty: Columns<'_, 0> = Columns::new([]).expect("no arrays");
        assert!(empty.is_empty());
    }

    #[test]
    fn lanes_split_every_array_at_one_index() {
        let x: Vec<f64> = (0..11).map(f64::from).collect();
        let v = Xy::new([&x, &x]).expect("one length");
        let (heads, tails) = v.split_lanes::<pulp::Scalar>();
        assert_eq!((heads[0].len(), tails[1].len()), (11, 0));
        #[cfg(target_arch = "x86_64")]
        {
            let (heads, tails) = v.split_lanes::<pulp::x86::V3>();
            assert_eq!((heads[1].len(), tails[0].len(), tails[0][2]), (2, 3, 10.0));
        }
    }
}
