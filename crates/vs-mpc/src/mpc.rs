//! The model of the predictive controller: its parameters, the target, the
//! window and the layout of the QP's constraint rows.

use crate::config::{JointLimits, MpcConfig};
use crate::error::{MpcError, Result, check_finite};
use crate::horizon::twist_index;
use nalgebra::{DMatrix, Point3};
use vs_geom::{CameraIntrinsics, ImageWindow};

/// One joint-position row of the QP: the bound `side` (+1 upper, -1 lower) of
/// joint `joint` at horizon step `step` (1-based).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct JointRow {
    pub step: usize,
    pub joint: usize,
    pub side: f64,
}

/// The predictive controller's model (immutable): the [`MpcConfig`], the
/// target's points, the frame period, the window the features must stay in
/// (made normalized and narrowed by the margin), the joint limits and the
/// layout of the constraints. Its workspace is [`crate::MpcData`].
///
/// The QP's rows, in order (`n` points, `nq` joints):
/// - `4 n Np` visibility rows: for step `k = 1..Np`, point `i`:
///   `x <= x_max`, `-x <= -x_min`, `y <= y_max`, `-y <= -y_min`;
/// - `12 Nc` velocity rows: `+-u_j,c <= v_max` (or `w_max`);
/// - `2 nq Nc` joint-velocity rows: `+-(M u_j)_l <= q_dot_max_l`;
/// - one row per finite joint-position bound and step `k = 1..Np`:
///   `+-(q + tau M sum_{m<k} u(m))_l <= +-q_max_l` (or `q_min_l`);
/// - in the soft QP (`slack_weight`; with clarabel solved when the hard one
///   is infeasible, with the dual active set the QP solved), `Np` rows
///   `-sigma_k <= 0`, the visibility rows of step `k`
///   reading `x - sigma_k <= x_max` and so on (the slacks are its variables
///   after the `6 Nc` twist components).
#[derive(Clone, Debug)]
pub struct Mpc {
    pub(crate) config: MpcConfig,
    pub(crate) o_points: Vec<Point3<f64>>,
    pub(crate) tau: f64,
    pub(crate) camera: CameraIntrinsics,
    pub(crate) window: ImageWindow,
    /// The margin-narrowed window, normalized: `(x_min, x_max, y_min, y_max)`.
    pub(crate) bounds: [f64; 4],
    /// The window itself, normalized, same order.
    pub(crate) window_bounds: [f64; 4],
    /// The margin used, pixels (`margin_px` capped by `margin_fraction`).
    pub(crate) margin_px: f64,
    pub(crate) joints: JointLimits,
    pub(crate) joint_rows: Vec<JointRow>,
}

impl Mpc {
    /// Builds the model: `o_points` the target's points in the object frame
    /// (at least one), `camera` and `window` (pixels) the image the features
    /// must stay in, `tau` the frame period (s, the length of a horizon step),
    /// `joints` the arm's limits (empty for a free-flying camera).
    ///
    /// Errors: an invalid configuration or joint limits, an empty or
    /// non-finite target, bad intrinsics or window, a margin that leaves no
    /// window, a bad period.
    pub fn new(
        config: MpcConfig,
        o_points: Vec<Point3<f64>>,
        camera: CameraIntrinsics,
        window: ImageWindow,
        tau: f64,
        joints: JointLimits,
    ) -> Result<Self> {
        config.validate()?;
        joints.validate()?;
        if o_points.is_empty() {
            return Err(MpcError::DimensionMismatch {
                what: "target points (at least one)",
                expected: 1,
                got: 0,
            });
        }
        for p in &o_points {
            check_finite("target points", p.coords.as_slice())?;
        }
        camera.validate().map_err(|e| MpcError::geom("camera", e))?;
        window.validate().map_err(|e| MpcError::geom("window", e))?;
        if !(tau.is_finite() && tau > 0.0) {
            return Err(MpcError::InvalidParameter {
                what: "tau",
                value: tau,
                reason: "the frame period must be finite and > 0 (s)",
            });
        }
        let half = 0.5 * window.width().min(window.height());
        let m = config.margin_px.min(config.margin_fraction * half);
        if 2.0 * m >= window.width() || 2.0 * m >= window.height() {
            return Err(MpcError::InvalidParameter {
                what: "margin_px",
                value: m,
                reason: "must be less than half the window's width and height",
            });
        }
        let window_bounds = [
            (window.u_min - camera.u0) / camera.px,
            (window.u_max - camera.u0) / camera.px,
            (window.v_min - camera.v0) / camera.py,
            (window.v_max - camera.v0) / camera.py,
        ];
        let bounds = [
            (window.u_min + m - camera.u0) / camera.px,
            (window.u_max - m - camera.u0) / camera.px,
            (window.v_min + m - camera.v0) / camera.py,
            (window.v_max - m - camera.v0) / camera.py,
        ];
        let mut joint_rows = Vec::new();
        for step in 1..=config.np {
            for joint in 0..joints.len() {
                if joints.q_max[joint].is_finite() {
                    joint_rows.push(JointRow {
                        step,
                        joint,
                        side: 1.0,
                    });
                }
                if joints.q_min[joint].is_finite() {
                    joint_rows.push(JointRow {
                        step,
                        joint,
                        side: -1.0,
                    });
                }
            }
        }
        Ok(Self {
            config,
            o_points,
            tau,
            camera,
            window,
            bounds,
            window_bounds,
            margin_px: m,
            joints,
            joint_rows,
        })
    }

    /// The parameters.
    pub fn config(&self) -> &MpcConfig {
        &self.config
    }

    /// The number of target points.
    pub fn n_features(&self) -> usize {
        self.o_points.len()
    }

    /// The number of joints (0 for a free-flying camera).
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }

    /// The frame period, s.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// The window the features must stay in, pixels (before the margin).
    pub fn window(&self) -> &ImageWindow {
        &self.window
    }

    /// The intrinsics converting features to pixels.
    pub fn camera(&self) -> &CameraIntrinsics {
        &self.camera
    }

    /// The margin kept between the features and the window's border, pixels:
    /// `margin_px` capped at `margin_fraction` of the window's smaller
    /// half-size.
    pub fn margin_px(&self) -> f64 {
        self.margin_px
    }

    /// The number of decision variables, `6 Nc` twist components (the QP
    /// has `Np` slack variables more with soft visibility constraints).
    pub fn n_variables(&self) -> usize {
        6 * self.config.nc
    }

    /// The slack variables of the soft QP: one per horizon step.
    pub(crate) fn n_slacks(&self) -> usize {
        self.config.np
    }

    pub(crate) fn n_visibility_rows(&self) -> usize {
        4 * self.o_points.len() * self.config.np
    }

    /// The number of constraint rows of the QP (see the type's docs; the
    /// soft QP has `Np` rows more, its slacks' bounds).
    pub fn n_constraints(&self) -> usize {
        self.n_visibility_rows()
            + 12 * self.config.nc
            + 2 * self.joints.len() * self.config.nc
            + self.joint_rows.len()
    }

    /// How many steps `m < k` apply twist `j`.
    /// The screening band of each visibility row, normalized units (the
    /// band in pixels over the focal length of the row's axis); empty
    /// without screening.
    pub(crate) fn screen_bands(&self) -> Vec<f64> {
        let Some(band) = self.config.screen_band_px else {
            return Vec::new();
        };
        (0..self.n_visibility_rows())
            .map(|r| {
                // row 4 ((k - 1) n + i) + 2 a + side, a = 0 for x
                if (r / 2) % 2 == 0 {
                    band / self.camera.px
                } else {
                    band / self.camera.py
                }
            })
            .collect()
    }

    pub(crate) fn steps_applying(&self, k: usize, j: usize) -> usize {
        (0..k)
            .filter(|&m| twist_index(m, self.config.nc) == j)
            .count()
    }

    /// The structural non-zeros of the constraint matrix: of the hard QP
    /// (`6 Nc` columns), or of the soft one (`Np` slack columns and rows
    /// more).
    pub(crate) fn structure(&self, soft: bool) -> DMatrix<bool> {
        let (n, np, nc, nq) = (
            self.o_points.len(),
            self.config.np,
            self.config.nc,
            self.joints.len(),
        );
        let extra = if soft { self.n_slacks() } else { 0 };
        let mut s = DMatrix::from_element(self.n_constraints() + extra, 6 * nc + extra, false);
        for k in 1..=np {
            let last = twist_index(k - 1, nc);
            for i in 0..n {
                let row = 4 * ((k - 1) * n + i);
                for r in row..row + 4 {
                    for c in 0..6 * (last + 1) {
                        s[(r, c)] = true;
                    }
                    if soft {
                        s[(r, 6 * nc + k - 1)] = true;
                    }
                }
            }
        }
        let mut row = self.n_visibility_rows();
        for c in 0..6 * nc {
            s[(row, c)] = true;
            s[(row + 1, c)] = true;
            row += 2;
        }
        for j in 0..nc {
            for _ in 0..2 * nq {
                for c in 0..6 {
                    s[(row, 6 * j + c)] = true;
                }
                row += 1;
            }
        }
        for jr in &self.joint_rows {
            for j in 0..nc {
                if self.steps_applying(jr.step, j) > 0 {
                    for c in 0..6 {
                        s[(row, 6 * j + c)] = true;
                    }
                }
            }
            row += 1;
        }
        // the slacks' rows, -sigma_k <= 0
        for k in 0..extra {
            s[(row, 6 * nc + k)] = true;
            row += 1;
        }
        s
    }
}
