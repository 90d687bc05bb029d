//! The default stop rule's other end: a run whose predictions meet the rule
//! while features are unmeasured waits `[stop] unconfirmed_wait` frames for the
//! measurements, then ends as [`crate::record::outcome::RunOutcome::Unconfirmed`].
//!
//! With `require_measured` the law (vs-control) counts only frames whose
//! features are all measured; a servo on predictions (10)(11) that has reached
//! the model's `s*` would otherwise sit there until the frame limit. This
//! counts, beside the law, the frames below `eps` whatever their features: the
//! frame at which that count reaches `frames` with a feature unmeasured is the
//! one at which the paper's rule (`require_measured = false`) would have
//! converged on predictions.

use crate::scenario::StopSpec;
use vs_control::ControlOutput;

/// The count of one run (in [`crate::sim::SimulationData`]).
#[derive(Debug, Default)]
pub(super) struct Confirmation {
    /// Consecutive frames of the current task with `||s - s*|| < eps`,
    /// measured or predicted.
    below: usize,
    /// The task those frames belong to.
    task: usize,
    /// The frame at which the predictions met the rule with a feature
    /// unmeasured (none while the count is below `frames`).
    reached: Option<usize>,
}

impl Confirmation {
    /// Frame `k`'s law output `out` and measured flags: the frame at which the
    /// predictions met the rule when the wait is over on this frame (the run
    /// ends here), `None` otherwise (and always with the paper's rule).
    pub(super) fn update(
        &mut self,
        stop: &StopSpec,
        k: usize,
        out: &ControlOutput,
        measured: &[bool],
    ) -> Option<usize> {
        if !stop.require_measured {
            return None;
        }
        if out.task_index != self.task {
            *self = Self {
                task: out.task_index,
                ..Self::default()
            };
        }
        // the law's own test: `error_norm < eps` (a NaN is not below)
        if !(out.error_norm < stop.eps) {
            self.below = 0;
            self.reached = None;
            return None;
        }
        self.below += 1;
        // all measured: the law's count runs and converges on its own
        if self.below < stop.frames || measured.iter().all(|&m| m) {
            return None;
        }
        let reached = *self.reached.get_or_insert(k);
        (k - reached >= stop.unconfirmed_wait).then_some(reached)
    }
}
