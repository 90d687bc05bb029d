//! The workspace of a [`Chain`]: joint frames, tip pose and Jacobian, sized once.

use crate::chain::Chain;
use nalgebra::DMatrix;
use vs_geom::Pose;

/// The mutable workspace of a [`Chain`] (the data, in Pinocchio's model/data
/// split): written by [`Chain::forward_kinematics`] and [`Chain::jacobian`],
/// sized by [`ChainData::new`] so that those calls allocate nothing.
#[derive(Clone, Debug)]
pub struct ChainData {
    /// `bM_i`: joint frame i in the base, for each moving joint.
    pub(crate) joint_frames: Vec<Pose>,
    /// `bMe`: the tip in the base.
    pub(crate) b_m_e: Pose,
    /// 6 x n geometric Jacobian, linear rows first.
    pub(crate) jacobian: DMatrix<f64>,
    /// Joint axes `z_i` in the base.
    pub(crate) axes_b: Vec<[f64; 3]>,
    /// Joint frame origins `p_i` in the base.
    pub(crate) origins_b: Vec<[f64; 3]>,
}

impl ChainData {
    /// A workspace for `chain`: `dof()` joint frames and a 6 x `dof()` Jacobian.
    pub fn new(chain: &Chain) -> Self {
        let n = chain.dof();
        Self {
            joint_frames: vec![Pose::identity(); n],
            b_m_e: Pose::identity(),
            jacobian: DMatrix::zeros(6, n),
            axes_b: vec![[0.0; 3]; n],
            origins_b: vec![[0.0; 3]; n],
        }
    }

    /// The 6 x n Jacobian of the last [`Chain::jacobian`] call, linear rows
    /// (0..3) first, then angular rows (3..6), in the frame that call asked for.
    pub fn jacobian(&self) -> &DMatrix<f64> {
        &self.jacobian
    }

    /// `bM_i`, the pose of each joint frame in the base (see [`Chain`]), from the
    /// last forward kinematics.
    pub fn joint_frames(&self) -> &[Pose] {
        &self.joint_frames
    }

    /// `bMe`, the tip in the base, from the last forward kinematics.
    pub fn b_m_e(&self) -> &Pose {
        &self.b_m_e
    }

    /// Number of joints this workspace is sized for.
    pub fn dof(&self) -> usize {
        self.joint_frames.len()
    }
}
