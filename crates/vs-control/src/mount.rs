//! Where the camera is: on the robot (eye-in-hand) or watching it
//! (eye-to-hand).

use vs_geom::VelocityTwistMatrix;

/// The camera's mount, which selects the law of [`crate::Ibvs::control`] and
/// the frame of its [`crate::ControlOutput::twist`].
///
/// - [`Mount::EyeInHand`]: the camera is carried by the robot; the law (14)
///   gives the camera twist `c_v` (camera frame).
/// - [`Mount::EyeToHand`]: a static camera observes a target carried by the
///   effector; the law (15) gives the end-effector twist `e_v` (effector
///   frame) through `eVc`.
///
/// ```
/// use vs_control::Mount;
/// use vs_geom::{Pose, VelocityTwistMatrix};
/// # fn main() -> Result<(), vs_geom::GeomError> {
/// // eVc of the camera as the effector sees it now: (eMc) = (bMe)^-1 bMc
/// let e_m_c = Pose::from_vector6(&[0.1, 0.0, 0.5, 0.0, 3.1, 0.0])?;
/// let e_v_c = VelocityTwistMatrix::from_pose(&e_m_c);
/// let mount = Mount::EyeToHand { e_v_c: &e_v_c };
/// assert!(matches!(mount, Mount::EyeToHand { .. }));
/// # Ok(()) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mount<'a> {
    /// Camera on the effector: the camera twist `c_v`, eq (14).
    EyeInHand,
    /// Static camera, target on the effector: the effector twist `e_v`,
    /// eq (15).
    EyeToHand {
        /// `eVc`, the velocity twist matrix of `eMc` at this frame
        /// (`VelocityTwistMatrix::from_pose(&e_m_c)`).
        e_v_c: &'a VelocityTwistMatrix,
    },
}
