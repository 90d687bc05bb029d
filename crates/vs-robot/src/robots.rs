//! The robot models bundled with the crate (`robots/`, copied byte for byte
//! from their upstream repositories with their licences; see
//! `robots/SOURCES.md`). The URDF texts are compiled into the crate
//! ([`BundledRobot::urdf`]): a program built from it loads them wherever it is
//! installed, without the source tree.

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

    /// The URDF's path in the source tree (the file [`Self::urdf`] was
    /// compiled from; it may not exist where a program built from it runs).
    pub fn path(self) -> PathBuf {
        robots_dir().join(self.file_name())
    }

    /// The URDF's text, compiled into the crate from [`Self::path`].
    pub fn urdf(self) -> &'static str {
        match self {
            BundledRobot::Ur5 => include_str!("../robots/ur5_robot.urdf"),
            BundledRobot::Panda => include_str!("../robots/panda.urdf"),
            BundledRobot::Iiwa14 => include_str!("../robots/iiwa14_no_collision.urdf"),
            BundledRobot::Jaco2 => include_str!("../robots/kinova.urdf"),
        }
    }

    /// The short name scenario files use: `ur5`, `panda`, `iiwa14`, `jaco2`.
    pub fn name(self) -> &'static str {
        match self {
            BundledRobot::Ur5 => "ur5",
            BundledRobot::Panda => "panda",
            BundledRobot::Iiwa14 => "iiwa14",
            BundledRobot::Jaco2 => "jaco2",
        }
    }

    /// The robot of a short name ([`Self::name`]).
    ///
    /// ```
    /// use vs_robot::BundledRobot;
    /// assert_eq!(BundledRobot::from_name("ur5"), Some(BundledRobot::Ur5));
    /// assert_eq!(BundledRobot::from_name("ur6"), None);
    /// ```
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|r| r.name() == name)
    }

    /// Loads the chain from `base_link` to `tip_link` of the compiled-in URDF
    /// (errors name it as `bundled <file name>`).
    pub fn chain_between(self, base_link: &str, tip_link: &str) -> Result<Chain> {
        crate::urdf::from_xml(
            self.urdf(),
            &format!("bundled {}", self.file_name()),
            base_link,
            tip_link,
        )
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

    /// Loads the chain from the suggested base to the suggested tip (from the
    /// compiled-in URDF).
    pub fn chain(self) -> Result<Chain> {
        self.chain_between(self.base_link(), self.tip_link())
    }
}
