//! What a correction did: the report of [`crate::Estimator::correct`].

/// Why a frame's pose correction (10)(11) was skipped and the frame fell back
/// to the image correction (9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FallbackReason {
    /// Fewer measured features than [`crate::PoseCorrectionThresholds::min_points`]
    /// (0 measured: prediction only).
    TooFewPoints {
        /// Features measured this frame.
        visible: usize,
        /// Features required.
        required: usize,
    },
    /// The normal equations of the measured rows failed the pivot-ratio test:
    /// the measured subset does not constrain the 6 DOF well enough.
    IllConditioned {
        /// `min D_i / max D_i` of the `L D L^T` factorisation (0 when a pivot was
        /// not positive).
        pivot_ratio: f64,
        /// Index of the smallest pivot (0..6: vx, vy, vz, wx, wy, wz after
        /// elimination of the previous ones).
        pivot_index: usize,
    },
    /// The first Gauss-Newton update would have put model point `index` at or
    /// behind the camera plane (depth `z`, metres); the update was not applied.
    StepBehindCamera {
        /// The target point.
        index: usize,
        /// Its depth after the refused update, metres.
        z: f64,
    },
    /// With step control (`recovery`), no step along the Gauss-Newton
    /// direction (the full one, then halved up to
    /// [`crate::LINE_SEARCH_HALVINGS`] times) lowered the
    /// reprojection error `residual` (RMS, normalized units); the update was
    /// not applied.
    NoDescent {
        /// The RMS residual at the pose model, which no step lowered.
        residual: f64,
    },
}

impl core::fmt::Display for FallbackReason {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::TooFewPoints { visible, required } => write!(
                f,
                "pose not corrected: {visible} features measured, {required} required"
            ),
            Self::IllConditioned {
                pivot_ratio,
                pivot_index,
            } => write!(
                f,
                "pose not corrected: measured features ill-conditioned (pivot ratio {pivot_ratio:e} at {pivot_index})"
            ),
            Self::StepBehindCamera { index, z } => write!(
                f,
                "pose not corrected: the update would put point {index} at depth {z} m"
            ),
            Self::NoDescent { residual } => write!(
                f,
                "pose not corrected: no step lowered the residual {residual:e}"
            ),
        }
    }
}

/// The outcome of one [`crate::Estimator::correct`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CorrectionReport {
    /// Features measured this frame (M).
    pub measured: usize,
    /// Whether (10)(11) corrected the pose model this frame.
    pub pose_corrected: bool,
    /// Why the pose was not corrected, for a scheme with correction (10)(11);
    /// always `None` for correction (9), which never corrects the pose.
    pub fallback: Option<FallbackReason>,
    /// Gauss-Newton updates applied to the pose model (0 without pose
    /// correction).
    pub iterations: usize,
    /// RMS over the 2M measured coordinates of `s - f_s(x_m)` after the
    /// correction, when the pose was corrected (how well the pose model explains
    /// the measurements); otherwise equal to [`Self::innovation`]. 0 when M = 0.
    pub residual: f64,
    /// RMS over the 2M measured coordinates of `s - s_m` before the correction:
    /// the prediction error at the measured features. 0 when M = 0.
    pub innovation: f64,
    /// Whether the pose model was solved anew in closed form this frame (only
    /// with `recovery`; see [`crate::Correction::ImagePose`]).
    pub reinitialised: bool,
}
