//! Building a run's world from its scenario: the free camera, or the arm
//! from its URDF with the true and the perturbed (model) calibration.

use crate::error::SimError;
use crate::scenario::{RigSpec, Scenario};
use crate::sim::world::World;
use std::path::Path;
use vs_geom::Pose;
use vs_robot::{BundledRobot, Chain, EyeInHand, EyeToHand, RigData, perturb_pose};

/// Seed offsets so that each use of the run's seed draws its own stream.
const SEED_CALIBRATION: u64 = 0x0C41_1B8A;

/// A [`SimError::Invalid`] naming the scenario file and `key`.
pub(crate) fn invalid(path: &Path, key: &str, reason: impl ToString) -> SimError {
    SimError::Invalid {
        path: path.to_path_buf(),
        key: key.to_string(),
        reason: reason.to_string(),
    }
}

/// Loads a robot's chain: a bundled robot (`ur5`, `panda`, `iiwa14`, `jaco2`,
/// compiled into vs-robot, no file read) or a URDF path relative to the
/// scenario's directory.
fn load_chain(robot: &str, scenario_path: &Path, base: &str, tip: &str) -> vs_robot::Result<Chain> {
    match BundledRobot::from_name(robot) {
        Some(b) => b.chain_between(base, tip),
        None => {
            let file = scenario_path
                .parent()
                .unwrap_or_else(|| Path::new("."))
                .join(robot);
            Chain::from_urdf_file(&file, base, tip)
        }
    }
}

/// Places the world from the scenario: the free camera at the origin and the
/// target at `c_m_o0`; the arm at `q0` with the target (eye-in-hand) or the
/// camera (eye-to-hand) placed so that the target is at `c_m_o0`.
pub(crate) fn build_world(
    scn: &Scenario,
    path: &Path,
    c_m_o0: &Pose,
    seed: u64,
) -> Result<World, SimError> {
    let cal = &scn.calibration;
    let load = |robot: &str, base: &str, tip: &str| -> Result<Chain, SimError> {
        load_chain(robot, path, base, tip).map_err(|e| invalid(path, "rig.robot", e))
    };
    match &scn.rig {
        RigSpec::FreeFlying => Ok(World::FreeFlying {
            w_m_c: Pose::identity(),
            w_m_o: *c_m_o0,
        }),
        RigSpec::EyeInHand {
            robot,
            base_link,
            tip_link,
            q0,
            e_m_c,
        } => {
            let chain = load(robot, base_link, tip_link)?;
            let e_m_c = Pose::from_vector6(e_m_c).map_err(|e| invalid(path, "rig.e_m_c", e))?;
            let e_m_c_model = perturb_pose(
                &e_m_c,
                cal.e_m_c.translation,
                cal.e_m_c.rotation,
                seed ^ SEED_CALIBRATION,
            )
            .map_err(|e| invalid(path, "calibration.e_m_c", e))?;
            let truth = EyeInHand::new(chain.clone(), e_m_c);
            let model = EyeInHand::new(chain.clone(), e_m_c_model);
            let mut data = RigData::new(&chain);
            let b_m_c = truth
                .b_m_c(&mut data, q0)
                .map_err(|e| invalid(path, "rig.q0", e))?;
            Ok(World::EyeInHand {
                truth: Box::new(truth),
                model: Box::new(model),
                data: Box::new(data),
                q: q0.clone(),
                q_dot: vec![0.0; q0.len()],
                b_m_e: b_m_c * e_m_c.inverse(),
                b_m_o: b_m_c * *c_m_o0,
            })
        }
        RigSpec::EyeToHand {
            robot,
            base_link,
            tip_link,
            q0,
            e_m_o,
        } => {
            let chain = load(robot, base_link, tip_link)?;
            let e_m_o = Pose::from_vector6(e_m_o).map_err(|e| invalid(path, "rig.e_m_o", e))?;
            let mut data = RigData::new(&chain);
            let b_m_e = chain
                .forward_kinematics(&mut data.chain, q0)
                .map_err(|e| invalid(path, "rig.q0", e))?;
            let b_m_c = b_m_e * e_m_o * c_m_o0.inverse();
            let e_m_o_model = perturb_pose(
                &e_m_o,
                cal.e_m_o.translation,
                cal.e_m_o.rotation,
                seed ^ SEED_CALIBRATION,
            )
            .map_err(|e| invalid(path, "calibration.e_m_o", e))?;
            let b_m_c_model = perturb_pose(
                &b_m_c,
                cal.b_m_c.translation,
                cal.b_m_c.rotation,
                (seed ^ SEED_CALIBRATION).wrapping_add(1),
            )
            .map_err(|e| invalid(path, "calibration.b_m_c", e))?;
            let truth = EyeToHand::new(chain.clone(), b_m_c, e_m_o);
            let model = EyeToHand::new(chain, b_m_c_model, e_m_o_model);
            Ok(World::EyeToHand {
                truth: Box::new(truth),
                model: Box::new(model),
                data: Box::new(data),
                q: q0.clone(),
                q_dot: vec![0.0; q0.len()],
                b_m_e,
            })
        }
    }
}
