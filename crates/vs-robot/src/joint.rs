//! The types of the moving joints of a chain.

/// The type of a moving joint on the chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointType {
    /// Rotation about the axis, `q` in rad, with position limits.
    Revolute,
    /// Rotation about the axis, `q` in rad, without position limits (URDF
    /// `continuous`: whatever `<limit>` the file declares, no position limit).
    Continuous,
    /// Translation along the axis, `q` in m.
    Prismatic,
}

impl JointType {
    /// True for revolute and continuous joints.
    pub fn is_rotational(self) -> bool {
        !matches!(self, JointType::Prismatic)
    }
}
