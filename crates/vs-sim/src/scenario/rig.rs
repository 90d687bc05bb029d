//! `[target]`, `[[task]]` and `[rig]`: the target's points and initial poses,
//! the desired poses, and the robot (or none) carrying the camera or the
//! target.

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// The target: its points in the object frame and its initial poses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Object points `oP_i`, m (at least 1; 3 or more for the pose correction).
    #[serde(deserialize_with = "crate::scenario::exact::vec_of")]
    pub points: Vec<[f64; 3]>,
    /// True initial pose `x(t0)` = cMo as `(t, theta u)`.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub c_m_o: [f64; 6],
    /// Initial model `x_m(t0)` = cMo_m as `(t, theta u)`.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub model_c_m_o: [f64; 6],
}

impl TargetSpec {
    /// The points as nalgebra points.
    pub fn o_points(&self) -> Vec<Point3<f64>> {
        self.points
            .iter()
            .map(|p| Point3::new(p[0], p[1], p[2]))
            .collect()
    }
}

/// One task: the desired pose of the target in the camera frame; the desired
/// features `s*` and depths `Z*` are its projection.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// Desired cMo as `(t, theta u)`.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub desired_c_m_o: [f64; 6],
}

/// The robot (or none) carrying the camera or the target.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RigSpec {
    /// A free-flying camera that moves exactly as commanded, as ViSP's
    /// `vpSimulatorCamera`: `wMc <- wMc exp(tau v)`, the twist saturated by one
    /// factor (1 m/s, pi/2 rad/s per axis).
    #[default]
    FreeFlying,
    /// A camera on the arm's tip.
    EyeInHand {
        /// URDF: a bundled name (`ur5`, `panda`, `iiwa14`, `jaco2`) or a path
        /// relative to the scenario file.
        robot: String,
        /// Base link of the chain.
        base_link: String,
        /// Tip link of the chain (the effector E).
        tip_link: String,
        /// Initial joint positions.
        q0: Vec<f64>,
        /// Hand-eye calibration eMc as `(t, theta u)`.
        #[serde(deserialize_with = "crate::scenario::exact::array")]
        e_m_c: [f64; 6],
    },
    /// A static camera watching a target carried by the arm.
    EyeToHand {
        /// URDF (see `EyeInHand::robot`).
        robot: String,
        /// Base link.
        base_link: String,
        /// Tip link (the effector E).
        tip_link: String,
        /// Initial joint positions.
        q0: Vec<f64>,
        /// Target on the effector, eMo as `(t, theta u)`. The static camera bMc is
        /// placed so that the target is at `target.c_m_o` at `q0`.
        #[serde(deserialize_with = "crate::scenario::exact::array")]
        e_m_o: [f64; 6],
    },
}

/// Reads `[rig]`, refusing keys that its `kind` does not take: serde accepts
/// (and ignores) them beside a unit variant such as `free_flying`.
pub(super) fn rig_spec<'de, D: serde::Deserializer<'de>>(d: D) -> Result<RigSpec, D::Error> {
    use serde::de::Error as _;
    let table = toml::Table::deserialize(d)?;
    if table.get("kind").and_then(toml::Value::as_str) == Some("free_flying")
        && let Some(extra) = table.keys().find(|k| k.as_str() != "kind")
    {
        return Err(D::Error::custom(format!(
            "`kind = \"free_flying\"` takes no other key, found `{extra}` (an arm needs \
                 `kind = \"eye_in_hand\"` or `\"eye_to_hand\"`)"
        )));
    }
    RigSpec::deserialize(toml::Value::Table(table)).map_err(D::Error::custom)
}

impl RigSpec {
    /// `free_flying`, `eye_in_hand` or `eye_to_hand`.
    pub fn kind(&self) -> &'static str {
        match self {
            RigSpec::FreeFlying => "free_flying",
            RigSpec::EyeInHand { .. } => "eye_in_hand",
            RigSpec::EyeToHand { .. } => "eye_to_hand",
        }
    }
}
