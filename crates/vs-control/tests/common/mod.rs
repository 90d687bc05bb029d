//! Shared fixtures of the integration tests: the paper's target and poses, and
//! a free-flying camera moved by the exact exponential map.
#![allow(dead_code, clippy::expect_used)]

use nalgebra::Point3;
use vs_control::{ControlOutput, Ibvs, IbvsConfig, IbvsData, Mount, Status, StopRule, Task};
use vs_geom::{FeatureState, ImagePoint, Pose, project_points};

/// The paper's eye-in-hand target (a 10 cm square), its initial pose x(t0)
/// and its desired pose (Z* = 0.5 m).
// each test binary compiles this module and uses only part of it
#[allow(unused_imports)]
pub use vs_testkit::fixtures::{square, x_desired as c_m_o_desired, x_true as c_m_o_initial};

/// The features of arrays of structs, of one length by construction.
pub fn features(s: &[ImagePoint], z: &[f64], measured: &[bool]) -> FeatureState {
    FeatureState::from_points(s, z, measured).expect("one length")
}

pub fn task_at(c_m_o_star: &Pose, o_points: &[Point3<f64>]) -> Task {
    Task::from_pose(c_m_o_star, o_points).expect("in front")
}

/// A recorded eye-in-hand run.
pub struct Run {
    pub outputs: Vec<ControlOutput>,
    pub poses: Vec<Pose>,
}

/// Servoes a free-flying camera with exact motion, `cMo <- exp(-tau v^) cMo`,
/// every feature measured, for at most `frames` frames or until finished.
pub fn fly(ibvs: &Ibvs, o_points: &[Point3<f64>], c_m_o0: Pose, tau: f64, frames: usize) -> Run {
    let n = o_points.len();
    let mut data = IbvsData::new(ibvs);
    let mut s = vec![ImagePoint::default(); n];
    let mut z = vec![0.0; n];
    let measured = vec![true; n];
    let mut state = FeatureState::new(n);
    let mut c_m_o = c_m_o0;
    let mut run = Run {
        outputs: Vec::new(),
        poses: Vec::new(),
    };
    for k in 0..frames {
        project_points(&c_m_o, o_points, &mut s, &mut z).expect("in front");
        state.fill_from(&s, &z, &measured).expect("one length");
        let out = ibvs
            .control(&mut data, state.view(), k as f64 * tau, Mount::EyeInHand)
            .expect("valid inputs");
        run.outputs.push(out);
        run.poses.push(c_m_o);
        if matches!(out.status, Status::Finished(_)) {
            break;
        }
        c_m_o = out.twist.exp(tau).inverse() * c_m_o;
    }
    run
}

/// A configuration without saturation (to see the law's own rate).
pub fn unsaturated(config: IbvsConfig) -> IbvsConfig {
    IbvsConfig {
        v_max: 0.0,
        w_max: 0.0,
        ..config
    }
}

pub fn stop_rule(eps: f64) -> StopRule {
    StopRule {
        eps,
        frames: 1,
        max_iterations: 100_000,
        diverge_above: 10.0,
        require_measured: false,
    }
}
