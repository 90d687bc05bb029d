//! What the rendered measurement path did over a run (`summary.json`, key
//! `vision`): per tracker, the right and wrong associations, the misses and,
//! per feature, the frames from each re-entry into view to the
//! re-acquisition; [`Metrics`] keeps them running, frame by frame.

use crate::scenario::TrackerKind;
use serde::Serialize;

/// Re-acquisition of one feature.
#[derive(Clone, Debug, PartialEq, Eq, Default, Serialize)]
pub struct FeatureReacquisition {
    /// Times the feature's centre came back into view (hidden the frame before).
    pub re_entries: usize,
    /// Per re-entry that was re-acquired, the frames from re-entry to the
    /// first correct association (0: the frame it re-entered).
    pub reacquisition_frames: Vec<usize>,
    /// Re-entries not re-acquired before the feature left view again or the
    /// run ended.
    pub not_reacquired: usize,
    /// The largest of `reacquisition_frames`.
    pub max_reacquisition_frames: Option<usize>,
}

/// What one tracker did over a run.
#[derive(Clone, Debug, PartialEq, Default, Serialize)]
pub struct TrackerMetrics {
    /// `predicted` or `last_seen`.
    pub tracker: String,
    /// Feature-frames associated with a detection that is not the feature's dot.
    pub wrong_associations: usize,
    /// Feature-frames associated with the feature's own dot.
    pub correct_associations: usize,
    /// Feature-frames with the centre in view (the analytic reference) and no
    /// correct association.
    pub missed: usize,
    /// Per feature.
    pub features: Vec<FeatureReacquisition>,
}

/// The rendered path's metrics (`summary.json`, key `vision`).
#[derive(Clone, Debug, PartialEq, Default, Serialize)]
pub struct VisionSummary {
    /// The tracker that filled the measurements.
    pub tracker: TrackerMetrics,
    /// The other gating, run on the same detections (not used by the estimator).
    pub shadow: TrackerMetrics,
    /// Largest number of detections in a frame.
    pub max_detections: usize,
}

/// Running metrics of one tracker.
#[derive(Clone, Debug)]
pub(crate) struct Metrics {
    out: TrackerMetrics,
    /// Frame of the pending re-entry, per feature.
    pending: Vec<Option<usize>>,
}

impl Metrics {
    pub(crate) fn new(kind: TrackerKind, n: usize) -> Self {
        Self {
            out: TrackerMetrics {
                tracker: tracker_name(kind).to_string(),
                features: vec![FeatureReacquisition::default(); n],
                ..TrackerMetrics::default()
            },
            pending: vec![None; n],
        }
    }

    /// One frame: `correct[i]` (None: not associated; Some(right or wrong)),
    /// `in_view[i]` now and the frame before.
    pub(crate) fn frame(
        &mut self,
        k: usize,
        correct: &[Option<bool>],
        in_view: &[bool],
        was_in_view: &[bool],
    ) {
        for i in 0..correct.len() {
            let f = &mut self.out.features[i];
            if k > 0 && in_view[i] && !was_in_view[i] {
                f.re_entries += 1;
                self.pending[i] = Some(k);
            }
            if k > 0 && !in_view[i] && was_in_view[i] && self.pending[i].take().is_some() {
                f.not_reacquired += 1;
            }
            match correct[i] {
                Some(true) => {
                    self.out.correct_associations += 1;
                    if let Some(k_e) = self.pending[i].take() {
                        let d = k - k_e;
                        f.reacquisition_frames.push(d);
                        f.max_reacquisition_frames =
                            Some(f.max_reacquisition_frames.map_or(d, |m| m.max(d)));
                    }
                }
                Some(false) => self.out.wrong_associations += 1,
                None => {}
            }
            if in_view[i] && correct[i] != Some(true) {
                self.out.missed += 1;
            }
        }
    }

    pub(crate) fn finish(mut self) -> TrackerMetrics {
        for (f, p) in self.out.features.iter_mut().zip(&self.pending) {
            if p.is_some() {
                f.not_reacquired += 1;
            }
        }
        self.out
    }
}

pub(crate) fn tracker_name(kind: TrackerKind) -> &'static str {
    match kind {
        TrackerKind::Predicted => "predicted",
        TrackerKind::LastSeen => "last_seen",
    }
}
