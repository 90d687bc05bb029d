//! Eq (3) over points: the per-point terms of the Euler step (4)(5) of
//! features and depths under a camera twist, for the consumers' own loops
//! (vs-predict's image prediction runs the loop and tests it against the
//! interaction matrices).

use super::pulp::Simd;

/// One lane group of the Euler step (4)(5), written out,
///
/// `dx = (x vz - vx) / Z + xy wx - (1 + x^2) wy + y wz`,
/// `dy = (y vz - vy) / Z + (1 + y^2) wx - xy wy - x wz`,
/// `dZ = -vz + Z (x wy - y wx)`
///
/// (rows of eqs (3) and (7) times `tau v`); returns `(x + dx, y + dy, Z + dZ)`.
#[inline(always)]
pub fn euler_terms<S: Simd>(simd: S, tv: &[S::f64s; 6], [x, y, z]: [S::f64s; 3]) -> [S::f64s; 3] {
    let fma = |p: S::f64s, q: S::f64s, r: S::f64s| simd.mul_add_e_f64s(p, q, r);
    let one = simd.splat_f64s(1.0);
    let [vx, vy, vz, wx, wy, wz] = *tv;
    let iz = simd.div_f64s(one, z);
    let xy = simd.mul_f64s(x, y);
    let dx = fma(
        simd.sub_f64s(simd.mul_f64s(x, vz), vx),
        iz,
        fma(
            xy,
            wx,
            fma(y, wz, simd.neg_f64s(simd.mul_f64s(fma(x, x, one), wy))),
        ),
    );
    let dy = fma(
        simd.sub_f64s(simd.mul_f64s(y, vz), vy),
        iz,
        fma(
            fma(y, y, one),
            wx,
            simd.neg_f64s(fma(xy, wy, simd.mul_f64s(x, wz))),
        ),
    );
    let dz = fma(
        z,
        simd.sub_f64s(simd.mul_f64s(x, wy), simd.mul_f64s(y, wx)),
        simd.neg_f64s(vz),
    );
    [
        simd.add_f64s(x, dx),
        simd.add_f64s(y, dy),
        simd.add_f64s(z, dz),
    ]
}
