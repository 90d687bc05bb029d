//! The workspace of the law: the sequence state and the buffers of the
//! per-frame solve, sized once from the model.

use crate::ibvs::Ibvs;
use crate::task::StopOutcome;
use nalgebra::{DMatrix, Vector6};
use vs_geom::PinvWorkspace;

/// The start of the current task, for the continuity term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TaskStart {
    /// Time of the task's first frame, seconds.
    pub(crate) t0: f64,
    /// `Lhat^+ W e` at that frame.
    pub(crate) q0: Vector6<f64>,
}

/// The mutable half of an [`Ibvs`]: where the sequence is (task, frame
/// counters, stop outcome) and the buffers of the per-frame solve.
///
/// Sized once by [`IbvsData::new`] for the model's `N` features: the weights
/// (`N`), and for the SVD fall-back a `(2N + 6) x 6` stacked matrix, its
/// `6 x (2N + 6)` pseudo-inverse, a right-hand side and faer's SVD scratch
/// ([`PinvWorkspace`]). The law never allocates afterwards.
#[derive(Debug)]
pub struct IbvsData {
    pub(crate) n: usize,
    pub(crate) n_tasks: usize,
    pub(crate) task_index: usize,
    pub(crate) iteration: usize,
    pub(crate) below: usize,
    pub(crate) finished: Option<StopOutcome>,
    pub(crate) start: Option<TaskStart>,
    pub(crate) last_error_norm: f64,
    pub(crate) last_used: usize,
    /// Per-feature weight of the frame (1 or 0 for `Predict`/`Drop`).
    pub(crate) weights: Vec<f64>,
    /// Whether every entry of `weights` is 1 (the fill is then skipped).
    pub(crate) weights_all_one: bool,
    /// `[W L; D]`, `D` = `mu I` for damped least squares, 0 otherwise.
    pub(crate) a: DMatrix<f64>,
    /// `[W e; 0]`.
    pub(crate) b: Vec<f64>,
    /// `A^+`.
    pub(crate) a_pinv: DMatrix<f64>,
    pub(crate) ws: PinvWorkspace,
}

impl IbvsData {
    /// The workspace of `ibvs`, at the start of its first task.
    pub fn new(ibvs: &Ibvs) -> Self {
        let n = ibvs.n_features();
        let m = 2 * n + 6;
        Self {
            n,
            n_tasks: ibvs.n_tasks(),
            task_index: 0,
            iteration: 0,
            below: 0,
            finished: None,
            start: None,
            last_error_norm: 0.0,
            last_used: 0,
            weights: vec![0.0; n],
            weights_all_one: false,
            a: DMatrix::zeros(m, 6),
            b: vec![0.0; m],
            a_pinv: DMatrix::zeros(6, m),
            ws: PinvWorkspace::new(m, 6),
        }
    }

    /// Index of the task being served.
    pub fn task_index(&self) -> usize {
        self.task_index
    }

    /// Frames computed since the start of the sequence (finished frames not
    /// counted).
    pub fn iteration(&self) -> usize {
        self.iteration
    }

    /// The stop outcome, once the run has finished.
    pub fn finished(&self) -> Option<StopOutcome> {
        self.finished
    }

    /// The weight each feature had in the last frame (1 or 0 for `Predict`
    /// and `Drop`, in `[0, 1]` for `Weight`).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Back to the start of the first task (counters cleared, outcome
    /// cleared). No allocation.
    pub fn reset(&mut self) {
        self.task_index = 0;
        self.iteration = 0;
        self.below = 0;
        self.finished = None;
        self.start = None;
        self.last_error_norm = 0.0;
        self.last_used = 0;
    }

    /// Clears a stop outcome and goes on with the current task (for example to
    /// wait for features to come back after
    /// [`StopOutcome::TooFewFeatures`]); the frame counters are kept, so a run
    /// stopped by [`StopOutcome::IterationLimit`] stops again at its next frame.
    /// The continuity term restarts at the next frame.
    pub fn resume(&mut self) {
        self.finished = None;
        self.below = 0;
        self.start = None;
    }
}
