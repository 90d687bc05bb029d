//! The per-frame assembly of the QP: the inputs checked, the feature
//! bounds, the output offset and the reference, the linear rows, the
//! linearisation of the prediction (module docs of `solve`) and the soft QP.

use crate::data::{MpcData, MpcInput};
use crate::error::{MpcError, Result, check_finite};
use crate::mpc::Mpc;
use crate::qp::QpWorkspace;

impl Mpc {
    pub(crate) fn step_weight(&self, k: usize) -> f64 {
        if k == self.config.np {
            self.config.terminal_weight
        } else {
            self.config.feature_weight
        }
    }

    pub(crate) fn check_input(&self, data: &mut MpcData, input: &MpcInput<'_>) -> Result<()> {
        let n = self.o_points.len();
        if !input.c_m_o.is_finite() {
            return Err(MpcError::NonFinite {
                what: "pose model cMo_m",
                index: 0,
                value: f64::NAN,
            });
        }
        if input.s_star.len() != n {
            return Err(MpcError::DimensionMismatch {
                what: "desired features",
                expected: n,
                got: input.s_star.len(),
            });
        }
        for (i, s) in input.s_star.iter().enumerate() {
            check_finite("desired features", &[s.x, s.y]).map_err(|_| MpcError::NonFinite {
                what: "desired features",
                index: i,
                value: if s.x.is_finite() { s.y } else { s.x },
            })?;
        }
        if let Some(cur) = input.s_current {
            if cur.len() != n {
                return Err(MpcError::DimensionMismatch {
                    what: "current features",
                    expected: n,
                    got: cur.len(),
                });
            }
            for (i, s) in cur.iter().enumerate() {
                if !s.is_finite() {
                    return Err(MpcError::NonFinite {
                        what: "current features",
                        index: i,
                        value: if s.x.is_finite() { s.y } else { s.x },
                    });
                }
            }
        }
        let nq = self.joints.len();
        if nq > 0 {
            let j = input.joints.ok_or(MpcError::DimensionMismatch {
                what: "joint state (the model has joints)",
                expected: nq,
                got: 0,
            })?;
            if j.q.len() != nq {
                return Err(MpcError::DimensionMismatch {
                    what: "joint positions",
                    expected: nq,
                    got: j.q.len(),
                });
            }
            let m = j.q_dot_from_c_v;
            if m.nrows() != nq || m.ncols() != 6 {
                return Err(MpcError::DimensionMismatch {
                    what: "joint map M (nq x 6), rows x cols as rows * 6 + cols",
                    expected: nq * 6 + 6,
                    got: m.nrows() * 6 + m.ncols(),
                });
            }
            check_finite("joint positions", j.q)?;
            check_finite("joint map M", m.as_slice())?;
            data.q.copy_from_slice(j.q);
            data.m.copy_from(m);
        }
        Ok(())
    }

    /// widened where the feature's desired position lies in the margin (up
    /// to the window itself), so that the goal is always admissible: a
    /// margin that excluded `s*` would hold the servo away from it (the
    /// campaign's windows of half-size 0.10 have the paper's `s*` on their
    /// border).
    pub(crate) fn feature_bounds(&self, data: &mut MpcData, s_star: &[vs_geom::ImagePoint]) {
        let [x_lo, x_hi, y_lo, y_hi] = self.bounds;
        let [wx_lo, wx_hi, wy_lo, wy_hi] = self.window_bounds;
        for (b, s) in data.bounds.iter_mut().zip(s_star) {
            *b = [
                x_lo.min(s.x.max(wx_lo)),
                x_hi.max(s.x.min(wx_hi)),
                y_lo.min(s.y.max(wy_lo)),
                y_hi.max(s.y.min(wy_hi)),
            ];
        }
    }

    /// Fills the rows that do not depend on the linearisation (velocity and
    /// joint rows), once per frame.
    #[inline(never)]
    pub(crate) fn fill_linear_rows(&self, data: &mut MpcData) {
        let (nc, nq, tau) = (self.config.nc, self.joints.len(), self.tau);
        let qp = &mut data.qp;
        let mut row = self.n_visibility_rows();
        for c in 0..6 * nc {
            let max = if c % 6 < 3 {
                self.config.v_max
            } else {
                self.config.w_max
            };
            for side in [1.0, -1.0] {
                for cc in 0..6 * nc {
                    qp.a[(row, cc)] = 0.0;
                }
                qp.a[(row, c)] = side;
                qp.b[row] = max;
                row += 1;
            }
        }
        for j in 0..nc {
            for l in 0..nq {
                for side in [1.0, -1.0] {
                    for cc in 0..6 * nc {
                        qp.a[(row, cc)] = 0.0;
                    }
                    for c in 0..6 {
                        qp.a[(row, 6 * j + c)] = side * data.m[(l, c)];
                    }
                    qp.b[row] = self.joints.q_dot_max[l];
                    row += 1;
                }
            }
        }
        for jr in &self.joint_rows {
            let l = jr.joint;
            for j in 0..nc {
                let count = self.steps_applying(jr.step, j) as f64;
                for c in 0..6 {
                    qp.a[(row, 6 * j + c)] = jr.side * tau * count * data.m[(l, c)];
                }
            }
            let bound = if jr.side > 0.0 {
                self.joints.q_max[l]
            } else {
                self.joints.q_min[l]
            };
            // side (q + tau M sum u) <= side bound
            qp.b[row] = jr.side * (bound - data.q[l]);
            row += 1;
        }
    }

    /// The soft QP from the hard one (its data at the same linearisation):
    /// the same `P`, `q`, rows and bounds on the twists, a slack `sigma_k`
    /// per step in every visibility row of the step
    /// (`x - sigma_k <= x_max`, ...), the rows `-sigma_k <= 0`, and the cost
    /// `rho sigma_k + beta sigma_k^2` (`P` holds `2 beta`).
    #[inline(never)]
    pub(crate) fn fill_soft(&self, hard: &QpWorkspace, soft: &mut QpWorkspace, rho: f64) {
        let (nx, n, np) = (hard.n, self.o_points.len(), self.config.np);
        soft.p.view_mut((0, 0), (nx, nx)).copy_from(&hard.p);
        soft.q[..nx].copy_from_slice(&hard.q);
        soft.a.view_mut((0, 0), (hard.m, nx)).copy_from(&hard.a);
        soft.b[..hard.m].copy_from_slice(&hard.b);
        for k in 0..np {
            let c = nx + k;
            soft.p[(c, c)] = 2.0 * self.config.slack_quadratic;
            soft.q[c] = rho;
            for r in 4 * k * n..4 * (k + 1) * n {
                soft.a[(r, c)] = -1.0;
            }
            soft.a[(hard.m + k, c)] = -1.0;
            soft.b[hard.m + k] = 0.0;
        }
    }

    /// Fills `P`, `q` and the visibility rows from the prediction at
    /// `data.u` and its Jacobian.
    #[inline(never)]
    pub(crate) fn fill_linearisation(&self, data: &mut MpcData) {
        let n = self.o_points.len();
        let nx = 6 * self.config.nc;
        let h = &data.horizon;
        // e_w = sqrt(w) (e - G U), g_w = sqrt(w) G
        for k in 1..=self.config.np {
            let sw = self.step_weight(k).sqrt();
            for i in 0..n {
                let [x_lo, x_hi, y_lo, y_hi] = data.bounds[i];
                let row = 2 * ((k - 1) * n + i);
                let p = h.point(k, i);
                let s = [p.x + data.offset[2 * i], p.y + data.offset[2 * i + 1]];
                for a in 0..2 {
                    let mut gu = 0.0;
                    for c in 0..nx {
                        let g = h.g[(row + a, c)];
                        gu += g * data.u[c];
                        data.g_w[(row + a, c)] = sw * g;
                    }
                    // the linearisation's constant at x = 0
                    let c0 = s[a] - gu;
                    data.e_w[row + a] = sw * (c0 - data.reference[row + a]);
                    let (lo, hi) = if a == 0 { (x_lo, x_hi) } else { (y_lo, y_hi) };
                    let vr = 4 * ((k - 1) * n + i) + 2 * a;
                    for c in 0..nx {
                        let g = h.g[(row + a, c)];
                        data.qp.a[(vr, c)] = g;
                        data.qp.a[(vr + 1, c)] = -g;
                    }
                    data.qp.b[vr] = hi - c0;
                    data.qp.b[vr + 1] = c0 - lo;
                }
            }
        }
        // P = 2 G_w^T G_w, symmetric: the upper triangle's dot products
        // (those of nalgebra's `gemm_tr`, in its order), mirrored
        let rows = data.g_w.nrows();
        let g_w = data.g_w.as_slice();
        for c in 0..nx {
            for r in 0..=c {
                let v = 2.0
                    * dot8(
                        &g_w[r * rows..(r + 1) * rows],
                        &g_w[c * rows..(c + 1) * rows],
                    );
                data.qp.p[(r, c)] = v;
                data.qp.p[(c, r)] = v;
            }
        }
        for c in 0..nx {
            let r = if c % 6 < 3 {
                self.config.effort_v
            } else {
                self.config.effort_w
            };
            data.qp.p[(c, c)] += 2.0 * r;
        }
        // q = 2 G_w^T e_w (nalgebra's `gemv_tr`, in its order)
        for (c, q) in data.qp.q.iter_mut().enumerate().take(nx) {
            *q = 2.0 * dot8(&g_w[c * rows..(c + 1) * rows], data.e_w.as_slice());
        }
    }

    pub(crate) fn clip_to_bounds(&self, u: &mut [f64]) {
        for (c, v) in u.iter_mut().enumerate() {
            let max = if c % 6 < 3 {
                self.config.v_max
            } else {
                self.config.w_max
            };
            *v = v.clamp(-max, max);
        }
    }

    /// The output offset `d = s - s_model(0)` (zero without current
    /// features) and the reference `r_k` over the horizon.
    #[inline(never)]
    pub(crate) fn offset_and_reference(&self, data: &mut MpcData, input: &MpcInput<'_>) {
        let n = self.o_points.len();
        for i in 0..n {
            let (dx, dy) = match input.s_current {
                Some(cur) => {
                    let p = data.horizon.point(0, i);
                    (cur[i].x - p.x, cur[i].y - p.y)
                }
                None => (0.0, 0.0),
            };
            data.offset[2 * i] = dx;
            data.offset[2 * i + 1] = dy;
        }
        for k in 1..=self.config.np {
            let decay = match self.config.reference_gain {
                Some(l) => (-l * k as f64 * self.tau).exp(),
                None => 0.0,
            };
            for i in 0..n {
                let row = 2 * ((k - 1) * n + i);
                let star = input.s_star[i];
                let now = data.horizon.point(0, i);
                let now = [now.x + data.offset[2 * i], now.y + data.offset[2 * i + 1]];
                data.reference[row] = star.x + decay * (now[0] - star.x);
                data.reference[row + 1] = star.y + decay * (now[1] - star.y);
            }
        }
    }
}

/// `x . y` summed as nalgebra's `dot` on dynamic vectors sums it (eight
/// accumulators over blocks of eight, combined as `(a0 + a4) + (a1 + a5) +
/// ...`, then the remainder in order), so that the results are those of
/// its `gemm_tr` and `gemv_tr` to the bit, on contiguous slices the compiler
/// can vectorise.
fn dot8(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 8];
    let (xc, yc) = (x.chunks_exact(8), y.chunks_exact(8));
    let (xr, yr) = (xc.remainder(), yc.remainder());
    for (a, b) in xc.zip(yc) {
        for l in 0..8 {
            acc[l] += a[l] * b[l];
        }
    }
    let mut res = 0.0;
    res += acc[0] + acc[4];
    res += acc[1] + acc[5];
    res += acc[2] + acc[6];
    res += acc[3] + acc[7];
    for (a, b) in xr.iter().zip(yr) {
        res += a * b;
    }
    res
}
