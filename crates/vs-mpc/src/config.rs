//! The parameters of the predictive controller ([`MpcConfig`]) and of the
//! arm's joints ([`JointLimits`]).

use crate::error::{MpcError, Result};
use serde::{Deserialize, Serialize};

/// The QP solver of each SQP iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QpSolver {
    /// The Goldfarb-Idnani dual active-set method of [`crate::dual`]: exact
    /// to rounding, warm-started from the previous QP's active set, no
    /// allocation per solve. With `slack_weight`, one QP per SQP iteration,
    /// the soft one (slacks as variables). Needs a strictly convex QP:
    /// `slack_quadratic > 0`, and `P` positive definite (always so with
    /// `effort_v`, `effort_w > 0`; a singular `P` is a solver failure).
    #[default]
    DualActiveSet,
    /// The interior-point solver `clarabel`, the reference: the hard QP, the
    /// soft one only when the hard one is infeasible; screening of the
    /// visibility rows (`screen_band_px`).
    Clarabel,
}

/// The parameters of an [`crate::Mpc`]. Plain data: build it with
/// `MpcConfig { np: 20, ..Default::default() }` or read it with serde (unknown
/// keys are refused, missing keys take their default).
///
/// The defaults follow Allibert, Courtial and Chaumette, "Predictive control
/// for constrained image-based visual servoing", IEEE T-RO 2010: a prediction
/// horizon of 10 frames and a control horizon of 2 twists.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MpcConfig {
    /// Prediction horizon `Np`, frames (1 to 100). Default 10.
    pub np: usize,
    /// Control horizon `Nc`, twists (1 to `np`): twist `j < Nc` is applied at
    /// step `j`, the last one is held to the end of the horizon. Default 2.
    pub nc: usize,
    /// Weight of the squared feature errors at each step `1..Np-1`
    /// (finite, >= 0). Default 1.
    pub feature_weight: f64,
    /// Weight of the squared feature errors at the last step `Np`
    /// (finite, >= 0; the terminal weight). Default 10.
    pub terminal_weight: f64,
    /// Weight of the squared linear velocity of each twist, (s/m)^2
    /// (finite, >= 0). Default 1e-6: small, because the feature errors hardly tell a
    /// translation along x (y) from a rotation about y (x) for a small
    /// target (their difference, an orbit about the target, moves the
    /// features by ~x^2), and a larger effort weight on that weak direction
    /// slows the end of the servo to a crawl (1e-3: 0.1 rad left after 40
    /// frames of the paper's B; 1e-5: the paper-conclusion campaign's stop
    /// rule, `eps = 1e-3`, fired with 0.022 to 0.027 rad of orbit left in 4
    /// of its first 100 episodes; 1e-6: 0.002 to 0.006 rad in those four).
    pub effort_v: f64,
    /// Weight of the squared angular velocity of each twist, (s/rad)^2
    /// (finite, >= 0). Default 1e-6 (see `effort_v`).
    pub effort_w: f64,
    /// Bound on each linear velocity component, m/s (finite, > 0). Default 0.5.
    pub v_max: f64,
    /// Bound on each angular velocity component, rad/s (finite, > 0).
    /// Default 1.
    pub w_max: f64,
    /// Margin kept between every predicted feature and the window's border,
    /// pixels (finite, >= 0, less than half the window), capped at
    /// `margin_fraction` of the window's half-size. Default 10.
    pub margin_px: f64,
    /// The margin is at most this fraction of the window's smaller half-size
    /// (finite, in `[0, 1)`): the margin actually used is
    /// `min(margin_px, margin_fraction min(width, height) / 2)`, so that a
    /// narrow window is not narrowed out of proportion (10 px of an 80 px
    /// half-window is an eighth of it). Default 0.1 (the paper's B, half-size
    /// 96 px: 9.6 px).
    pub margin_fraction: f64,
    /// Soft visibility constraints: when `Some(rho)`, each horizon step `k`
    /// has a slack `sigma_k >= 0` (normalized units) by which every
    /// visibility row of that step may be exceeded, at the cost
    /// `rho sigma_k + slack_quadratic sigma_k^2`. The QP is then feasible
    /// whatever the features' positions (the velocity and joint rows stay
    /// hard), and a start with features outside the window is pulled back by
    /// the MPC itself. The L1 term makes the penalty exact: when the hard
    /// problem is feasible and `rho` exceeds the sum of its optimal
    /// multipliers of every step's visibility rows, the soft problem has the
    /// hard one's solution with zero slacks (`docs/vs-mpc.md`). Finite and
    /// positive. `None`: hard rows, an infeasible first QP is
    /// [`crate::MpcError::Infeasible`]. Default `Some(1e3)`: the sums of the
    /// multipliers per step stayed below 260 over 1336 random feasible
    /// problems (`docs/vs-mpc.md`).
    pub slack_weight: Option<f64>,
    /// The quadratic weight of the slacks (finite, >= 0; see `slack_weight`):
    /// a small strictly convex term, so that the slacks of an infeasible
    /// problem are unique. Default 1.
    pub slack_quadratic: f64,
    /// When `Some(lambda)`, the features track the reference trajectory
    /// `r_k = s* + exp(-lambda k tau) (s - s*)` (from the current features `s`)
    /// instead of `s*` itself: the convergence rate of the law (14) with the
    /// constraints of the horizon. 1/s, finite and > 0. Default `None`.
    pub reference_gain: Option<f64>,
    /// At most this many SQP iterations per frame (1 to 50). Default 1: the
    /// real-time iteration (Diehl, Bock and Schloeder, SIAM J. Control Optim.
    /// 2005): one QP per frame at the shifted previous plan, the warm start
    /// carrying the SQP across frames; each accepted step keeps the plan
    /// feasible (the step acceptance of `solve`), so the plan is feasible at
    /// every frame even though it is optimal only at convergence.
    pub sqp_iterations: usize,
    /// The SQP stops when a full step changes no twist component by more than
    /// this, m/s or rad/s (finite, > 0). Default 1e-5.
    pub step_tolerance: f64,
    /// At most this many interior-point iterations per QP (1 to 500).
    /// Default 50.
    pub qp_iterations: u32,
    /// Screening of the visibility rows, pixels (finite, >= 0): a QP holds
    /// only the rows whose feature, predicted at the SQP's current iterate,
    /// lies within this band of the margin-narrowed window's border (or
    /// beyond it); the rows its solution violates are added and the QP
    /// solved again, so the QP's solution is the same as with every row
    /// (constraint generation, `docs/vs-mpc.md`). `None`: every row in every
    /// QP. Default 5 (only the features about to reach the border: the
    /// band affects the time, not the solution).
    pub screen_band_px: Option<f64>,
    /// Dense rows of the screened QP (1 to 10000): when more visibility rows
    /// are selected than this, the QP is solved with every row. Ignored when
    /// not below the number of visibility rows. Default 24.
    pub screen_slots: usize,
    /// The QP solver. Default [`QpSolver::DualActiveSet`] (serde:
    /// `"dual_active_set"` or `"clarabel"`).
    pub solver: QpSolver,
    /// At most this many active-set changes per QP with the dual active-set
    /// solver (1 to 100000). Default 1000 (see
    /// [`crate::dual::DualSettings::max_iterations`]).
    pub active_set_iterations: u32,
}

impl Default for MpcConfig {
    fn default() -> Self {
        Self {
            np: 10,
            nc: 2,
            feature_weight: 1.0,
            terminal_weight: 10.0,
            effort_v: 1e-6,
            effort_w: 1e-6,
            v_max: 0.5,
            w_max: 1.0,
            margin_px: 10.0,
            margin_fraction: 0.1,
            slack_weight: Some(1e3),
            slack_quadratic: 1.0,
            reference_gain: None,
            sqp_iterations: 1,
            step_tolerance: 1e-5,
            qp_iterations: 50,
            screen_band_px: Some(5.0),
            screen_slots: 24,
            solver: QpSolver::DualActiveSet,
            active_set_iterations: 1000,
        }
    }
}

/// Bound on [`MpcConfig::frame_work`], the worst-case work of one frame.
/// Each size alone has its bound; their product did not (`np = nc = 100`
/// with the other keys at their defaults took 1.9 s a frame, every key at its
/// bound did not finish 3 frames in 120 s). The largest configuration that
/// passes is timed in vs-sim's tests (`tests/hostile.rs`).
pub const MAX_FRAME_WORK: f64 = 1e9;

fn bad(what: &'static str, value: f64, reason: &'static str) -> MpcError {
    MpcError::InvalidParameter {
        what,
        value,
        reason,
    }
}

impl MpcConfig {
    /// The worst-case work of one frame, in multiply-adds up to a constant:
    /// `sqp_iterations x cap x n (n + m)` with `n = 6 nc + np` variables (the
    /// twists and a slack per step), `m = screen_slots + 12 nc` rows (the
    /// screened visibility rows and the twist bounds), and `cap` the QP's
    /// iteration bound: `active_set_iterations` for the dual active set (each
    /// step an `O(n (n + m))` update), `qp_iterations (n + m)` for clarabel
    /// (each interior-point iteration a factorisation of the `(n + m)`-square
    /// KKT system). Bounded by [`MAX_FRAME_WORK`] in [`Self::validate`].
    pub fn frame_work(&self) -> f64 {
        let n = (6 * self.nc + self.np) as f64;
        let m = (self.screen_slots + 12 * self.nc) as f64;
        let cap = match self.solver {
            QpSolver::DualActiveSet => f64::from(self.active_set_iterations),
            QpSolver::Clarabel => f64::from(self.qp_iterations) * (n + m),
        };
        self.sqp_iterations as f64 * cap * n * (n + m)
    }

    /// Checks every field against the domain given in its docs (the margin
    /// against the window in [`crate::Mpc::new`]), and the frame's work
    /// against [`MAX_FRAME_WORK`].
    pub fn validate(&self) -> Result<()> {
        self.validate_fields()?;
        let work = self.frame_work();
        if !(work <= MAX_FRAME_WORK) {
            return Err(bad(
                "frame work (sqp_iterations x QP iterations x the QP's size, MpcConfig::frame_work)",
                work,
                "must be at most 1e9: lower np, nc, sqp_iterations, screen_slots or the QP's iterations",
            ));
        }
        Ok(())
    }

    fn validate_fields(&self) -> Result<()> {
        if !(1..=100).contains(&self.np) {
            return Err(bad("np", self.np as f64, "must be in 1..=100"));
        }
        if !(1..=self.np).contains(&self.nc) {
            return Err(bad("nc", self.nc as f64, "must be in 1..=np"));
        }
        for (what, value) in [
            ("feature_weight", self.feature_weight),
            ("terminal_weight", self.terminal_weight),
            ("effort_v", self.effort_v),
            ("effort_w", self.effort_w),
            ("margin_px", self.margin_px),
            ("slack_quadratic", self.slack_quadratic),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(bad(what, value, "must be finite and >= 0"));
            }
        }
        for (what, value) in [
            ("v_max", self.v_max),
            ("w_max", self.w_max),
            ("step_tolerance", self.step_tolerance),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(bad(what, value, "must be finite and > 0"));
            }
        }
        if !(self.margin_fraction.is_finite() && (0.0..1.0).contains(&self.margin_fraction)) {
            return Err(bad(
                "margin_fraction",
                self.margin_fraction,
                "must be finite and in [0, 1)",
            ));
        }
        if let Some(rho) = self.slack_weight
            && !(rho.is_finite() && rho > 0.0)
        {
            return Err(bad("slack_weight", rho, "must be finite and > 0"));
        }
        if let Some(l) = self.reference_gain
            && !(l.is_finite() && l > 0.0)
        {
            return Err(bad("reference_gain", l, "must be finite and > 0"));
        }
        if !(1..=50).contains(&self.sqp_iterations) {
            return Err(bad(
                "sqp_iterations",
                self.sqp_iterations as f64,
                "must be in 1..=50",
            ));
        }
        if let Some(b) = self.screen_band_px
            && !(b.is_finite() && b >= 0.0)
        {
            return Err(bad("screen_band_px", b, "must be finite and >= 0"));
        }
        if !(1..=10000).contains(&self.screen_slots) {
            return Err(bad(
                "screen_slots",
                self.screen_slots as f64,
                "must be in 1..=10000",
            ));
        }
        if !(1..=500).contains(&self.qp_iterations) {
            return Err(bad(
                "qp_iterations",
                f64::from(self.qp_iterations),
                "must be in 1..=500",
            ));
        }
        if !(1..=100_000).contains(&self.active_set_iterations) {
            return Err(bad(
                "active_set_iterations",
                f64::from(self.active_set_iterations),
                "must be in 1..=100000",
            ));
        }
        if self.solver == QpSolver::DualActiveSet
            && self.slack_weight.is_some()
            && self.slack_quadratic <= 0.0
        {
            return Err(bad(
                "slack_quadratic",
                self.slack_quadratic,
                "must be > 0 with the dual active-set solver and soft rows (a strictly convex QP)",
            ));
        }
        if self.feature_weight + self.terminal_weight <= 0.0 {
            return Err(bad(
                "feature_weight + terminal_weight",
                self.feature_weight + self.terminal_weight,
                "the features must weigh in the cost",
            ));
        }
        Ok(())
    }
}

/// The limits of an arm's joints, for the joint constraints of the horizon.
///
/// Per frame the caller gives the joint positions `q` and the matrix that
/// maps the camera twist to joint velocities, `q_dot = M c_v` (eye-in-hand:
/// `M = eJe^+ eVc`; eye-to-hand, where the MPC's camera twist is the
/// relative motion `c_v = -cVe e_v`: `M = -eJe^+ eVc`), see
/// [`crate::JointState`]. `M` is held over the horizon (the joints are
/// predicted as `q_k = q + tau M sum_{m<k} c_v(m)`). A non-finite position
/// limit (a continuous joint) gives no constraint.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct JointLimits {
    /// Lower position limits, rad (or m); `-inf` for none.
    pub q_min: Vec<f64>,
    /// Upper position limits; `+inf` for none.
    pub q_max: Vec<f64>,
    /// Velocity limits, rad/s (or m/s), finite and > 0.
    pub q_dot_max: Vec<f64>,
}

impl JointLimits {
    /// The number of joints.
    pub fn len(&self) -> usize {
        self.q_dot_max.len()
    }

    /// True for no joint (a free-flying camera).
    pub fn is_empty(&self) -> bool {
        self.q_dot_max.is_empty()
    }

    /// Checks the sizes and the domains: three vectors of one length,
    /// `q_min < q_max` where both are finite, no NaN, velocity limits finite
    /// and > 0.
    pub fn validate(&self) -> Result<()> {
        let n = self.q_dot_max.len();
        for (what, got) in [("q_min", self.q_min.len()), ("q_max", self.q_max.len())] {
            if got != n {
                return Err(MpcError::DimensionMismatch {
                    what,
                    expected: n,
                    got,
                });
            }
        }
        for l in 0..n {
            let (lo, hi, vd) = (self.q_min[l], self.q_max[l], self.q_dot_max[l]);
            if lo.is_nan() || hi.is_nan() || !(lo < hi) {
                return Err(bad("q_min (must be < q_max, not NaN)", lo, "joint limits"));
            }
            if !(vd.is_finite() && vd > 0.0) {
                return Err(bad("q_dot_max", vd, "must be finite and > 0"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        MpcConfig::default().validate().expect("valid");
        let e = MpcConfig {
            nc: 11,
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert!(matches!(e, MpcError::InvalidParameter { what: "nc", .. }));
        let e = MpcConfig {
            v_max: f64::NAN,
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert!(matches!(
            e,
            MpcError::InvalidParameter { what: "v_max", .. }
        ));
        let e = MpcConfig {
            reference_gain: Some(-1.0),
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("reference_gain"));
        for (c, what) in [
            (
                MpcConfig {
                    margin_fraction: 1.0,
                    ..Default::default()
                },
                "margin_fraction",
            ),
            (
                MpcConfig {
                    margin_fraction: -0.1,
                    ..Default::default()
                },
                "margin_fraction",
            ),
            (
                MpcConfig {
                    slack_weight: Some(0.0),
                    ..Default::default()
                },
                "slack_weight",
            ),
            (
                MpcConfig {
                    slack_weight: Some(f64::INFINITY),
                    ..Default::default()
                },
                "slack_weight",
            ),
            (
                MpcConfig {
                    slack_quadratic: f64::NAN,
                    ..Default::default()
                },
                "slack_quadratic",
            ),
        ] {
            let e = c.validate().unwrap_err();
            assert!(
                matches!(e, MpcError::InvalidParameter { what: w, .. } if w == what),
                "{e}"
            );
        }
    }

    #[test]
    fn serde_refuses_unknown_keys() {
        let c: MpcConfig = toml::from_str("np = 20\nnc = 3").expect("parses");
        assert_eq!((c.np, c.nc, c.margin_px), (20, 3, 10.0));
        assert!(toml::from_str::<MpcConfig>("horizon = 3").is_err());
        let c: MpcConfig = toml::from_str("solver = \"clarabel\"").expect("parses");
        assert_eq!(c.solver, QpSolver::Clarabel);
        let c: MpcConfig = toml::from_str("solver = \"dual_active_set\"").expect("parses");
        assert_eq!(c.solver, QpSolver::DualActiveSet);
        assert!(toml::from_str::<MpcConfig>("solver = \"osqp\"").is_err());
    }

    #[test]
    fn joint_limits_are_checked() {
        let ok = JointLimits {
            q_min: vec![-1.0, f64::NEG_INFINITY],
            q_max: vec![1.0, f64::INFINITY],
            q_dot_max: vec![1.0, 2.0],
        };
        ok.validate().expect("valid");
        let short = JointLimits {
            q_min: vec![-1.0],
            ..ok.clone()
        };
        assert!(matches!(
            short.validate(),
            Err(MpcError::DimensionMismatch { what: "q_min", .. })
        ));
        let crossed = JointLimits {
            q_min: vec![1.0, 0.0],
            q_max: vec![-1.0, 1.0],
            ..ok
        };
        assert!(crossed.validate().is_err());
    }
}
