//! The robot models bundled with the crate (`robots/`, copied byte for byte
//! from their upstream repositories with their licences; see
//! `robots/SOURCES.md`).

use crate::chain::Chain;
use crate::error::Result;
use std::path::PathBuf;

/// The directory holding the bundled URDFs, `SOURCES.md` and `licenses/`.
pub fn robots_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/robots"))
}

/// A bundled robot with its suggested base and tip links (`robots/SOURCES.md`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BundledRobot {
    /// Universal Robots UR5, 6 revolute joints, `base_link` -> `tool0`.
    Ur5,
    /// Franka Emika Panda, 7 revolute joints, `panda_link0` -> `panda_hand_tcp`.
    Panda,
    /// KUKA LBR iiwa 14 R820, 7 revolute joints, `iiwa_link_0` -> `iiwa_link_ee`.
    Iiwa14,
    /// Kinova Jaco 2 (j2s6s200), 3 continuous + 3 revolute joints,
    /// `base` -> `j2s6s200_end_effector`.
    Jaco2,
}

impl BundledRobot {
    /// Every bundled robot.
    pub const ALL: [BundledRobot; 4] = [
        BundledRobot::Ur5,
        BundledRobot::Panda,
        BundledRobot::Iiwa14,
        BundledRobot::Jaco2,
    ];

    /// The URDF's file name in [`robots_dir`].
    pub fn file_name(self) -> &'static str {
        match self {
            BundledRobot::Ur5 => "ur5_robot.urdf",
            BundledRobot::Panda => "panda.urdf",
            BundledRobot::Iiwa14 => "iiwa14_no_collision.urdf",
            BundledRobot::Jaco2 => "kinova.urdf",
        }
    }

    /// The URDF's path.
    pub fn path(self) -> PathBuf {
        robots_dir().join(self.file_name())
    }

    /// The suggested base link.
    pub fn base_link(self) -> &'static str {
        match self {
            BundledRobot::Ur5 => "base_link",
            BundledRobot::Panda => "panda_link0",
            BundledRobot::Iiwa14 => "iiwa_link_0",
            BundledRobot::Jaco2 => "base",
        }
    }

    /// The suggested tip link.
    pub fn tip_link(self) -> &'static str {
        match self {
            BundledRobot::Ur5 => "tool0",
            BundledRobot::Panda => "panda_hand_tcp",
            BundledRobot::Iiwa14 => "iiwa_link_ee",
            BundledRobot::Jaco2 => "j2s6s200_end_effector",
        }
    }

    /// Loads the chain from the suggested base to the suggested tip.
    pub fn chain(self) -> Result<Chain> {
        Chain::from_urdf_file(self.path(), self.base_link(), self.tip_link())
    }
}
