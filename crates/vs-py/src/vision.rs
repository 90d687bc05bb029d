//! vs-vision for Python: dots detected in numpy images and associated with
//! the estimator's predictions.

use crate::arrays::{Dim, f64_2d};
use crate::errors::{IntoPy, value_error};
use crate::limits::{Int, MAX_DETECTIONS, MAX_FEATURES, MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use vs_geom::Pixel;
use vs_vision::{
    Detector, DetectorConfig, FeatureMatch, Gating, GrayImage, Tracker, TrackerConfig,
};

/// Finds dots (blobs) in images: threshold, connected components, sub-pixel
/// centroids weighted by the grey level above the background.
///
/// Args:
///     width, height: the image size the detector is built for (1 to 65536
///         each, at most 2**26 pixels).
///     threshold: a pixel belongs to a blob when its level is >= threshold
///         (after inversion when dark=True).
///     background: the level subtracted in the centroid weights (< threshold).
///     min_area, max_area: blob areas kept, pixels.
///     max_detections: capacity per image (1 to 4096).
///     dark: dark dots on a light background (the image is inverted,
///         255 - I, before thresholding).
#[pyclass(module = "vservo", name = "Detector")]
#[derive(Clone, Debug)]
pub struct PyDetector {
    pub(crate) inner: Detector,
    gray: GrayImage,
    dark: bool,
}

#[pymethods]
impl PyDetector {
    #[new]
    #[pyo3(signature = (width, height, *, threshold=Int::new(130), background=Int::new(40), min_area=Int::new(3), max_area=Int::new(20_000), max_detections=Int::new(64), dark=false))]
    #[pyo3(
        text_signature = "(width, height, *, threshold=130, background=40, min_area=3, max_area=20000, max_detections=64, dark=False)"
    )]
    // The Python constructor's keyword arguments: pyo3 maps each keyword to one
    // parameter, so the signature is the Python API (a struct would hide the
    // keywords from Python's help and from its error messages).
    #[allow(clippy::too_many_arguments)]
    fn new(
        width: Int,
        height: Int,
        threshold: Int,
        background: Int,
        min_area: Int,
        max_area: Int,
        max_detections: Int,
        dark: bool,
    ) -> PyResult<Self> {
        let side = u64::from(MAX_IMAGE_SIDE);
        let width: u32 = width.get("width", 1, side)?;
        let height: u32 = height.get("height", 1, side)?;
        let pixels = u64::from(width) * u64::from(height);
        if pixels > MAX_IMAGE_PIXELS {
            return Err(value_error(format!(
                "width x height = {width} x {height} = {pixels} pixels: at most {MAX_IMAGE_PIXELS} (2**26)"
            )));
        }
        let level = |v: Int, name: &str| v.get::<u8>(name, 0, 255);
        let area = |v: Int, name: &str| v.get::<u32>(name, 0, u64::from(u32::MAX));
        let threshold = level(threshold, "threshold")?;
        let background = level(background, "background")?;
        let min_area = area(min_area, "min_area")?;
        let max_area = area(max_area, "max_area")?;
        let max_detections = max_detections.size("max_detections", MAX_DETECTIONS)?;
        let config = DetectorConfig {
            threshold,
            background,
            min_area,
            max_area,
            max_detections,
            ..DetectorConfig::default()
        };
        let inner = Detector::new(width, height, config).py_err()?;
        Ok(Self {
            inner,
            gray: GrayImage::new(width, height),
            dark,
        })
    }

    /// Detects the dots of `image`, uint8 (H, W) grey or (H, W, 3) RGB
    /// (converted with the Rec. 601 luma weights).
    ///
    /// Returns:
    ///     (M, 2) float64 centroids (u, v) in pixels, in raster order of the
    ///     blobs' first pixel.
    fn detect<'py>(
        &mut self,
        py: Python<'py>,
        image: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let img = crate::arrays::image(image, "image")?;
        let a = img.as_array();
        let shape = a.shape();
        let (h, w) = (shape[0], shape[1]);
        if w != self.gray.width() as usize || h != self.gray.height() as usize {
            return Err(value_error(format!(
                "image: the detector was built for {} x {} (W x H), got {w} x {h}",
                self.gray.width(),
                self.gray.height()
            )));
        }
        let rgb = shape.len() == 3;
        let dark = self.dark;
        for (i, px) in self.gray.as_mut().iter_mut().enumerate() {
            let (r, c) = (i / w, i % w);
            let level = if rgb {
                // Rec. 601 luma, integer weights summing to 1024
                let (red, green, blue) = (
                    u32::from(a[[r, c, 0]]),
                    u32::from(a[[r, c, 1]]),
                    u32::from(a[[r, c, 2]]),
                );
                ((306 * red + 601 * green + 117 * blue + 512) >> 10).min(255) as u8
            } else {
                a[[r, c]]
            };
            *px = if dark { 255 - level } else { level };
        }
        let dets = self.inner.detect(&self.gray).py_err()?;
        let out = PyArray2::<f64>::zeros(py, [dets.len(), 2], false);
        {
            let mut wr = out.readwrite();
            let mut o = wr.as_array_mut();
            for (k, d) in dets.iter().enumerate() {
                o[(k, 0)] = d.centroid.u;
                o[(k, 1)] = d.centroid.v;
            }
        }
        Ok(out)
    }

    /// The areas (M,) of the last detections, pixels.
    #[getter]
    fn areas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        let v: Vec<u32> = self.inner.detections().iter().map(|d| d.area).collect();
        PyArray1::from_vec(py, v)
    }

    /// Number of detections in the last image.
    fn __len__(&self) -> usize {
        self.inner.detections().len()
    }
}

/// Decides which detection is which feature: gates around the predicted
/// positions (or the last associated ones), one global assignment (Hungarian
/// algorithm), ambiguous and out-of-gate detections refused.
///
/// Args:
///     n: number of features (1 to 1024).
///     max_detections: capacity per frame (that of the Detector, 1 to 4096).
///     gate_px: gate radius, pixels.
///     ambiguity_px: a feature is refused when another free detection in its
///         gate is less than this much farther, pixels.
///     gating: "predicted" (around the estimator's predictions, the paper's
///         re-tracking) or "last_seen" (the baseline).
#[pyclass(module = "vservo", name = "Tracker")]
#[derive(Clone, Debug)]
pub struct PyTracker {
    inner: Tracker,
    centres: Vec<Pixel>,
    motion: Vec<Pixel>,
}

fn read_pixels(obj: &Bound<'_, PyAny>, name: &str, out: &mut [Pixel]) -> PyResult<()> {
    let a = f64_2d(obj, name, Dim::Is(out.len()), Dim::Is(2))?;
    let v = a.as_array();
    for (i, p) in out.iter_mut().enumerate() {
        *p = Pixel::new(v[(i, 0)], v[(i, 1)]);
    }
    Ok(())
}

impl PyTracker {
    fn result<'py>(py: Python<'py>, matches: &[FeatureMatch]) -> Bound<'py, PyArray1<i64>> {
        let v: Vec<i64> = matches
            .iter()
            .map(|m| m.detection().map_or(-1, |d| d as i64))
            .collect();
        PyArray1::from_vec(py, v)
    }
}

#[pymethods]
impl PyTracker {
    #[new]
    #[pyo3(signature = (n, *, max_detections=Int::new(64), gate_px=12.0, ambiguity_px=2.0, gating="predicted"))]
    #[pyo3(
        text_signature = "(n, *, max_detections=64, gate_px=12.0, ambiguity_px=2.0, gating='predicted')"
    )]
    fn new(
        n: Int,
        max_detections: Int,
        gate_px: f64,
        ambiguity_px: f64,
        gating: &str,
    ) -> PyResult<Self> {
        let n = n.size("n", MAX_FEATURES)?;
        let max_detections = max_detections.size("max_detections", MAX_DETECTIONS)?;
        let gating = match gating {
            "predicted" => Gating::Predicted,
            "last_seen" => Gating::LastSeen,
            other => {
                return Err(value_error(format!(
                    "gating = {other:?}: expected \"predicted\" or \"last_seen\""
                )));
            }
        };
        let config = TrackerConfig {
            gating,
            gate_px,
            ambiguity_px,
        };
        Ok(Self {
            inner: Tracker::new(n, max_detections, config).py_err()?,
            centres: vec![Pixel::new(0.0, 0.0); n],
            motion: vec![Pixel::new(0.0, 0.0); n],
        })
    }

    /// Associates the detector's last detections with the features, gated
    /// around `predicted` (N, 2) pixels (non-finite: no gate); `motion`
    /// (N, 2), the predicted image motion since the last frame, moves the
    /// gate of a feature seen last frame to its last position plus motion.
    ///
    /// Returns:
    ///     (N,) int64: the detection index of each feature, -1 when none.
    #[pyo3(signature = (detector, predicted, motion=None))]
    fn associate<'py>(
        &mut self,
        py: Python<'py>,
        detector: PyRef<'py, PyDetector>,
        predicted: &Bound<'py, PyAny>,
        motion: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        read_pixels(predicted, "predicted", &mut self.centres)?;
        let motion = match motion {
            Some(m) => {
                read_pixels(m, "motion", &mut self.motion)?;
                Some(self.motion.as_slice())
            }
            None => None,
        };
        let matches = self
            .inner
            .associate(detector.inner.detections(), &self.centres, motion)
            .py_err()?;
        Ok(Self::result(py, matches))
    }

    /// Associates around explicit `centres` (N, 2) pixels whatever the gating
    /// (the first frame, where the features are known).
    fn associate_around<'py>(
        &mut self,
        py: Python<'py>,
        detector: PyRef<'py, PyDetector>,
        centres: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        read_pixels(centres, "centres", &mut self.centres)?;
        let matches = self
            .inner
            .associate_around(detector.inner.detections(), &self.centres)
            .py_err()?;
        Ok(Self::result(py, matches))
    }

    /// Per feature, what the last association decided: "associated",
    /// "no_candidate", "ambiguous" or "no_centre".
    #[getter]
    fn statuses(&self) -> Vec<&'static str> {
        self.inner
            .matches()
            .iter()
            .map(|m| match m {
                FeatureMatch::Associated { .. } => "associated",
                FeatureMatch::NoCandidate => "no_candidate",
                FeatureMatch::Ambiguous => "ambiguous",
                FeatureMatch::NoCentre => "no_centre",
            })
            .collect()
    }

    /// Forgets the last associations.
    fn reset(&mut self) {
        self.inner.reset();
    }
}
