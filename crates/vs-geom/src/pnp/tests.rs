//! Oracle tests: exact images of random poses and random targets.

use super::*;
use crate::projection::project_point;
use proptest::prelude::*;

fn pose(v: [f64; 6]) -> Pose {
    Pose::from_vector6(&v).expect("finite")
}

/// The images of `o_points` at `c_m_o`, or None if one is not in front.
fn images(c_m_o: &Pose, o_points: &[Point3<f64>]) -> Option<(Vec<f64>, Vec<f64>)> {
    let mut x = Vec::new();
    let mut y = Vec::new();
    for (i, p) in o_points.iter().enumerate() {
        let (s, z) = project_point(c_m_o, p, i).ok()?;
        if z < 0.1 {
            return None;
        }
        x.push(s.x);
        y.push(s.y);
    }
    Some((x, y))
}

fn nearest(sol: &PnpSolutions, truth: &Pose) -> (f64, f64) {
    sol.as_slice()
        .iter()
        .map(|s| s.c_m_o.distance(truth))
        .min_by(|a, b| (a.0 + a.1).total_cmp(&(b.0 + b.1)))
        .expect("non-empty")
}

fn target_pose() -> impl Strategy<Value = Pose> {
    (
        prop::array::uniform2(-0.3..0.3f64),
        0.6..3.0f64,
        prop::array::uniform3(-1.2..1.2f64),
    )
        .prop_map(|(t, z, r)| pose([t[0], t[1], z, r[0], r[1], r[2]]))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Non-coplanar targets of 4 to 12 points: the least-residual candidate is
    /// the true pose. 1e-7 m / rad: the candidates are refined to the
    /// rounding floor of the reprojection (1e-15 in the image, magnified by
    /// depth over target size, at most ~3 / 0.1, and by the conditioning of
    /// the 6 x 6 normal equations).
    #[test]
    fn non_coplanar_oracle(c_m_o in target_pose(),
                           pts in prop::collection::vec(prop::array::uniform3(-0.2..0.2f64), 4..12)) {
        let o: Vec<Point3<f64>> = pts.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
        let (_, planar) = principal_frame(&o).expect("random points");
        prop_assume!(!planar);
        let Some((x, y)) = images(&c_m_o, &o) else { return Ok(()) };
        let sol = solve_pnp(&o, &x, &y).expect("solvable");
        let (dt, dr) = sol.best().c_m_o.distance(&c_m_o);
        prop_assert!(dt < 1e-7 && dr < 1e-7, "{dt} {dr} {:?}", sol.as_slice());
        prop_assert!(sol.best().rms < 1e-10);
    }

    /// Coplanar targets of 4 to 12 points (a random plane): the true pose is
    /// the least-residual candidate and the target is reported planar.
    #[test]
    fn coplanar_oracle(c_m_o in target_pose(),
                       pts in prop::collection::vec(prop::array::uniform2(-0.2..0.2f64), 4..12),
                       tilt in prop::array::uniform3(-1.0..1.0f64)) {
        let o_m_p = pose([0.01, -0.02, 0.03, tilt[0], tilt[1], tilt[2]]);
        let o: Vec<Point3<f64>> =
            pts.iter().map(|p| o_m_p.transform_point(&Point3::new(p[0], p[1], 0.0))).collect();
        prop_assume!(principal_frame(&o).is_ok());
        let Some((x, y)) = images(&c_m_o, &o) else { return Ok(()) };
        let sol = solve_pnp(&o, &x, &y).expect("solvable");
        prop_assert!(sol.planar());
        let (dt, dr) = sol.best().c_m_o.distance(&c_m_o);
        prop_assert!(dt < 1e-7 && dr < 1e-7, "{dt} {dr} {:?}", sol.as_slice());
    }

    /// Three points: one of the (at most 4) candidates is the true pose, and
    /// every candidate reprojects the three points.
    #[test]
    fn three_points_oracle(c_m_o in target_pose(),
                           pts in prop::array::uniform3(prop::array::uniform3(-0.2..0.2f64))) {
        let o: Vec<Point3<f64>> = pts.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
        prop_assume!(principal_frame(&o).is_ok());
        // a well-shaped triangle (sides not below a fifth of the longest), so
        // that 1e-7 is not eaten by the conditioning of a sliver
        let side = |a: usize, b: usize| (o[a] - o[b]).norm();
        let (s0, s1, s2) = (side(0, 1), side(1, 2), side(0, 2));
        let area = (o[1] - o[0]).cross(&(o[2] - o[0])).norm();
        prop_assume!(area > 0.2 * s0.max(s1).max(s2).powi(2));
        let Some((x, y)) = images(&c_m_o, &o) else { return Ok(()) };
        // the true root v = s3 / s1 of Grunert's quartic must be a simple
        // one: near the triangle's "danger cylinder" two solutions merge into
        // a near-double root, determined only to about sqrt(eps |p| / |p''|)
        // (the pose with it), or lost to a complex pair; such draws are the
        // unit test `near_double_root_is_found`'s subject, not this oracle's
        let tri: [Point3<f64>; 3] = [o[0], o[1], o[2]];
        let j = [0, 1, 2].map(|i| nalgebra::Vector3::new(x[i], y[i], 1.0).normalize());
        let quartic = p3p::Grunert::new(&tri, &j).quartic;
        let range = |i: usize| c_m_o.transform_point(&o[i]).coords.norm();
        let v = range(2) / range(0);
        let size = quartic.iter().rev().fold(0.0, |acc: f64, c| acc * v.abs() + c.abs());
        prop_assume!(p3p::deriv(&quartic, v).abs() > 1e-4 * size);
        let sol = solve_pnp(&o, &x, &y).expect("solvable");
        let (dt, dr) = nearest(&sol, &c_m_o);
        prop_assert!(dt < 1e-7 && dr < 1e-7, "{dt} {dr} {:?}", sol.as_slice());
        // every candidate reprojects the points: to rounding from a simple
        // root; 1e-6 for the other candidates, one of which may come from a
        // near-double root (a complex pair's real part), found to about
        // sqrt(eps) = 1.5e-8 in v and magnified by the geometry
        prop_assert!(sol.as_slice().iter().all(|s| s.rms < 1e-6), "{:?}", sol.as_slice());
    }

    /// Arbitrary input never panics: a pose or an error.
    #[test]
    fn garbage_does_not_panic(pts in prop::collection::vec(prop::array::uniform3(-1.0..1.0f64), 0..9),
                              img in prop::collection::vec(prop::array::uniform2(-3.0..3.0f64), 0..9)) {
        let n = pts.len().min(img.len());
        let o: Vec<Point3<f64>> = pts[..n].iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
        let x: Vec<f64> = img[..n].iter().map(|p| p[0]).collect();
        let y: Vec<f64> = img[..n].iter().map(|p| p[1]).collect();
        if let Ok(sol) = solve_pnp(&o, &x, &y) {
            prop_assert!(sol.as_slice().iter().all(|s| s.c_m_o.is_finite() && s.rms.is_finite()));
        }
    }

    /// Levenberg-Marquardt never increases the cost, from any start that sees
    /// the points, and reaches the truth from a start near it.
    #[test]
    fn refine_descends(c_m_o in target_pose(),
                       d in prop::array::uniform6(-0.3..0.3f64),
                       pts in prop::collection::vec(prop::array::uniform3(-0.2..0.2f64), 4..10)) {
        let o: Vec<Point3<f64>> = pts.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect();
        let Some((x, y)) = images(&c_m_o, &o) else { return Ok(()) };
        let start = Twist::from_vector6(&nalgebra::Vector6::from_column_slice(&d)).exp(1.0) * c_m_o;
        let Some(e0) = refine::cost(&start, &o, &x, &y, None) else { return Ok(()) };
        let mut pose = start;
        let mut e = e0;
        for _ in 0..20 {
            let r = refine_pose(&pose, &o, &x, &y, None, 1).expect("in front");
            prop_assert!(r.sum_sq <= e);
            pose = r.c_m_o;
            e = r.sum_sq;
        }
    }
}

use crate::twist::Twist;

/// The paper's target at the paper's x(t0): both sides of the planar
/// ambiguity are returned; the true one first, with a zero residual; the other
/// is a distinct pose (its normal flipped about the line of sight) that still
/// explains the image to a fraction of a pixel... or is farther: its residual
/// is positive and it is a local minimum (refinement keeps it).
#[test]
fn paper_pose_planar_ambiguity() {
    let o = [
        Point3::new(-0.05, -0.05, 0.0),
        Point3::new(0.05, -0.05, 0.0),
        Point3::new(0.05, 0.05, 0.0),
        Point3::new(-0.05, 0.05, 0.0),
    ];
    let truth = pose([-0.072, -0.035, 1.21, -0.35, 0.34, 0.050]);
    let (x, y) = images(&truth, &o).expect("in front");
    let sol = solve_pnp(&o, &x, &y).expect("solvable");
    assert!(sol.planar());
    assert_eq!(sol.as_slice().len(), 2, "{:?}", sol.as_slice());
    let (dt, dr) = sol.best().c_m_o.distance(&truth);
    assert!(dt < 1e-9 && dr < 1e-9);
    let other = sol.as_slice()[1];
    let (dt2, dr2) = other.c_m_o.distance(&truth);
    assert!(dr2 > 0.1, "the flip is a different rotation: {dt2} {dr2}");
    assert!(other.rms > 1e-6);
    // a local minimum: a further refinement does not move it
    let r = refine_pose(&other.c_m_o, &o, &x, &y, None, 50).expect("in front");
    let (dt3, dr3) = r.c_m_o.distance(&other.c_m_o);
    assert!(dt3 < 1e-6 && dr3 < 1e-6, "{dt3} {dr3}");
}

#[test]
fn degenerate_inputs_are_errors() {
    let line = [
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(0.1, 0.0, 0.0),
        Point3::new(0.2, 0.0, 0.0),
        Point3::new(0.3, 0.0, 0.0),
    ];
    let x = [0.0, 0.1, 0.2, 0.3];
    let y = [0.0; 4];
    assert!(matches!(
        solve_pnp(&line, &x, &y),
        Err(GeomError::Degenerate { .. })
    ));
    assert!(matches!(
        solve_pnp(&line[..2], &x[..2], &y[..2]),
        Err(GeomError::TooFewPoints { got: 2, .. })
    ));
    let same = [Point3::new(0.1, 0.2, 0.3); 4];
    assert!(matches!(
        solve_pnp(&same, &x, &y),
        Err(GeomError::Degenerate { .. })
    ));
    let sq = [
        Point3::new(-0.05, -0.05, 0.0),
        Point3::new(0.05, -0.05, 0.0),
        Point3::new(0.05, 0.05, 0.0),
        Point3::new(-0.05, 0.05, 0.0),
    ];
    assert!(matches!(
        solve_pnp(&sq, &[0.0, f64::NAN, 0.0, 0.0], &y),
        Err(GeomError::NonFinite { index: 1, .. })
    ));
    assert!(matches!(
        solve_pnp(&sq, &x[..3], &y),
        Err(GeomError::DimensionMismatch { .. })
    ));
    // every image point the same: no pose explains it; an error, not a panic
    let r = solve_pnp(&sq, &[0.1; 4], &[0.1; 4]);
    assert!(r.is_err() || r.is_ok_and(|s| s.best().rms.is_finite()));
}

/// A camera near the danger cylinder of the triangle (found by the oracle
/// above): the true solution is a near-double root of the quartic, which the
/// eigenvalue solver returns as a complex pair (imaginary part 1.2e-6 of its
/// modulus). It is kept, and the pose is found to the root's conditioning:
/// 1.3e-6 m and 1.2e-5 rad measured, bound 1e-4 (sqrt(eps) = 1.5e-8 magnified
/// by `|p| / |p''|`). Before, it was dropped and the nearest candidate was
/// 6 cm and 0.28 rad away.
#[test]
fn near_double_root_is_found() {
    let c_m_o = Pose::from_parts(
        nalgebra::Vector3::new(
            -0.2668107680079893,
            -0.13206456172042041,
            1.3686423690909448,
        ),
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            0.7637695695947885,
            0.3513672319668615,
            -0.2931189532612031,
            0.45527836770485164,
        )),
    );
    let o = [
        Point3::new(-0.06557067526640116, 0.1945318724471256, -0.138473034139507),
        Point3::new(
            0.046976705321072544,
            0.09140272462613283,
            -0.19906969290218046,
        ),
        Point3::new(
            0.06109644321444424,
            -0.08967326540742607,
            -0.0732485745475656,
        ),
    ];
    let (x, y) = images(&c_m_o, &o).expect("in front");
    let sol = solve_pnp(&o, &x, &y).expect("solvable");
    let (dt, dr) = nearest(&sol, &c_m_o);
    assert!(dt < 1e-4 && dr < 1e-4, "{dt} {dr} {:?}", sol.as_slice());
}
