//! Deterministic calibration errors: a pose perturbed by a given translation
//! and rotation error.

use crate::error::{Result, RobotError};
use nalgebra::Vector3;
use vs_geom::Pose;

/// `aMb * dM` with `dM = (t, R(theta u))`: the pose perturbed in its own
/// frame b by the translation `b_t` (m) and the rotation `b_theta_u` (rad).
/// `distance(aMb, result) = (|t|, |theta u|)` exactly (for `|theta u| <= pi`).
pub fn perturb_pose_by(a_m_b: &Pose, b_t: &Vector3<f64>, b_theta_u: &Vector3<f64>) -> Result<Pose> {
    let d = Pose::from_translation_theta_u(*b_t, *b_theta_u)?;
    Ok(*a_m_b * d)
}

/// A calibration error of exactly `translation_error` metres and
/// `rotation_error` radians applied to `aMb` in frame b, along a translation
/// direction and about a rotation axis drawn deterministically from `seed`
/// (uniform on the sphere, by splitmix64): the same seed gives the same error.
///
/// Used to build the controller's and predictor's rig with a perturbed `eMc`,
/// `eMo` or `bMc` while the world keeps the true one.
///
/// ```
/// use vs_geom::Pose;
/// # fn main() -> Result<(), vs_robot::RobotError> {
/// let e_m_c = Pose::from_vector6(&[0.0, 0.0, 0.1, 0.0, 0.0, 0.3])?;
/// let e_m_c_est = vs_robot::perturb_pose(&e_m_c, 0.005, 0.02, 7)?;
/// let (dt, dr) = e_m_c.distance(&e_m_c_est);
/// assert!((dt - 0.005).abs() < 1e-15 && (dr - 0.02).abs() < 1e-12);
/// # Ok(()) }
/// ```
pub fn perturb_pose(
    a_m_b: &Pose,
    translation_error: f64,
    rotation_error: f64,
    seed: u64,
) -> Result<Pose> {
    for (what, value) in [
        ("translation error (m)", translation_error),
        ("rotation error (rad)", rotation_error),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(RobotError::InvalidParameter { what, value });
        }
    }
    let mut state = seed;
    let dir_t = unit_vector(&mut state);
    let axis = unit_vector(&mut state);
    perturb_pose_by(
        a_m_b,
        &(dir_t * translation_error),
        &(axis * rotation_error),
    )
}

/// splitmix64 (Steele, Lea, Flood 2014), mapped to [0, 1).
fn next_unit(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// A unit vector uniform on the sphere (Archimedes: z uniform in [-1, 1]).
fn unit_vector(state: &mut u64) -> Vector3<f64> {
    let z = 2.0 * next_unit(state) - 1.0;
    let phi = 2.0 * std::f64::consts::PI * next_unit(state);
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vector3::new(r * phi.cos(), r * phi.sin(), z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_size_and_deterministic() {
        let a_m_b = Pose::from_vector6(&[0.3, -0.2, 0.9, 0.4, -1.0, 0.2]).unwrap();
        for seed in 0..50 {
            let p = perturb_pose(&a_m_b, 0.01, 0.05, seed).unwrap();
            let (dt, dr) = a_m_b.distance(&p);
            // 1e-12: a composition of two poses and a theta-u extraction
            assert!(
                (dt - 0.01).abs() < 1e-12 && (dr - 0.05).abs() < 1e-12,
                "seed {seed}"
            );
            assert_eq!(p, perturb_pose(&a_m_b, 0.01, 0.05, seed).unwrap());
        }
        let a = perturb_pose(&a_m_b, 0.01, 0.05, 1).unwrap();
        let b = perturb_pose(&a_m_b, 0.01, 0.05, 2).unwrap();
        assert!(a.distance(&b).0 > 1e-6);
        assert!(perturb_pose(&a_m_b, -1.0, 0.0, 0).is_err());
        assert!(perturb_pose(&a_m_b, 0.0, f64::NAN, 0).is_err());
    }
}
