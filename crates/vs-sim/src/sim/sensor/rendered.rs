//! The rendered measurement path (`[measurement] mode = "rendered"`): the
//! camera image of the target's dots is rendered from the true `cMo`, the dots
//! are detected without labels, and a tracker associates the detections with
//! the features around the estimator's predictions (or, for the baseline,
//! around where it last saw them). A feature is measured only when it is
//! associated.
//!
//! The analytic [`AnalyticSensor`] still runs beside it, without drop-outs or noise,
//! as the reference: it gives the truth (`s_true`, `Z`) and says when a
//! feature's centre is in view. From it come the metrics of
//! [`VisionSummary`]: wrong associations (a feature given a detection that is
//! not its dot) and, per feature, the frames from each re-entry into view to
//! the re-acquisition.
//!
//! The first frame is associated around the true projections (a user clicks
//! the dots, as with ViSP's dot trackers); from then on only the predictions
//! (or the last positions) guide the tracker. Both trackers run on every
//! frame's detections: the one chosen fills the measurements, the other is
//! reported beside it (`vision.shadow`).

use crate::error::SimError;
use crate::record::vision_summary::{Metrics, VisionSummary};
use crate::scenario::{OccluderSpec, Scenario, SheetFrame, SheetSpec, TrackerKind};
use crate::sim::sensor::analytic::AnalyticSensor;
use crate::sim::sensor::{FrameTruth, Observation, Sensor};
use nalgebra::{Point3, Vector3};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use vs_geom::FeaturesRef;
use vs_geom::{CameraIntrinsics, ImagePoint, ImageWindow, Pixel, Pose};
use vs_predict::{Measurements, Prediction};
use vs_vision::{
    Blob, Detection, Detector, DetectorConfig, Dot, Gating, PixelRect, RenderConfig, RenderedDot,
    Renderer, RgbImage, Scene, Sheet, Tracker, TrackerConfig, VisionError,
};

/// Seed offset of the image noise.
const SEED_IMAGE: u64 = 0x1A6E_5E50;
/// Capacity of detections per frame.
const MAX_DETECTIONS: usize = 64;

fn gating(kind: TrackerKind) -> Gating {
    match kind {
        TrackerKind::Predicted => Gating::Predicted,
        TrackerKind::LastSeen => Gating::LastSeen,
    }
}

/// The rendered camera, detector and trackers of one run, with its metrics.
/// Built once per run; a frame allocates nothing but the sample image.
#[derive(Clone, Debug)]
pub struct RenderedSensor {
    reference: AnalyticSensor,
    camera_model: CameraIntrinsics,
    renderer: Renderer,
    detector: Detector,
    trackers: [Tracker; 2],
    metrics: [Metrics; 2],
    n: usize,
    occluders: Vec<OccluderSpec>,
    sheet_specs: Vec<SheetSpec>,
    masks: Vec<ImageWindow>,
    sheets: Vec<Sheet>,
    blobs: Vec<Blob>,
    ref_meas: Measurements,
    in_view: Vec<bool>,
    was_in_view: Vec<bool>,
    centres: Vec<Pixel>,
    correct: Vec<Option<bool>>,
    motion: Vec<Pixel>,
    start: Vec<ImagePoint>,
    pose_prediction: bool,
    fov: PixelRect,
    mask_rects: Vec<PixelRect>,
    whole: Vec<Detection>,
    max_detections: usize,
    sample_frame: Option<usize>,
    write_sample: bool,
    sample: Option<RgbImage>,
    sampled_at: Option<usize>,
}

impl RenderedSensor {
    /// The rendered path of `scenario` (its `[measurement]`, occluders,
    /// sheets, prediction scheme and seed) over the analytic `sensor` built
    /// from it (its camera, estimator intrinsics and window), for the target's
    /// `o_points`. Errors name `path` and the `measurement` key.
    pub fn new(
        scenario: &Scenario,
        sensor: &AnalyticSensor,
        o_points: &[Point3<f64>],
        path: &Path,
    ) -> Result<Self, SimError> {
        let spec = &scenario.measurement;
        let occluders = &scenario.visibility.occluders;
        let sheets = &scenario.visibility.sheets;
        let prediction = scenario.scheme.prediction;
        let seed = scenario.noise.seed;
        spec.validate(path)?;
        let invalid = |e: VisionError| SimError::Invalid {
            path: path.to_path_buf(),
            key: "measurement".to_string(),
            reason: e.to_string(),
        };
        let cam = sensor.camera;
        let normal = Vector3::from(spec.dot_normal);
        let dots: Vec<Dot> = o_points
            .iter()
            .copied()
            .chain(spec.clutter.iter().map(|c| Point3::new(c[0], c[1], c[2])))
            .map(|p| Dot::new(p, normal, spec.dot_radius))
            .collect();
        let full = sensor.window == cam.full_window();
        let config = RenderConfig {
            noise_sigma: spec.image_noise_sigma,
            window: (!full).then_some(sensor.window),
            seed: seed ^ SEED_IMAGE,
            ..RenderConfig::default()
        };
        let renderer = Renderer::new(cam, dots, config).map_err(invalid)?;
        let detector = Detector::new(
            cam.width,
            cam.height,
            DetectorConfig {
                max_detections: MAX_DETECTIONS,
                ..DetectorConfig::default()
            },
        )
        .map_err(invalid)?;
        let n = o_points.len();
        let other = match spec.tracker {
            TrackerKind::Predicted => TrackerKind::LastSeen,
            TrackerKind::LastSeen => TrackerKind::Predicted,
        };
        let tracker = |kind| {
            Tracker::new(
                n,
                MAX_DETECTIONS,
                TrackerConfig {
                    gating: gating(kind),
                    gate_px: spec.gate_px,
                    ambiguity_px: spec.ambiguity_px,
                },
            )
            .map_err(invalid)
        };
        // the reference: the same camera and visibility rules, no drop-out, no noise
        let reference = AnalyticSensor::new(
            cam,
            sensor.camera_model,
            Some(sensor.window),
            occluders,
            sheets,
            0.0,
            0.0,
        );
        Ok(Self {
            reference,
            camera_model: sensor.camera_model,
            renderer,
            detector,
            trackers: [tracker(spec.tracker)?, tracker(other)?],
            metrics: [Metrics::new(spec.tracker, n), Metrics::new(other, n)],
            n,
            occluders: occluders.to_vec(),
            sheet_specs: sheets.to_vec(),
            masks: Vec::with_capacity(occluders.len()),
            sheets: Vec::with_capacity(sheets.len()),
            blobs: spec
                .clutter_px
                .iter()
                .map(|c| Blob {
                    centre: Pixel::new(c[0], c[1]),
                    radius_px: c[2],
                })
                .collect(),
            ref_meas: Measurements::new(n),
            in_view: vec![false; n],
            was_in_view: vec![false; n],
            centres: vec![Pixel::default(); n],
            correct: vec![None; n],
            motion: vec![Pixel::default(); n],
            start: vec![ImagePoint::new(f64::NAN, f64::NAN); n],
            pose_prediction: matches!(prediction, Prediction::Pose(_)),
            fov: PixelRect::of_window(&sensor.window, cam.width, cam.height),
            mask_rects: Vec::with_capacity(occluders.len()),
            whole: Vec::with_capacity(MAX_DETECTIONS),
            max_detections: 0,
            sample_frame: spec.sample_frame,
            write_sample: spec.write_sample_image,
            sample: None,
            sampled_at: None,
        })
    }

    /// Frame `k` at time `t`: fills the truth (`s_true`, `z_true`) as the
    /// analytic sensor does, renders the image of the true `c_m_o`, detects
    /// the dots, keeps the whole ones, associates them using the estimator's
    /// `predicted` features (its estimate before this frame's correction: the
    /// predicted positions, and the predicted motion since
    /// [`Self::after_correction`]) and fills `meas` with the associated ones
    /// (pixels back to normalized with the estimator's intrinsics).
    pub fn observe(
        &mut self,
        truth: &FrameTruth<'_>,
        predicted: FeaturesRef<'_>,
        rng: &mut ChaCha8Rng,
        out: &mut Observation<'_>,
    ) -> Result<(), VisionError> {
        let FrameTruth {
            k,
            t,
            c_m_o,
            w_m_c,
            o_points: _,
        } = *truth;
        let Observation {
            s_true,
            z_true,
            meas,
        } = out;
        let (s_true, z_true, meas): (&mut [ImagePoint], &mut [f64], &mut Measurements) =
            (s_true, z_true, meas);
        let n = self.n;
        if predicted.len() != n || meas.len() != n || s_true.len() != n || z_true.len() != n {
            return Err(VisionError::LengthMismatch {
                what: "per-feature buffers",
                expected: n,
                got: predicted
                    .len()
                    .min(meas.len())
                    .min(s_true.len())
                    .min(z_true.len()),
            });
        }
        self.reference.observe(
            truth,
            rng,
            &mut Observation {
                s_true,
                z_true,
                meas: &mut self.ref_meas,
            },
        );
        self.active_occluders(t, c_m_o, w_m_c);
        let scene = Scene {
            c_m_o,
            masks: &self.masks,
            sheets: &self.sheets,
            blobs: &self.blobs,
        };
        self.renderer.render(&scene)?;
        self.update_in_view();
        self.associate(k, predicted, s_true, meas)?;
        self.maybe_sample(k);
        Ok(())
    }

    /// Which features are in view this frame: the centre by the analytic
    /// rules, and the whole disk, with the one-pixel margin of
    /// `Detection::is_whole`, inside the field of view and clear of the masks
    /// (a cut dot is not a measurement).
    fn update_in_view(&mut self) {
        self.was_in_view.copy_from_slice(&self.in_view);
        let fov = self.fov;
        for (i, d) in self
            .renderer
            .rendered_dots()
            .iter()
            .take(self.n)
            .enumerate()
        {
            let [u0, v0, u1, v1] = d.extent;
            let (x0, y0) = (u0.floor() - 1.0, v0.floor() - 1.0);
            let (x1, y1) = (u1.floor() + 2.0, v1.floor() + 2.0);
            let inside = x0 >= f64::from(fov.x0)
                && y0 >= f64::from(fov.y0)
                && x1 <= f64::from(fov.x1)
                && y1 <= f64::from(fov.y1);
            // inside the field of view, the bounds are small non-negative integers
            let touched = PixelRect {
                x0: x0.max(0.0) as u32,
                y0: y0.max(0.0) as u32,
                x1: x1.max(0.0) as u32,
                y1: y1.max(0.0) as u32,
            };
            let masked = self.mask_rects.iter().any(|m| m.intersects(&touched));
            self.in_view[i] = self.ref_meas.visible()[i] && inside && !masked;
        }
    }

    /// Detects the dots in the rendered image and associates them with the
    /// features, by both trackers: the first image around the true
    /// projections `s_true`, then around the estimator's `predicted`
    /// features; the chosen tracker fills `meas`, both feed their metrics.
    fn associate(
        &mut self,
        k: usize,
        predicted: FeaturesRef<'_>,
        s_true: &[ImagePoint],
        meas: &mut Measurements,
    ) -> Result<(), VisionError> {
        let n = self.n;
        let all = self.detector.detect(self.renderer.image())?;
        self.whole.clear();
        self.whole.extend(
            all.iter()
                .filter(|d| d.is_whole(&self.fov, &self.mask_rects)),
        );
        let detections = &self.whole;
        self.max_detections = self.max_detections.max(detections.len());
        let radius_px = |d: &RenderedDot| {
            let r = d.rect;
            f64::from((r.x1 - r.x0).max(r.y1 - r.y0)) * 0.5
        };
        for (ti, tracker) in self.trackers.iter_mut().enumerate() {
            let matches = if k == 0 {
                // the first image: gates around the true projections of the dots in view
                for i in 0..n {
                    self.centres[i] = if self.in_view[i] {
                        self.reference.camera.to_pixel(&s_true[i])
                    } else {
                        Pixel::new(f64::NAN, f64::NAN)
                    };
                }
                tracker.associate_around(detections, &self.centres)?
            } else {
                for i in 0..n {
                    let p = self.camera_model.to_pixel(&predicted.point(i));
                    let q = self.camera_model.to_pixel(&self.start[i]);
                    self.centres[i] = p;
                    self.motion[i] = Pixel::new(p.u - q.u, p.v - q.v);
                }
                tracker.associate(detections, &self.centres, Some(&self.motion))?
            };
            for i in 0..n {
                self.correct[i] = matches[i].detection().map(|j| {
                    source(&detections[j], self.renderer.rendered_dots(), radius_px) == Some(i)
                });
                if ti == 0 {
                    match matches[i].detection() {
                        Some(j) => {
                            meas.set(i, self.camera_model.to_normalized(&detections[j].centroid))
                        }
                        None => meas.hide(i),
                    }
                }
            }
            self.metrics[ti].frame(k, &self.correct, &self.in_view, &self.was_in_view);
        }
        Ok(())
    }

    /// After the estimator's correction of this frame: where its next
    /// prediction starts from, so that the predicted motion over the next
    /// frame is the prediction minus this. Pose prediction (8) starts from the
    /// pose model's projection `f_s(x_m)`, image prediction (4)(5) from the
    /// corrected features `s_m`.
    pub fn after_correction(
        &mut self,
        features: FeaturesRef<'_>,
        c_m_o_model: Option<Pose>,
        o_points: &[Point3<f64>],
    ) {
        for i in 0..self.n.min(features.len()).min(o_points.len()) {
            self.start[i] = match (self.pose_prediction, c_m_o_model) {
                (true, Some(m)) => vs_geom::project_point(&m, &o_points[i], i)
                    .map_or(ImagePoint::new(f64::NAN, f64::NAN), |(s, _)| s),
                _ => features.point(i),
            };
        }
    }

    fn active_occluders(&mut self, t: f64, c_m_o: &Pose, w_m_c: &Pose) {
        self.masks.clear();
        self.mask_rects.clear();
        for o in &self.occluders {
            if t >= o.t_start && t < o.t_end {
                self.masks.push(o.rect);
                self.mask_rects.push(PixelRect::of_window(
                    &o.rect,
                    self.reference.camera.width,
                    self.reference.camera.height,
                ));
            }
        }
        self.sheets.clear();
        let c_r_w = w_m_c.rotation().inverse();
        for s in &self.sheet_specs {
            if !(t >= s.t_start && t < s.t_end) {
                continue;
            }
            let (centre, u, v) = (
                Point3::from(s.centre),
                Vector3::from(s.half_u),
                Vector3::from(s.half_v),
            );
            self.sheets.push(match s.frame {
                SheetFrame::World => Sheet {
                    c_centre: w_m_c.inverse_transform_point(&centre),
                    c_half_u: c_r_w * u,
                    c_half_v: c_r_w * v,
                },
                SheetFrame::Object => Sheet {
                    c_centre: c_m_o.transform_point(&centre),
                    c_half_u: c_m_o.transform_vector(&u),
                    c_half_v: c_m_o.transform_vector(&v),
                },
            });
        }
    }

    fn maybe_sample(&mut self, k: usize) {
        if !self.write_sample {
            return;
        }
        let reentry = k > 0
            && self
                .in_view
                .iter()
                .zip(&self.was_in_view)
                .any(|(a, b)| *a && !*b);
        let take = match self.sample_frame {
            Some(f) => f == k,
            // frame 0 first, replaced once by the first re-entry
            None => k == 0 || (reentry && self.sampled_at == Some(0)),
        };
        if take {
            let t = &self.trackers[0];
            self.sample = Some(vs_vision::draw_overlay(
                self.renderer.image(),
                &self.whole,
                t.centres(),
                t.matches(),
                t.config().gate_px,
            ));
            self.sampled_at = Some(k);
        }
    }

    /// The metrics so far, and the sample image if one was asked for.
    pub fn finish(self) -> (VisionSummary, Option<RgbImage>) {
        let [a, b] = self.metrics;
        (
            VisionSummary {
                tracker: a.finish(),
                shadow: b.finish(),
                max_detections: self.max_detections,
            },
            self.sample,
        )
    }
}

/// The true source of a detection: the rendered dot (a feature's, or a
/// clutter dot's, indices past the features) whose projected centre is the
/// nearest, within its half-size plus 2 px; `None` for anything else.
fn source(
    det: &Detection,
    dots: &[RenderedDot],
    radius_px: impl Fn(&RenderedDot) -> f64,
) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, d) in dots.iter().enumerate() {
        let Some(c) = d.centre else { continue };
        let e = (c.u - det.centroid.u).hypot(c.v - det.centroid.v);
        if e <= radius_px(d) + 2.0 && best.is_none_or(|(_, b)| e < b) {
            best = Some((i, e));
        }
    }
    best.map(|(i, _)| i)
}

/// Writes the sample image as `dir/sample.png`.
pub fn write_sample_image(dir: &Path, image: &RgbImage) -> Result<(), SimError> {
    let path = dir.join("sample.png");
    vs_vision::write_png(&path, image).map_err(|e| SimError::Output {
        path,
        reason: e.to_string(),
    })
}

impl Sensor for RenderedSensor {
    fn observe(
        &mut self,
        truth: &FrameTruth<'_>,
        predicted: FeaturesRef<'_>,
        rng: &mut ChaCha8Rng,
        out: &mut Observation<'_>,
    ) -> Result<(), String> {
        RenderedSensor::observe(self, truth, predicted, rng, out)
            .map_err(|e| format!("vision: {e}"))
    }

    fn after_correction(
        &mut self,
        estimate: FeaturesRef<'_>,
        c_m_o_model: Option<Pose>,
        o_points: &[Point3<f64>],
    ) {
        RenderedSensor::after_correction(self, estimate, c_m_o_model, o_points);
    }
}
