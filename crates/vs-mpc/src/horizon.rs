//! The prediction over the horizon and its Jacobian with respect to the
//! twists.
//!
//! The pose model (8), integrated exactly for twists held over each frame
//! period `tau`: from the estimator's `c_0 M o = cMo_m`,
//!
//! `c_{k+1} M o = exp(-tau u(k)^) c_k M o`, `u(k) = U_{min(k, Nc-1)}`,
//!
//! and the predicted features `s_{k,i} = (X/Z, Y/Z)` of `c_k P_i = c_k M o oP_i`.
//!
//! The Jacobian, along the predicted trajectory: a change `delta` of `U_j`
//! changes the displacement of every step `m` that applies it by
//! `exp(tau u(m)^) exp((tau J_r(tau u(m)) delta)^)` ([`crate::se3_jacobian`]),
//! a twist of frame `c_{m+1}` that the velocity twist matrix `c_k V c_{m+1}`
//! carries to frame `c_k`, where the interaction matrix (3) turns it into the
//! feature's motion:
//!
//! `d s_{k,i} / d U_j = L_s(s_{k,i}, Z_{k,i}) B_{k,j}`,
//! `B_{k,j} = sum_{m < k, u(m) = U_j} c_k V c_{m+1} tau J_r(tau U_j)`,
//!
//! accumulated step by step as `B_{k+1,j} = c_{k+1} V c_k B_{k,j}
//! (+ tau J_r(tau U_j) when step k applies U_j)`, with
//! `c_{k+1} M c_k = exp(-tau u(k)^)`.

use crate::error::{MpcError, Result};
use crate::se3_jacobian::right_jacobian;
use nalgebra::{DMatrix, Matrix6, Point3, Vector6};
use vs_geom::{ImagePoint, MIN_DEPTH, Pose, Twist, VelocityTwistMatrix, point_interaction};

/// The predicted trajectory and its Jacobian, sized once for `(np, nc, n)`.
#[derive(Clone, Debug)]
pub(crate) struct Horizon {
    pub np: usize,
    pub nc: usize,
    pub n: usize,
    /// `c_k M o`, `k = 0..=np`.
    pub c_m_o: Vec<Pose>,
    /// Predicted `x` of feature `i` at step `k` at `k * n + i`, `k = 0..=np`.
    pub x: Vec<f64>,
    /// Predicted `y`, same layout.
    pub y: Vec<f64>,
    /// Predicted depth `Z`, same layout.
    pub z: Vec<f64>,
    /// `d s / d U`: row `2 ((k - 1) n + i) + {0: x, 1: y}` for `k = 1..=np`,
    /// column `6 j + c`.
    pub g: DMatrix<f64>,
    b: Vec<Matrix6<f64>>,
    jr: Vec<Matrix6<f64>>,
    /// `exp(-tau U_j^)`, the displacement of a step applying `U_j`, and its
    /// velocity twist matrix: made once per twist, not once per step.
    step: Vec<Pose>,
    step_v: Vec<Matrix6<f64>>,
}

/// The twist applied at horizon step `k`.
#[inline]
pub(crate) fn twist_index(k: usize, nc: usize) -> usize {
    k.min(nc - 1)
}

/// The twist `U_j` of the stacked decision vector.
#[inline]
pub(crate) fn twist_of(u: &[f64], j: usize) -> Twist {
    let b = 6 * j;
    Twist::new([u[b], u[b + 1], u[b + 2]], [u[b + 3], u[b + 4], u[b + 5]])
}

impl Horizon {
    pub fn new(np: usize, nc: usize, n: usize) -> Self {
        Self {
            np,
            nc,
            n,
            c_m_o: vec![Pose::identity(); np + 1],
            x: vec![0.0; (np + 1) * n],
            y: vec![0.0; (np + 1) * n],
            z: vec![0.0; (np + 1) * n],
            g: DMatrix::zeros(2 * n * np, 6 * nc),
            b: vec![Matrix6::zeros(); nc],
            jr: vec![Matrix6::zeros(); nc],
            step: vec![Pose::identity(); nc],
            step_v: vec![Matrix6::zeros(); nc],
        }
    }

    fn project(&mut self, k: usize, o_points: &[Point3<f64>]) -> Result<()> {
        let c_m_o = self.c_m_o[k];
        for (i, o_p) in o_points.iter().enumerate() {
            let c_p = c_m_o.transform_point(o_p);
            if !(c_p.z > MIN_DEPTH) {
                return Err(MpcError::PointBehindCamera {
                    index: i,
                    z: c_p.z,
                    step: k,
                });
            }
            let idx = k * self.n + i;
            self.x[idx] = c_p.x / c_p.z;
            self.y[idx] = c_p.y / c_p.z;
            self.z[idx] = c_p.z;
        }
        Ok(())
    }

    /// Predicts the features over the horizon from `c_m_o0` under the stacked
    /// twists `u` (`6 nc` values), and with `jacobian` the matrix
    /// [`Horizon::g`]. Allocation-free.
    pub fn predict(
        &mut self,
        c_m_o0: &Pose,
        o_points: &[Point3<f64>],
        u: &[f64],
        tau: f64,
        jacobian: bool,
    ) -> Result<()> {
        self.c_m_o[0] = *c_m_o0;
        self.project(0, o_points)?;
        for j in 0..self.nc {
            // vs-predict's exact motion (8) of a held twist, `Motion::move_target`
            self.step[j] = twist_of(u, j).exp(-tau);
            if jacobian {
                self.b[j] = Matrix6::zeros();
                let xi: Vector6<f64> = twist_of(u, j).to_vector6() * tau;
                self.jr[j] = right_jacobian(&xi) * tau;
                self.step_v[j] = VelocityTwistMatrix::from_pose(&self.step[j]).to_matrix();
            }
        }
        for k in 0..self.np {
            let j = twist_index(k, self.nc);
            self.c_m_o[k + 1] = self.step[j] * self.c_m_o[k];
            self.project(k + 1, o_points)?;
            if !jacobian {
                continue;
            }
            // c_{k+1} V c_k carries the accumulated twists into frame k+1
            let v = self.step_v[j];
            let active = twist_index(k, self.nc);
            for m in 0..=active {
                self.b[m] = v * self.b[m];
            }
            self.b[j] += self.jr[j];
            for i in 0..self.n {
                let idx = (k + 1) * self.n + i;
                let l = point_interaction(&ImagePoint::new(self.x[idx], self.y[idx]), self.z[idx]);
                let row = 2 * (k * self.n + i);
                for m in 0..self.nc {
                    if m <= active {
                        let lb = l * self.b[m];
                        for c in 0..6 {
                            self.g[(row, 6 * m + c)] = lb[(0, c)];
                            self.g[(row + 1, 6 * m + c)] = lb[(1, c)];
                        }
                    } else {
                        for c in 0..6 {
                            self.g[(row, 6 * m + c)] = 0.0;
                            self.g[(row + 1, 6 * m + c)] = 0.0;
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// The predicted feature `i` at step `k` (`k = 0` is the model's current
    /// projection).
    pub fn point(&self, k: usize, i: usize) -> ImagePoint {
        let idx = k * self.n + i;
        ImagePoint::new(self.x[idx], self.y[idx])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn square() -> Vec<Point3<f64>> {
        vec![
            Point3::new(-0.05, -0.05, 0.0),
            Point3::new(0.05, -0.05, 0.0),
            Point3::new(0.05, 0.05, 0.0),
            Point3::new(-0.05, 0.05, 0.0),
        ]
    }

    #[test]
    fn prediction_is_the_exact_motion() {
        let o = square();
        let c_m_o = Pose::from_vector6(&[-0.072, -0.035, 1.21, -0.35, 0.34, 0.05]).expect("finite");
        let u = [
            0.1, -0.05, 0.2, 0.1, -0.2, 0.3, 0.0, 0.1, -0.1, 0.05, 0.0, -0.2,
        ];
        let mut h = Horizon::new(5, 2, 4);
        h.predict(&c_m_o, &o, &u, 0.04, false).expect("in front");
        // wMc <- wMc exp(tau u): twist 0 for one step, twist 1 for four
        let w_m_c = twist_of(&u, 0).exp(0.04) * twist_of(&u, 1).exp(0.16);
        let truth = w_m_c.inverse() * c_m_o;
        let (dt, dr) = truth.distance(&h.c_m_o[5]);
        // a few compositions of unit-size poses: rounding
        assert!(dt < 1e-14 && dr < 1e-14, "{dt} {dr}");
        let p = truth.transform_point(&o[2]);
        assert!((h.point(5, 2).x - p.x / p.z).abs() < 1e-14);
        // each step is vs-predict's exact integration of the pose model (8),
        // bit for bit
        use vs_predict::{Motion, PoseIntegrator, integrate_pose};
        for k in 0..5 {
            let c_v = twist_of(&u, twist_index(k, 2));
            let motion = Motion::Twist { c_v, tau: 0.04 };
            let next = integrate_pose(&h.c_m_o[k], &motion, PoseIntegrator::Exact).expect("exact");
            let same = next
                .to_vector6()
                .iter()
                .zip(h.c_m_o[k + 1].to_vector6().iter())
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "step {k}");
        }
    }

    proptest! {
        /// The analytic Jacobian against central finite differences of the
        /// prediction (h = 1e-6: truncation ~h^2 |d3s| ~ 1e-11, rounding
        /// ~eps/h ~ 1e-10 on features of order 0.5; 2e-8 leaves margin),
        /// over random poses, twists up to 1 m/s, 1 rad/s, both horizons.
        #[test]
        fn jacobian_matches_finite_differences(
            x in prop::array::uniform6(-0.3..0.3f64),
            u in prop::collection::vec(-1.0..1.0f64, 18),
            np in 1usize..8, nc in 1usize..4, tau in prop::sample::select(vec![0.01, 0.04, 0.1])) {
            let nc = nc.min(np);
            let o = square();
            let c_m_o = Pose::from_vector6(&[x[0], x[1], 1.0 + x[2], x[3], x[4], x[5]]).expect("finite");
            let u = &u[..6 * nc];
            let mut h = Horizon::new(np, nc, 4);
            // up to 1 m/s over 7 steps of 0.1 s can carry the camera past the
            // target (a named error, tested below): such draws are skipped
            prop_assume!(h.predict(&c_m_o, &o, u, tau, true).is_ok());
            let g = h.g.clone();
            let mut hp = Horizon::new(np, nc, 4);
            let mut hm = Horizon::new(np, nc, 4);
            let step = 1e-6;
            for col in 0..6 * nc {
                let mut up = u.to_vec();
                up[col] += step;
                let mut um = u.to_vec();
                um[col] -= step;
                hp.predict(&c_m_o, &o, &up, tau, false).expect("in front");
                hm.predict(&c_m_o, &o, &um, tau, false).expect("in front");
                for k in 1..=np {
                    for i in 0..4 {
                        let row = 2 * ((k - 1) * 4 + i);
                        let fx = (hp.point(k, i).x - hm.point(k, i).x) / (2.0 * step);
                        let fy = (hp.point(k, i).y - hm.point(k, i).y) / (2.0 * step);
                        prop_assert!((fx - g[(row, col)]).abs() < 2e-8, "k {k} i {i} col {col}: {fx} vs {}", g[(row, col)]);
                        prop_assert!((fy - g[(row + 1, col)]).abs() < 2e-8);
                    }
                }
            }
        }
    }

    #[test]
    fn a_point_crossing_the_camera_plane_is_named() {
        let o = square();
        let c_m_o = Pose::from_vector6(&[0.0, 0.0, 0.3, 0.0, 0.0, 0.0]).expect("finite");
        // 1 m/s forward for 10 steps of 0.04 s: the target is passed
        let u = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        let mut h = Horizon::new(10, 1, 4);
        let e = h.predict(&c_m_o, &o, &u, 0.04, true).unwrap_err();
        assert!(
            matches!(e, MpcError::PointBehindCamera { step: 8, .. }),
            "{e}"
        );
    }
}
