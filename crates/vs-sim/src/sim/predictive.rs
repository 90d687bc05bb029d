//! The predictive controller in the loop (`[control] law = "mpc"`, options
//! in `[mpc]`): vs-mpc's [`Mpc`] on the estimator's pose model, with the
//! frame's IBVS twist as its fallback, for the three rigs.
//!
//! The MPC plans the camera twist `c_v` (camera frame). Free-flying and
//! eye-in-hand cameras apply it; eye-to-hand, where the camera is static and
//! `c_v` is the relative motion of the target, the effector is commanded
//! `e_v = -eVc c_v` (the sign of (15)'s prediction, `c_v = -cVe e_v`), and
//! the IBVS fallback `e_v` is seen by the MPC as `c_v = -cVe e_v`. On the
//! arms the joint rows use `q_dot = M c_v` with `M` the rig model's
//! joint-velocity map at the current `q` (eye-in-hand `eJe^+ eVc`,
//! eye-to-hand `-eJe^+ eVc`), taken column by column from the rig.

use crate::error::SimError;
use crate::record::log::Horizon;
use crate::sim::world::{Command, World};
use nalgebra::{DMatrix, Point3};
use std::path::Path;
use vs_geom::{CameraIntrinsics, ImagePoint, ImageWindow, Pose, Twist, VelocityTwistMatrix};
use vs_mpc::{JointLimits, JointState, Mpc, MpcConfig, MpcData, MpcInput, MpcOutcome};

/// A velocity limit the URDF does not give is taken as this, rad/s (m/s):
/// a bound the MPC's rows need finite, far above any velocity it plans.
const UNBOUNDED_JOINT_VELOCITY: f64 = 1e3;

/// The size of the unit twists that probe the rig's joint-velocity map
/// (m/s, rad/s): far below the joints' velocity limits, so that the map's
/// one velocity-limit factor is 1 and the probe reads the linear map
/// (damped least squares is linear in the twist).
const PROBE: f64 = 1e-3;

/// What the predictive controller did over a run.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct MpcRunStats {
    /// Frames on which the MPC's twist was applied.
    pub solved_frames: usize,
    /// Frames on which the IBVS fallback was applied.
    pub fallback_frames: usize,
    /// Why the first fallback happened.
    pub first_fallback: Option<String>,
}

/// What the predictive controller is given each frame.
#[derive(Clone, Copy, Debug)]
pub struct MpcFrame<'a> {
    /// The estimator's pose model `cMo_m` (none: the scheme predicts in the
    /// image, and the IBVS law drives).
    pub c_m_o_model: Option<Pose>,
    /// The running task's desired features.
    pub s_star: &'a [ImagePoint],
    /// The features the law used this frame.
    pub s_current: &'a [ImagePoint],
    /// The running task's index (a new task resets the warm start).
    pub task: usize,
    /// The IBVS law's twist of this frame, the fallback (`c_v` for the
    /// cameras, `e_v` eye-to-hand).
    pub ibvs_twist: &'a Twist,
}

/// The model of the predictive controller of a run.
#[derive(Clone, Debug)]
pub struct Predictive {
    mpc: Mpc,
}

/// Its per-run workspace and counters.
#[derive(Debug)]
pub struct PredictiveData {
    data: MpcData,
    m: DMatrix<f64>,
    q: Vec<f64>,
    q_dot: Vec<f64>,
    /// Frames on which the MPC solved.
    pub solved: usize,
    /// Frames on which it fell back to the IBVS twist.
    pub fallbacks: usize,
    /// The first fallback's reason, for the summary.
    pub first_fallback: Option<String>,
    task: usize,
    /// Whether the last command was the MPC's own plan (not a fallback).
    planned: bool,
}

impl PredictiveData {
    /// Whether the last command was the MPC's own plan: then
    /// [`Predictive::planned_feature`] reads that plan.
    pub fn planned_now(&self) -> bool {
        self.planned
    }
}

fn joint_limits(world: &World) -> JointLimits {
    let chain = match world {
        World::FreeFlying { .. } => return JointLimits::default(),
        World::EyeInHand { model, .. } => &model.chain,
        World::EyeToHand { model, .. } => &model.chain,
    };
    let mut limits = JointLimits::default();
    for (p, &v) in chain.position_limits().iter().zip(chain.velocity_limits()) {
        let (lo, hi) = p.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        limits.q_min.push(lo);
        limits.q_max.push(hi);
        limits.q_dot_max.push(if v.is_finite() && v > 0.0 {
            v
        } else {
            UNBOUNDED_JOINT_VELOCITY
        });
    }
    limits
}

impl Predictive {
    /// The MPC of a scenario: `config` its `[mpc]` options, the target's
    /// points, the intrinsics the controller believes, the sensor's window,
    /// the period and the arm's limits from the world's rig model.
    pub fn new(
        config: MpcConfig,
        o_points: Vec<Point3<f64>>,
        camera: CameraIntrinsics,
        window: ImageWindow,
        tau: f64,
        world: &World,
        path: &Path,
    ) -> Result<Self, SimError> {
        let mpc =
            Mpc::new(config, o_points, camera, window, tau, joint_limits(world)).map_err(|e| {
                SimError::Invalid {
                    path: path.to_path_buf(),
                    key: "mpc".to_string(),
                    reason: e.to_string(),
                }
            })?;
        Ok(Self { mpc })
    }

    /// A fresh workspace.
    pub fn data(&self) -> Result<PredictiveData, SimError> {
        let nq = self.mpc.n_joints();
        Ok(PredictiveData {
            data: MpcData::new(&self.mpc).map_err(|e| SimError::Invalid {
                path: std::path::PathBuf::new(),
                key: "mpc".to_string(),
                reason: e.to_string(),
            })?,
            m: DMatrix::zeros(nq, 6),
            q: vec![0.0; nq],
            q_dot: vec![0.0; nq],
            solved: 0,
            fallbacks: 0,
            first_fallback: None,
            task: 0,
            planned: false,
        })
    }

    /// The frame's command: the MPC's twist, or the IBVS law's
    /// (`ibvs_twist`: `c_v` for the cameras, `e_v` eye-to-hand) when the MPC
    /// falls back (no pose model, infeasible, solver failure).
    pub fn command(
        &self,
        d: &mut PredictiveData,
        world: &mut World,
        frame: &MpcFrame<'_>,
    ) -> Command {
        let MpcFrame {
            c_m_o_model,
            s_star,
            s_current,
            task,
            ibvs_twist,
        } = *frame;
        if task != d.task {
            d.task = task;
            d.data.reset();
        }
        let eye_to_hand = matches!(world, World::EyeToHand { .. });
        let e_v_c = world.e_v_c_model();
        // the IBVS twist as the camera motion the MPC plans
        let fallback = if eye_to_hand {
            e_v_c.inverse().apply(ibvs_twist).scaled(-1.0)
        } else {
            *ibvs_twist
        };
        d.planned = false;
        let c_v = match c_m_o_model {
            None => {
                d.fallbacks += 1;
                d.first_fallback.get_or_insert_with(|| {
                    "no pose model (the scheme predicts in the image)".into()
                });
                fallback
            }
            Some(c_m_o) => {
                let joints_ok = self.joint_map(d, world, &e_v_c);
                if d.q.len() == world.q().len() {
                    d.q.copy_from_slice(world.q());
                }
                let joints = (self.mpc.n_joints() > 0 && joints_ok).then_some(JointState {
                    q: &d.q,
                    q_dot_from_c_v: &d.m,
                });
                let input = MpcInput {
                    c_m_o,
                    s_star,
                    s_current: Some(s_current),
                    joints,
                };
                let out = self.mpc.control(&mut d.data, &input, &fallback);
                match out.outcome {
                    MpcOutcome::Solved(_) => {
                        d.solved += 1;
                        d.planned = true;
                    }
                    MpcOutcome::Fallback(e) => {
                        d.fallbacks += 1;
                        d.first_fallback.get_or_insert_with(|| e.to_string());
                    }
                }
                out.c_v
            }
        };
        if eye_to_hand {
            Command::Effector(e_v_c.apply(&c_v).scaled(-1.0))
        } else {
            Command::Camera(c_v)
        }
    }

    /// Fills `M` (`q_dot = M c_v`) from the rig model at the current `q`;
    /// false when the rig refuses (then the MPC runs without joint state and
    /// falls back).
    fn joint_map(
        &self,
        d: &mut PredictiveData,
        world: &mut World,
        e_v_c: &VelocityTwistMatrix,
    ) -> bool {
        for c in 0..6 {
            let mut x = nalgebra::Vector6::zeros();
            x[c] = PROBE;
            let c_v = Twist::from_vector6(&x);
            let ok = match world {
                World::FreeFlying { .. } => return true,
                World::EyeInHand { model, data, q, .. } => {
                    model.joint_velocity(data, q, &c_v, &mut d.q_dot).is_ok()
                }
                World::EyeToHand { model, data, q, .. } => {
                    let e_v = e_v_c.apply(&c_v).scaled(-1.0);
                    model.joint_velocity(data, q, &e_v, &mut d.q_dot).is_ok()
                }
            };
            if !ok {
                return false;
            }
            for l in 0..d.q_dot.len() {
                d.m[(l, c)] = d.q_dot[l] / PROBE;
            }
        }
        true
    }

    /// Feature `i` as the last plan predicts it at horizon step `k`.
    pub fn planned_feature(d: &PredictiveData, k: usize, i: usize) -> Option<ImagePoint> {
        d.data.predicted_feature(k, i)
    }

    /// The run's counters.
    pub fn stats(d: &PredictiveData) -> MpcRunStats {
        MpcRunStats {
            solved_frames: d.solved,
            fallback_frames: d.fallbacks,
            first_fallback: d.first_fallback.clone(),
        }
    }

    /// The prediction horizon.
    pub fn horizon(&self) -> usize {
        self.mpc.config().np
    }

    /// The last plan of frame `k` (time `t`) as the log keeps it for
    /// `[output] mpc_horizons`: the `Np` predicted steps of the `n` features
    /// (NaN where the plan has no prediction).
    pub fn horizon_log(&self, d: &PredictiveData, k: usize, t: f64, n: usize) -> Horizon {
        Horizon {
            k,
            t,
            steps: (1..=self.horizon())
                .map(|j| {
                    (0..n)
                        .map(|i| {
                            Self::planned_feature(d, j, i)
                                .unwrap_or(ImagePoint::new(f64::NAN, f64::NAN))
                        })
                        .collect()
                })
                .collect(),
        }
    }
}
