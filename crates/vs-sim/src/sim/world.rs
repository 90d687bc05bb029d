//! The world the simulator owns: where the camera and the target truly are, and
//! how the commanded velocity moves them.
//!
//! - Free-flying camera: `wMc <- wMc exp(tau v)`, the twist saturated by one
//!   factor (ViSP's `vpSimulatorCamera`), target static in the world.
//! - Eye-in-hand: the arm integrates `q <- q + tau q_dot`; the camera follows
//!   from forward kinematics and the true `eMc`; target static in the base.
//! - Eye-to-hand: the same arm integration; the target follows from FK and the
//!   true `eMo`; the camera is static at the true `bMc`.
//!
//! The controller and the predictor use a second rig built with the perturbed
//! calibration; the world uses the true one.

use crate::error::SimError;
use vs_geom::{Pose, Twist, VelocityTwistMatrix};
use vs_predict::Motion;
use vs_robot::{EyeInHand, EyeToHand, RigData};

/// ViSP's simulated camera limits: 1 m/s and pi/2 rad/s per axis.
pub const FREE_FLYING_V_MAX: f64 = 1.0;
/// See [`FREE_FLYING_V_MAX`].
pub const FREE_FLYING_W_MAX: f64 = core::f64::consts::FRAC_PI_2;

/// What the controller commands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    /// A camera twist (eye-in-hand, free-flying), camera frame: eq (14).
    Camera(Twist),
    /// An effector twist (eye-to-hand), effector frame: eq (15).
    Effector(Twist),
}

/// The true world and the controller's model of the rig.
///
/// For the arms, `b_m_e` caches the forward kinematics at the current `q`, so
/// that a frame costs one FK (after the joints move) plus the FK and Jacobian of
/// the rig's joint-velocity map.
#[derive(Clone, Debug)]
pub enum World {
    /// Free-flying camera.
    FreeFlying {
        /// Camera in the world.
        w_m_c: Pose,
        /// Target in the world.
        w_m_o: Pose,
    },
    /// Camera on the arm.
    EyeInHand {
        /// True rig (world).
        truth: Box<EyeInHand>,
        /// Rig the controller believes (perturbed eMc).
        model: Box<EyeInHand>,
        /// Workspace.
        data: Box<RigData>,
        /// Joint positions.
        q: Vec<f64>,
        /// Joint velocities of the last step.
        q_dot: Vec<f64>,
        /// `bMe(q)`.
        b_m_e: Pose,
        /// Target in the base.
        b_m_o: Pose,
    },
    /// Target on the arm, static camera.
    EyeToHand {
        /// True rig.
        truth: Box<EyeToHand>,
        /// Rig the controller believes (perturbed bMc, eMo).
        model: Box<EyeToHand>,
        /// Workspace.
        data: Box<RigData>,
        /// Joint positions.
        q: Vec<f64>,
        /// Joint velocities of the last step.
        q_dot: Vec<f64>,
        /// `bMe(q)`.
        b_m_e: Pose,
    },
}

impl World {
    /// True cMo now.
    pub fn c_m_o(&self) -> Pose {
        match self {
            World::FreeFlying { w_m_c, w_m_o } => w_m_c.inv_mul(w_m_o),
            World::EyeInHand {
                truth,
                b_m_e,
                b_m_o,
                ..
            } => (b_m_e * &truth.e_m_c).inv_mul(b_m_o),
            World::EyeToHand { truth, b_m_e, .. } => truth.b_m_c.inv_mul(b_m_e) * truth.e_m_o,
        }
    }

    /// The camera in the world frame (for 3D occluders).
    pub fn w_m_c(&self) -> Pose {
        match self {
            World::FreeFlying { w_m_c, .. } => *w_m_c,
            World::EyeInHand { truth, b_m_e, .. } => b_m_e * &truth.e_m_c,
            World::EyeToHand { truth, .. } => truth.b_m_c,
        }
    }

    /// `eVc` as the controller believes it (eye-to-hand law (15)); identity
    /// for the other rigs.
    pub fn e_v_c_model(&self) -> VelocityTwistMatrix {
        match self {
            World::EyeToHand { model, b_m_e, .. } => {
                VelocityTwistMatrix::from_pose(&b_m_e.inv_mul(&model.b_m_c))
            }
            _ => VelocityTwistMatrix::identity(),
        }
    }

    /// Applies the command for `tau` seconds and returns the camera motion the
    /// predictor is told of (camera frame; for eye-to-hand the equivalent
    /// camera motion of the target's).
    ///
    /// - Free-flying camera: the saturated twist held over `tau`
    ///   ([`Motion::Twist`], the camera moved by exactly `exp(tau v)`).
    /// - Arms: the displacement between the joint positions at the start and
    ///   at the end of the frame, through the controller's rig model (its
    ///   calibration), as a robot with joint encoders can report it
    ///   ([`Motion::Displacement`]): eye-in-hand `c0Mc1 = bMc(q0)^-1 bMc(q1)`;
    ///   eye-to-hand, with the camera static and the target moving,
    ///   `c1Mo = c0Mc1^-1 c0Mo`, so `c0Mc1 = c0Mo c1Mo^-1`. The joints move at
    ///   constant velocity during the frame, so the camera's twist is not
    ///   constant; the first-order map `cVe eJe(q) q_dot` at the start would
    ///   leave an O(tau^2) error per frame in the prediction (about 2 px over an
    ///   occlusion of the paper's B experiment).
    pub fn step(&mut self, cmd: &Command, tau: f64) -> Result<Motion, SimError> {
        match (self, cmd) {
            (World::FreeFlying { w_m_c, .. }, Command::Camera(c_v)) => {
                let (v, _) = c_v.saturated(FREE_FLYING_V_MAX, FREE_FLYING_W_MAX);
                *w_m_c = *w_m_c * v.exp(tau);
                Ok(Motion::Twist { c_v: v, tau })
            }
            (
                World::EyeInHand {
                    model,
                    data,
                    q,
                    q_dot,
                    b_m_e,
                    ..
                },
                Command::Camera(c_v),
            ) => {
                model.joint_velocity(data, q, c_v, q_dot)?;
                let b_m_c0 = *b_m_e * model.e_m_c;
                integrate(q, q_dot, tau);
                *b_m_e = model.chain.forward_kinematics(&mut data.chain, q)?;
                let b_m_c1 = *b_m_e * model.e_m_c;
                Ok(Motion::Displacement {
                    c0_m_c1: b_m_c0.inv_mul(&b_m_c1),
                })
            }
            (
                World::EyeToHand {
                    model,
                    data,
                    q,
                    q_dot,
                    b_m_e,
                    ..
                },
                Command::Effector(e_v),
            ) => {
                model.joint_velocity(data, q, e_v, q_dot)?;
                let c_m_o0 = model.b_m_c.inv_mul(b_m_e) * model.e_m_o;
                integrate(q, q_dot, tau);
                *b_m_e = model.chain.forward_kinematics(&mut data.chain, q)?;
                let c_m_o1 = model.b_m_c.inv_mul(b_m_e) * model.e_m_o;
                Ok(Motion::Displacement {
                    c0_m_c1: c_m_o0 * c_m_o1.inverse(),
                })
            }
            (w, c) => Err(SimError::Invalid {
                path: std::path::PathBuf::new(),
                key: "rig".to_string(),
                reason: format!("command {c:?} does not fit rig {}", w.kind()),
            }),
        }
    }

    /// Joint positions (empty for the free-flying camera).
    pub fn q(&self) -> &[f64] {
        match self {
            World::FreeFlying { .. } => &[],
            World::EyeInHand { q, .. } | World::EyeToHand { q, .. } => q,
        }
    }

    /// Joint velocities applied in the last step (empty for the free-flying camera).
    pub fn q_dot(&self) -> &[f64] {
        match self {
            World::FreeFlying { .. } => &[],
            World::EyeInHand { q_dot, .. } | World::EyeToHand { q_dot, .. } => q_dot,
        }
    }

    /// The arm's joint names, base to tip (empty for the free-flying camera).
    pub fn joint_names(&self) -> &[String] {
        match self {
            World::FreeFlying { .. } => &[],
            World::EyeInHand { truth, .. } => truth.chain.joint_names(),
            World::EyeToHand { truth, .. } => truth.chain.joint_names(),
        }
    }

    /// The first joint (base to tip) outside its URDF position limits, if any.
    pub fn limit_violation(&self) -> Option<vs_robot::LimitViolation> {
        match self {
            World::FreeFlying { .. } => None,
            World::EyeInHand { truth, q, .. } => truth.chain.limit_violations(q).next(),
            World::EyeToHand { truth, q, .. } => truth.chain.limit_violations(q).next(),
        }
    }

    /// `free_flying`, `eye_in_hand` or `eye_to_hand`.
    pub fn kind(&self) -> &'static str {
        match self {
            World::FreeFlying { .. } => "free_flying",
            World::EyeInHand { .. } => "eye_in_hand",
            World::EyeToHand { .. } => "eye_to_hand",
        }
    }
}

fn integrate(q: &mut [f64], q_dot: &[f64], tau: f64) {
    for (qi, vi) in q.iter_mut().zip(q_dot) {
        *qi += tau * vi;
    }
}
