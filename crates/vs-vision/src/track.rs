//! The tracker: which detection is which feature.
//!
//! Each feature gets a gate, a disk of `gate_px` pixels around a centre: the
//! estimator's prediction of the feature for this frame ([`Gating::Predicted`],
//! the paper's use of the prediction "for guiding the feature re-tracking when
//! it becomes visible again"), or the position where the tracker last
//! associated it ([`Gating::LastSeen`], the baseline without prediction).
//!
//! The detections inside the gates are assigned globally: the Hungarian
//! algorithm minimises the sum of squared distances, each feature also having
//! the option of staying unassigned at the cost `gate_px^2`, so that a
//! detection goes to at most one feature and a feature takes at most one
//! detection. Then a feature is rejected as ambiguous when another detection
//! that no feature took lies in its gate less than `ambiguity_px` farther than
//! its own. A feature counts as measured only when it is associated.

use crate::assign::Hungarian;
use crate::detect::Detection;
use crate::error::{Result, VisionError};
use vs_geom::Pixel;

/// Cost of a detection outside the gate (never chosen: every feature can stay
/// unassigned at `gate_px^2`).
const OUTSIDE: f64 = 1e30;

/// Where the gates are centred.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Gating {
    /// Around the estimator's predicted positions.
    #[default]
    Predicted,
    /// Around the last associated positions (the baseline; a feature never
    /// associated has no gate).
    LastSeen,
}

/// Largest gate radius and ambiguity margin, pixels: 15 times the widest image
/// (65,536 px), so no gate is cut short. The assignment's costs are squared
/// distances up to `gate_px^2` summed over the features: a gate of 1e300 made
/// them `inf` and every frame failed ("invalid assignment cost").
pub const MAX_GATE_PX: f64 = 1e6;

/// Gate, ambiguity margin and gating.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerConfig {
    /// Where the gates are centred. Default [`Gating::Predicted`].
    pub gating: Gating,
    /// Gate radius, pixels (> 0). Default 12.
    pub gate_px: f64,
    /// A feature is ambiguous when a free detection in its gate is less than
    /// this much farther than its own, pixels (>= 0). Default 2.
    pub ambiguity_px: f64,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        Self {
            gating: Gating::Predicted,
            gate_px: 12.0,
            ambiguity_px: 2.0,
        }
    }
}

impl TrackerConfig {
    /// Checks `0 < gate_px <= MAX_GATE_PX` and `0 <= ambiguity_px <=
    /// MAX_GATE_PX`.
    pub fn validate(&self) -> Result<()> {
        if !(self.gate_px > 0.0 && self.gate_px <= MAX_GATE_PX) {
            return Err(VisionError::InvalidParameter {
                what: "gate_px (must be > 0 and <= 1e6)",
                value: self.gate_px,
            });
        }
        if !(self.ambiguity_px >= 0.0 && self.ambiguity_px <= MAX_GATE_PX) {
            return Err(VisionError::InvalidParameter {
                what: "ambiguity_px (must be >= 0 and <= 1e6)",
                value: self.ambiguity_px,
            });
        }
        Ok(())
    }
}

/// What the tracker decided for one feature this frame.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum FeatureMatch {
    /// Associated with detection `detection`, `distance_px` from the gate's centre.
    Associated {
        /// Index in the detections given.
        detection: usize,
        /// Distance from the gate's centre, pixels.
        distance_px: f64,
    },
    /// No detection in the gate (or every one went to other features).
    #[default]
    NoCandidate,
    /// Rejected: another free detection was almost as close.
    Ambiguous,
    /// No gate: no finite prediction, or never seen (last-seen gating).
    NoCentre,
}

impl FeatureMatch {
    /// The associated detection, if any.
    pub fn detection(&self) -> Option<usize> {
        match self {
            FeatureMatch::Associated { detection, .. } => Some(*detection),
            _ => None,
        }
    }
}

/// The tracker of N features, with buffers for up to `max_detections`
/// detections a frame. The association allocates nothing.
#[derive(Clone, Debug)]
pub struct Tracker {
    config: TrackerConfig,
    max_detections: usize,
    last_seen: Vec<Option<Pixel>>,
    centres: Vec<Option<Pixel>>,
    matches: Vec<FeatureMatch>,
    taken: Vec<bool>,
    hungarian: Hungarian,
}

impl Tracker {
    /// A tracker of `n_features` (> 0) features taking up to `max_detections`
    /// detections a frame, with `config` (checked).
    pub fn new(n_features: usize, max_detections: usize, config: TrackerConfig) -> Result<Self> {
        config.validate()?;
        if n_features == 0 {
            return Err(VisionError::LengthMismatch {
                what: "features (at least one)",
                expected: 1,
                got: 0,
            });
        }
        Ok(Self {
            config,
            max_detections,
            last_seen: vec![None; n_features],
            centres: vec![None; n_features],
            matches: vec![FeatureMatch::NoCentre; n_features],
            taken: vec![false; max_detections],
            hungarian: Hungarian::new(n_features, max_detections + n_features),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &TrackerConfig {
        &self.config
    }

    /// Number of features.
    pub fn n_features(&self) -> usize {
        self.centres.len()
    }

    /// Where each feature was last associated (`None`: never).
    pub fn last_seen(&self) -> &[Option<Pixel>] {
        &self.last_seen
    }

    /// The gate centres of the last association.
    pub fn centres(&self) -> &[Option<Pixel>] {
        &self.centres
    }

    /// The decisions of the last association.
    pub fn matches(&self) -> &[FeatureMatch] {
        &self.matches
    }

    /// Forgets where the features were seen.
    pub fn reset(&mut self) {
        self.last_seen.fill(None);
        self.matches.fill(FeatureMatch::NoCentre);
    }

    /// Associates `detections` with the features.
    ///
    /// With [`Gating::Predicted`], a feature associated in the previous frame
    /// is gated around where it was seen moved by `motion` (the predicted
    /// image motion over the frame, pixels) when given; any other feature
    /// (re-entering, or without `motion`) around `predicted`, its predicted
    /// position. Tracking a seen feature by its predicted motion keeps the gate
    /// on it even while the model behind the prediction is still converging;
    /// re-acquisition relies on the predicted position alone. A non-finite
    /// value gives no gate.
    ///
    /// With [`Gating::LastSeen`], each feature is gated around where it was
    /// last associated; `predicted` and `motion` are only checked for their
    /// length.
    pub fn associate(
        &mut self,
        detections: &[Detection],
        predicted: &[Pixel],
        motion: Option<&[Pixel]>,
    ) -> Result<&[FeatureMatch]> {
        self.check_len(predicted.len())?;
        if let Some(m) = motion {
            self.check_len(m.len())?;
        }
        match self.config.gating {
            Gating::Predicted => {
                for i in 0..self.centres.len() {
                    let seen = self.matches[i].detection().and(self.last_seen[i]);
                    let p = match (seen, motion) {
                        (Some(l), Some(m)) => Pixel::new(l.u + m[i].u, l.v + m[i].v),
                        _ => predicted[i],
                    };
                    self.centres[i] = (p.u.is_finite() && p.v.is_finite()).then_some(p);
                }
            }
            Gating::LastSeen => self.centres.copy_from_slice(&self.last_seen),
        }
        self.run(detections)
    }

    /// Associates around explicit `centres` whatever the gating: the first
    /// frame, where the features are given (clicked by a user, or known from
    /// the set-up).
    pub fn associate_around(
        &mut self,
        detections: &[Detection],
        centres: &[Pixel],
    ) -> Result<&[FeatureMatch]> {
        self.check_len(centres.len())?;
        for (c, p) in self.centres.iter_mut().zip(centres) {
            *c = (p.u.is_finite() && p.v.is_finite()).then_some(*p);
        }
        self.run(detections)
    }

    fn check_len(&self, got: usize) -> Result<()> {
        if got != self.centres.len() {
            return Err(VisionError::LengthMismatch {
                what: "gate centres (one per feature)",
                expected: self.centres.len(),
                got,
            });
        }
        Ok(())
    }

    fn run(&mut self, detections: &[Detection]) -> Result<&[FeatureMatch]> {
        let d = detections.len();
        if d > self.max_detections {
            return Err(VisionError::TooManyCandidates {
                got: d,
                max: self.max_detections,
            });
        }
        let n = self.centres.len();
        let gate = self.config.gate_px;
        let gate2 = gate * gate;
        let centres = &self.centres;
        let dist2 = |i: usize, j: usize| -> Option<f64> {
            let c = centres[i]?;
            let p = detections[j].centroid;
            let e = (p.u - c.u).powi(2) + (p.v - c.v).powi(2);
            (e <= gate2).then_some(e)
        };
        let cost = |i: usize, j: usize| -> f64 {
            if j < d {
                dist2(i, j).unwrap_or(OUTSIDE)
            } else if j - d == i {
                gate2
            } else {
                OUTSIDE
            }
        };
        let (_, assignment) = self.hungarian.solve(n, d + n, cost)?;
        self.taken[..d].fill(false);
        for i in 0..n {
            let j = assignment[i];
            self.matches[i] = if centres[i].is_none() {
                FeatureMatch::NoCentre
            } else if j < d && dist2(i, j).is_some() {
                self.taken[j] = true;
                FeatureMatch::Associated {
                    detection: j,
                    distance_px: dist2(i, j).unwrap_or(gate2).sqrt(),
                }
            } else {
                FeatureMatch::NoCandidate
            };
        }
        for i in 0..n {
            if let FeatureMatch::Associated { distance_px, .. } = self.matches[i] {
                let rival = (0..d).any(|k| {
                    !self.taken[k]
                        && dist2(i, k)
                            .is_some_and(|e| e.sqrt() < distance_px + self.config.ambiguity_px)
                });
                if rival {
                    self.matches[i] = FeatureMatch::Ambiguous;
                }
            }
        }
        for i in 0..n {
            if let Some(j) = self.matches[i].detection() {
                self.last_seen[i] = Some(detections[j].centroid);
            }
        }
        Ok(&self.matches)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A gate or margin above [`MAX_GATE_PX`] is refused when the tracker is
    /// made: a gate of 1e300 px squared to `inf` and failed every frame.
    #[test]
    fn huge_gates_are_refused() {
        for (gate_px, ambiguity_px) in [(1e300, 2.0), (1e7, 2.0), (12.0, 1e300), (f64::NAN, 2.0)] {
            let config = TrackerConfig {
                gate_px,
                ambiguity_px,
                ..TrackerConfig::default()
            };
            assert!(
                Tracker::new(4, 8, config).is_err(),
                "{gate_px} {ambiguity_px}"
            );
        }
        let widest = TrackerConfig {
            gate_px: MAX_GATE_PX,
            ambiguity_px: MAX_GATE_PX,
            ..TrackerConfig::default()
        };
        assert!(Tracker::new(4, 8, widest).is_ok());
    }
}
