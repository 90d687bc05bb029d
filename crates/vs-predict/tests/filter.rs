//! The pose filter against exact motion and finite differences, its
//! observability claims (one point, two points, pure rotation), its
//! consistency (NEES) and its gate.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use nalgebra::{Matrix3, Matrix3x6, Matrix6, Point3, Vector6};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vs_geom::{ImagePoint, Pose, Twist};
use vs_predict::{
    FilterConfig, Measurements, Motion, PointVerdict, PoseFilter, chi_square_2,
    measurement_jacobian,
};

/// The paper's 10 cm square (vs-testkit's fixture).
fn square() -> Vec<Point3<f64>> {
    vs_testkit::fixtures::square().to_vec()
}

fn pose(v: [f64; 6]) -> Pose {
    Pose::from_vector6(&v).unwrap()
}

/// `cMo exp(xi^)`: the filter's error state, object frame.
fn perturbed(c_m_o: &Pose, xi: &Vector6<f64>) -> Pose {
    *c_m_o * Twist::from_vector6(xi).exp(1.0)
}

/// Standard normal draws (Box-Muller).
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The exact images of `o_points` under `c_m_o` as measurements, the points
/// of `visible` only.
fn measure(c_m_o: &Pose, o_points: &[Point3<f64>], visible: &[usize]) -> Measurements {
    let mut meas = Measurements::new(o_points.len());
    for &i in visible {
        let c_p = c_m_o.transform_point(&o_points[i]);
        meas.set(i, ImagePoint::new(c_p.x / c_p.z, c_p.y / c_p.z));
    }
    meas
}

/// `G = d cP / d xi = cRo [I, -[oP]x]`: how the filter's error (object
/// frame) moves a point.
fn point_map(c_m_o: &Pose, o_p: &Point3<f64>) -> Matrix3x6<f64> {
    let mut g = Matrix3x6::zeros();
    g.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    g.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(-o_p.coords.cross_matrix()));
    c_m_o.rotation_matrix() * g
}

proptest! {
    /// The measurement Jacobian `-L Ad(cMo)` against central differences of
    /// the projection under perturbations `cMo exp(eps e_k^)`. Step 1e-6:
    /// the truncation error is O(eps^2 |d3 s|) ~ 1e-11 and the rounding
    /// error O(1e-16 / eps) ~ 1e-10 for points at 0.3 to 3 m, so 1e-6 relative
    /// to the entry (plus 1e-7 absolute) holds with a wide margin.
    #[test]
    fn jacobian_matches_finite_differences(
        t in prop::array::uniform3(-0.3..0.3f64),
        z in 0.3..3.0f64,
        r in prop::array::uniform3(-0.6..0.6f64),
        o in prop::array::uniform3(-0.1..0.1f64),
    ) {
        let c_m_o = pose([t[0], t[1], z, r[0], r[1], r[2]]);
        let o_p = Point3::new(o[0], o[1], o[2]);
        prop_assume!(c_m_o.transform_point(&o_p).z > 0.1);
        let (_, h) = measurement_jacobian(&c_m_o, &o_p).unwrap();
        let eps = 1e-6;
        for k in 0..6 {
            let mut e = Vector6::zeros();
            e[k] = eps;
            let (sp, _) = measurement_jacobian(&perturbed(&c_m_o, &e), &o_p).unwrap();
            let (sm, _) = measurement_jacobian(&perturbed(&c_m_o, &-e), &o_p).unwrap();
            for (row, d) in [(0, (sp.x - sm.x) / (2.0 * eps)), (1, (sp.y - sm.y) / (2.0 * eps))] {
                let want = h[(row, k)];
                prop_assert!((d - want).abs() <= 1e-6 * want.abs() + 1e-7,
                    "H[{row},{k}] = {want}, finite difference {d}");
            }
        }
    }

    /// The prediction is exact in the error: without twist noise the true
    /// pose and the estimate move by the same `c1Mc0`, which leaves the
    /// object-frame error and its covariance as they were, so the Mahalanobis
    /// distance of the truth is unchanged (to rounding: 1e-9 relative, the
    /// Cholesky solve of a covariance of condition up to ~1e4 with entries
    /// of order 1).
    #[test]
    fn prediction_moves_the_error_by_the_adjoint(
        truth in prop::array::uniform3(-0.3..0.3f64),
        xi in prop::array::uniform3(-0.05..0.05f64),
        xr in prop::array::uniform3(-0.05..0.05f64),
        v in prop::array::uniform3(-0.5..0.5f64),
        w in prop::array::uniform3(-1.0..1.0f64),
        displacement in any::<bool>(),
    ) {
        let config = FilterConfig { velocity_sigma_v: 0.0, velocity_sigma_w: 0.0, ..Default::default() };
        let filter = PoseFilter::new(square(), config).unwrap();
        let c_m_o_true = pose([truth[0], truth[1], 1.0, truth[2], 0.1, -0.2]);
        let err = Vector6::new(xi[0], xi[1], xi[2], xr[0], xr[1], xr[2]);
        let est = perturbed(&c_m_o_true, &-err);
        let mut data = filter.data(&est).unwrap();
        let before = data.nees(&c_m_o_true).unwrap();
        let c_v = Twist::new(v, w);
        let motion = if displacement {
            Motion::Displacement { c0_m_c1: c_v.exp(0.04) }
        } else {
            Motion::Twist { c_v, tau: 0.04 }
        };
        filter.predict(&mut data, &motion).unwrap();
        let moved_truth = c_v.exp(-0.04) * c_m_o_true;
        let after = data.nees(&moved_truth).unwrap();
        prop_assert!((after - before).abs() <= 1e-9 * before.max(1e-3), "{before} -> {after}");
    }
}

/// A filter with an initial model 3 cm and 0.03 rad off, the camera
/// translating sideways and forward at `v`, rotating at `w`, the points of
/// `visible` measured exactly each frame for `frames` frames. Returns the
/// filter, its data and the final truth.
fn run(
    visible: &[usize],
    v: [f64; 3],
    w: [f64; 3],
    frames: usize,
) -> (PoseFilter, vs_predict::FilterData, Pose) {
    let filter = PoseFilter::new(square(), FilterConfig::default()).unwrap();
    let mut truth = pose([0.02, -0.01, 0.6, 0.1, -0.05, 0.2]);
    let est = perturbed(&truth, &Vector6::new(0.03, -0.02, 0.03, 0.03, -0.02, 0.03));
    let mut data = filter.data(&est).unwrap();
    let c_v = Twist::new(v, w);
    for _ in 0..frames {
        filter
            .update(&mut data, &measure(&truth, filter.o_points(), visible))
            .unwrap();
        filter
            .predict(&mut data, &Motion::Twist { c_v, tau: 0.04 })
            .unwrap();
        truth = c_v.exp(-0.04) * truth;
    }
    filter
        .update(&mut data, &measure(&truth, filter.o_points(), visible))
        .unwrap();
    (filter, data, truth)
}

/// The covariance of point `i`'s camera-frame position, and its position
/// error.
fn point_uncertainty(
    filter: &PoseFilter,
    data: &vs_predict::FilterData,
    truth: &Pose,
    i: usize,
) -> (Matrix3<f64>, f64) {
    let c_p = data.c_m_o().transform_point(&filter.o_points()[i]).coords;
    let g = point_map(data.c_m_o(), &filter.o_points()[i]);
    let cov = g * data.covariance() * g.transpose();
    let err = (truth.transform_point(&filter.o_points()[i]).coords - c_p).norm();
    (cov, err)
}

/// One point seen while the camera translates: its 3-D position converges
/// and the covariance says exactly 3 directions are known; the pose itself is
/// not (the rotation about the point is free).
#[test]
fn one_point_under_translation_fixes_its_position_only() {
    let (filter, data, truth) = run(&[0], [0.05, 0.02, 0.01], [0.0; 3], 200);
    let (cov, err) = point_uncertainty(&filter, &data, &truth, 0);
    // exact measurements: the error follows the shrinking covariance; 1 mm
    // is 3 sigma of the pixel noise assumed (1e-3) over the baseline
    assert!(err < 1e-3, "point error {err} m");
    // its standard deviation: from the prior's 0.87 m to about 1 cm, the
    // depth along the 0.4 m baseline limited by the twist noise's random walk
    // (1e-2 m/s over 200 frames of 0.04 s: 5.7 mm per axis)
    assert!(
        cov.trace().sqrt() < 2e-2,
        "point sigma {}",
        cov.trace().sqrt()
    );
    assert_eq!(data.known_directions(&filter), 3);
    // the other points are not known: the pose is not
    let (cov2, _) = point_uncertainty(&filter, &data, &truth, 2);
    assert!(cov2.trace().sqrt() > 1e-2, "{}", cov2.trace().sqrt());
    assert_eq!(data.verdicts()[0], PointVerdict::Accepted);
    assert_eq!(data.verdicts()[1], PointVerdict::Unmeasured);
}

/// Two points under translation: 5 of the 6 directions (the rotation about
/// the line through them is free), both positions converge.
#[test]
fn two_points_under_translation_fix_five_directions() {
    let (filter, data, truth) = run(&[0, 1], [0.05, 0.02, 0.01], [0.0; 3], 200);
    for i in [0, 1] {
        let (_, err) = point_uncertainty(&filter, &data, &truth, i);
        assert!(err < 1e-3, "point {i}: {err} m");
    }
    assert_eq!(data.known_directions(&filter), 5);
}

/// Under pure rotation one point's bearing is measured but its depth is not:
/// the variance along the viewing ray stays near the prior while the
/// variance across it shrinks; translating instead fixes the depth too.
#[test]
fn pure_rotation_leaves_depth_unknown() {
    let ray_sigma = |w: [f64; 3], v: [f64; 3]| {
        let (filter, data, truth) = run(&[0], v, w, 200);
        let (cov, _) = point_uncertainty(&filter, &data, &truth, 0);
        let u = data
            .c_m_o()
            .transform_point(&filter.o_points()[0])
            .coords
            .normalize();
        ((u.transpose() * cov * u)[(0, 0)].sqrt(), cov, u)
    };
    let (along, cov, u) = ray_sigma([0.0, 0.05, 0.02], [0.0; 3]);
    assert!(along > 0.1, "depth sigma {along} m under pure rotation");
    // across the ray: the trace without the ray's share
    let across = (cov.trace() - (u.transpose() * cov * u)[(0, 0)]).sqrt();
    assert!(across < 1e-2, "across the ray {across} m");
    let (along_t, _, _) = ray_sigma([0.0; 3], [0.05, 0.02, 0.0]);
    // the depth fixed to the twist noise's random walk (5.7 mm per axis)
    assert!(along_t < 2e-2, "depth sigma {along_t} m under translation");
}

/// Four points: all 6 directions, and the pose converges.
#[test]
fn four_points_fix_the_pose() {
    let (filter, data, truth) = run(&[0, 1, 2, 3], [0.0; 3], [0.0; 3], 20);
    assert_eq!(data.known_directions(&filter), 6);
    let (dt, dr) = data.c_m_o().distance(&truth);
    assert!(dt < 1e-4 && dr < 1e-3, "{dt} m, {dr} rad");
}

/// Consistency on the noise the filter assumes: over 200 runs of 60 frames
/// (initial errors drawn from the prior, pixel noise on the measurements,
/// twist noise on the true motion, 1 to 4 points measured), the truth is
/// inside the 99 % ellipsoid (NEES below the chi-square quantile of 6 dof)
/// in at least 95 % of the frames.
#[test]
fn nees_is_consistent() {
    let config = FilterConfig {
        prior_sigma_t: 0.02,
        prior_sigma_r: 0.02,
        pixel_sigma: 1e-3,
        velocity_sigma_v: 5e-3,
        velocity_sigma_w: 5e-3,
        robust: None,
        ..Default::default()
    };
    let filter = PoseFilter::new(square(), config).unwrap();
    let bound = 16.812; // chi-square, 6 dof, 0.99
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut inside, mut frames) = (0usize, 0usize);
    let mut by_n = [(0usize, 0usize); 5];
    for run in 0..200 {
        let mut truth = pose([0.02, -0.01, 0.6, 0.1, -0.05, 0.2]);
        let err = Vector6::from_fn(|_, _| gauss(&mut rng) * 0.02);
        let mut data = filter.data(&perturbed(&truth, &-err)).unwrap();
        let n_visible = 1 + run % 4;
        let c_v = Twist::new([0.05, 0.02, 0.0], [0.0, 0.02, 0.0]);
        for _ in 0..60 {
            let mut meas = Measurements::new(4);
            for i in 0..n_visible {
                let c_p = truth.transform_point(&filter.o_points()[i]);
                meas.set(
                    i,
                    ImagePoint::new(
                        c_p.x / c_p.z + 1e-3 * gauss(&mut rng),
                        c_p.y / c_p.z + 1e-3 * gauss(&mut rng),
                    ),
                );
            }
            filter.update(&mut data, &meas).unwrap();
            frames += 1;
            by_n[n_visible].1 += 1;
            if data.nees(&truth).unwrap() < bound {
                inside += 1;
                by_n[n_visible].0 += 1;
            }
            filter
                .predict(&mut data, &Motion::Twist { c_v, tau: 0.04 })
                .unwrap();
            let noise = Vector6::from_fn(|_, _| 5e-3 * gauss(&mut rng));
            let applied = Twist::from_vector6(&(c_v.to_vector6() + noise));
            truth = applied.exp(-0.04) * truth;
        }
    }
    let share = inside as f64 / frames as f64;
    assert!(
        share >= 0.95,
        "inside the 99 % ellipsoid in {:.2} % of frames",
        100.0 * share
    );
    // and for each number of points alone: the unobservable directions of one
    // or two points are where an inconsistent filter shows it first
    for (n, (inside, frames)) in by_n.iter().enumerate().skip(1) {
        let share = *inside as f64 / *frames as f64;
        assert!(
            share >= 0.95,
            "{n} points: inside in {:.2} % of frames",
            100.0 * share
        );
    }
}

/// A wrong association (two points swapped) on a converged filter is gated,
/// and the estimate is not dragged.
#[test]
fn swapped_points_are_gated() {
    let (filter, mut data, truth) = run(&[0, 1, 2, 3], [0.0; 3], [0.0; 3], 20);
    let mut meas = measure(&truth, filter.o_points(), &[0, 1, 2, 3]);
    let (s0, s2) = (meas.get(0).unwrap(), meas.get(2).unwrap());
    meas.set(0, s2);
    meas.set(2, s0);
    let report = filter.update(&mut data, &meas).unwrap();
    assert_eq!(report.gated, 2, "{report:?}");
    assert_eq!(report.accepted, 2);
    let (dt, dr) = data.c_m_o().distance(&truth);
    assert!(dt < 1e-4 && dr < 1e-3, "{dt} m, {dr} rad");
    // the gate's bound is the 2-dof quantile
    assert!((chi_square_2(0.99) - 9.2103).abs() < 1e-4);
}

/// Bad input: a non-finite measurement, a wrong size, a bad parameter; the
/// data is unchanged by a refused update.
#[test]
fn bad_input_is_refused() {
    let filter = PoseFilter::new(square(), FilterConfig::default()).unwrap();
    let c_m_o = pose([0.0, 0.0, 0.6, 0.0, 0.0, 0.0]);
    let mut data = filter.data(&c_m_o).unwrap();
    let mut meas = measure(&c_m_o, filter.o_points(), &[0, 1]);
    meas.set(1, ImagePoint::new(f64::NAN, 0.0));
    assert!(filter.update(&mut data, &meas).is_err());
    assert_eq!(data.c_m_o(), &c_m_o);
    assert!(filter.update(&mut data, &Measurements::new(3)).is_err());
    for bad in [
        FilterConfig {
            pixel_sigma: 0.0,
            ..Default::default()
        },
        FilterConfig {
            gate: 0.0,
            ..Default::default()
        },
        FilterConfig {
            prior_sigma_r: f64::NAN,
            ..Default::default()
        },
        FilterConfig {
            known_below: 1.0,
            ..Default::default()
        },
    ] {
        assert!(PoseFilter::new(square(), bad).is_err(), "{bad:?}");
    }
    assert!(PoseFilter::new(Vec::new(), FilterConfig::default()).is_err());
    assert!(
        filter
            .data_with_covariance(&c_m_o, &-Matrix6::identity())
            .is_err()
    );
    assert!(
        filter
            .predict(
                &mut data,
                &Motion::Twist {
                    c_v: Twist::zero(),
                    tau: 0.0
                }
            )
            .is_err()
    );
}

/// The 6-dof quantile (the bound on a PnP candidate's distance).
#[test]
fn chi_square_quantiles() {
    // tables: 16.812 (0.99), 12.592 (0.95)
    assert!((vs_predict::chi_square_6(0.99) - 16.8119).abs() < 1e-3);
    assert!((vs_predict::chi_square_6(0.95) - 12.5916).abs() < 1e-3);
    assert!((chi_square_2(0.95) - 5.9915).abs() < 1e-3);
}

/// The recovery regression: with an exact model and three points in view, a
/// P3P root other than the true one never wins, whatever the prior (here the
/// widest default), over random poses and triples of a non-planar target.
#[test]
fn a_right_model_is_never_replaced_by_a_wrong_root() {
    let target = vec![
        Point3::new(-0.05, -0.05, 0.0),
        Point3::new(0.05, -0.05, 0.02),
        Point3::new(0.05, 0.05, 0.0),
        Point3::new(-0.05, 0.05, -0.02),
    ];
    let filter = PoseFilter::new(target.clone(), FilterConfig::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut ambiguous = 0;
    for _ in 0..200 {
        let truth = pose([
            rng.random_range(-0.1..0.1),
            rng.random_range(-0.1..0.1),
            rng.random_range(0.4..1.5),
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
            rng.random_range(-1.0..1.0),
        ]);
        let hidden = rng.random_range(0..4);
        let visible: Vec<usize> = (0..4).filter(|&i| i != hidden).collect();
        let meas = measure(&truth, &target, &visible);
        let o: Vec<Point3<f64>> = visible.iter().map(|&i| target[i]).collect();
        let x: Vec<f64> = visible.iter().map(|&i| meas.x()[i]).collect();
        let y: Vec<f64> = visible.iter().map(|&i| meas.y()[i]).collect();
        if let Ok(sols) = vs_geom::solve_pnp(&o, &x, &y)
            && sols.as_slice().len() > 1
        {
            ambiguous += 1;
        }
        let mut data = filter.data(&truth).unwrap();
        filter.update(&mut data, &meas).unwrap();
        let (dt, dr) = data.c_m_o().distance(&truth);
        // exact data from the exact model: the update does not move it
        // (rounding of the 6 x 6 solves only)
        assert!(dt < 1e-9 && dr < 1e-9, "moved by {dt} m, {dr} rad");
    }
    assert!(
        ambiguous > 50,
        "only {ambiguous} of 200 triples had several roots"
    );
}

/// A filter sure of a wrong model gates every point; after `lost_after`
/// frames it is re-initialised from the best PnP candidate and converges.
#[test]
fn a_lost_filter_is_reinitialised() {
    let config = FilterConfig {
        prior_sigma_t: 1e-3,
        prior_sigma_r: 1e-3,
        ..Default::default()
    };
    let filter = PoseFilter::new(square(), config).unwrap();
    let truth = pose([0.02, -0.01, 0.6, 0.1, -0.05, 0.2]);
    let wrong = pose([0.1, 0.05, 0.9, 0.1, -0.05, 1.4]);
    let mut data = filter.data(&wrong).unwrap();
    let meas = measure(&truth, filter.o_points(), &[0, 1, 2, 3]);
    for frame in 0..3 {
        let r = filter.update(&mut data, &meas).unwrap();
        assert_eq!(
            (r.gated, r.start),
            (4, vs_predict::UpdateStart::Prediction),
            "frame {frame}: {r:?}"
        );
    }
    let r = filter.update(&mut data, &meas).unwrap();
    assert_eq!(r.start, vs_predict::UpdateStart::Reinitialised, "{r:?}");
    assert_eq!(r.accepted, 4);
    let (dt, dr) = data.c_m_o().distance(&truth);
    assert!(dt < 1e-6 && dr < 1e-6, "{dt} m, {dr} rad");
}

/// A first fix far from the model (30 cm, 0.6 rad) starts the iterations at
/// the PnP candidate that the prior and the images agree on, and lands on
/// the MAP estimate in one frame: the truth inside its 99 % ellipsoid (the
/// prior still pulls: one frame of a 10 cm target at 0.6 m fixes the tilts to
/// about 1e-3 x 0.6 / 0.05 ~ 1e-2 rad).
#[test]
fn a_far_first_fix_starts_at_a_candidate() {
    let filter = PoseFilter::new(square(), FilterConfig::default()).unwrap();
    let truth = pose([0.02, -0.01, 0.6, 0.1, -0.05, 0.2]);
    let model = perturbed(&truth, &Vector6::new(0.2, -0.1, 0.2, 0.3, -0.3, 0.4));
    let mut data = filter.data(&model).unwrap();
    let r = filter
        .update(
            &mut data,
            &measure(&truth, filter.o_points(), &[0, 1, 2, 3]),
        )
        .unwrap();
    assert_eq!(r.start, vs_predict::UpdateStart::Candidate, "{r:?}");
    let nees = data.nees(&truth).unwrap();
    assert!(nees < vs_predict::chi_square_6(0.99), "NEES {nees}");
    let (dt, dr) = data.c_m_o().distance(&truth);
    assert!(dt < 1e-3 && dr < 2e-2, "{dt} m, {dr} rad");
}
