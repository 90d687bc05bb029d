//! The dot detector: threshold, connected components (8-connectivity, over
//! row runs with union-find), and intensity-weighted sub-pixel centroids. It
//! returns unlabelled detections; which feature each one is, is the
//! tracker's business ([`crate::Tracker`]).
//!
//! The centroid of a component is `sum w (i + 0.5, j + 0.5) / sum w` with
//! `w = I - background` over the component's pixels (`I >= threshold`) and the
//! darker pixels of its one-pixel-grown bounding box (`w = max(I - background,
//! 0)`): those are the rim pixels the disk only partly covers, which the
//! rendered camera's anti-aliasing makes proportional to the covered area.
//! Bright pixels of other components inside the box are not counted.

use crate::error::{Result, VisionError};
use crate::render::PixelRect;
use image::GrayImage;
use vs_geom::Pixel;

/// Threshold, gray levels, area filter and capacities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetectorConfig {
    /// A pixel belongs to a blob when `I >= threshold`. Default 130.
    pub threshold: u8,
    /// The background level subtracted in the centroid weights
    /// (< `threshold`). Default 40.
    pub background: u8,
    /// Smallest blob kept, pixels at or above the threshold. Default 3.
    pub min_area: u32,
    /// Largest blob kept, pixels. Default 20 000.
    pub max_area: u32,
    /// Capacity of above-threshold row runs per image. Default 8192.
    pub max_runs: usize,
    /// Capacity of detections per image. Default 64.
    pub max_detections: usize,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        Self {
            threshold: 130,
            background: 40,
            min_area: 3,
            max_area: 20_000,
            max_runs: 8192,
            max_detections: 64,
        }
    }
}

impl DetectorConfig {
    /// Checks `background < threshold`, `1 <= min_area <= max_area` and
    /// non-zero capacities.
    pub fn validate(&self) -> Result<()> {
        if self.background >= self.threshold {
            return Err(VisionError::InvalidParameter {
                what: "background (must be below threshold)",
                value: f64::from(self.background),
            });
        }
        if self.min_area == 0 || self.min_area > self.max_area {
            return Err(VisionError::InvalidParameter {
                what: "min_area (must be in 1..=max_area)",
                value: f64::from(self.min_area),
            });
        }
        for (what, v) in [
            ("max_runs (must be > 0)", self.max_runs),
            ("max_detections (must be > 0)", self.max_detections),
        ] {
            if v == 0 {
                return Err(VisionError::InvalidParameter { what, value: 0.0 });
            }
        }
        Ok(())
    }
}

/// One detected blob.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Detection {
    /// Sub-pixel centroid, pixels.
    pub centroid: Pixel,
    /// Pixels at or above the threshold.
    pub area: u32,
    /// Sum of the weights `I - background`, gray levels x pixels.
    pub mass: f64,
    /// Bounding box of the above-threshold pixels.
    pub rect: PixelRect,
}

impl Detection {
    /// True when the blob is whole: its bounding box grown by one pixel lies
    /// inside `field_of_view` and meets none of `masks`. A blob cut by the
    /// border of the view or by an occluder has a centroid pulled away from
    /// the dot's (by up to 0.42 radius for a half disk): a tracker should not
    /// take it as a measurement.
    pub fn is_whole(&self, field_of_view: &PixelRect, masks: &[PixelRect]) -> bool {
        let g = self.rect.grown(1);
        field_of_view.contains_rect(&g) && !masks.iter().any(|m| m.intersects(&g))
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct Run {
    y: u32,
    x0: u32,
    x1: u32,
    parent: u32,
    sw: f64,
    swu: f64,
    swv: f64,
}

#[derive(Clone, Copy, Debug, Default)]
struct Component {
    sw: f64,
    swu: f64,
    swv: f64,
    area: u32,
    rect: PixelRect,
}

/// The detector: its configuration and its buffers, sized once for one image
/// size. [`Self::detect`] allocates nothing.
#[derive(Clone, Debug)]
pub struct Detector {
    config: DetectorConfig,
    width: u32,
    height: u32,
    runs: Vec<Run>,
    comp_of: Vec<u32>,
    comps: Vec<Component>,
    detections: Vec<Detection>,
}

impl Detector {
    /// A detector for `width x height` images (non-zero) with `config`
    /// (checked).
    pub fn new(width: u32, height: u32, config: DetectorConfig) -> Result<Self> {
        config.validate()?;
        if width == 0 || height == 0 {
            return Err(VisionError::ImageSize {
                width: 1,
                height: 1,
                got_width: width,
                got_height: height,
            });
        }
        Ok(Self {
            config,
            width,
            height,
            runs: Vec::with_capacity(config.max_runs),
            comp_of: Vec::with_capacity(config.max_runs),
            comps: Vec::with_capacity(config.max_runs),
            detections: Vec::with_capacity(config.max_detections),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DetectorConfig {
        &self.config
    }

    /// The detections of the last [`Self::detect`].
    pub fn detections(&self) -> &[Detection] {
        &self.detections
    }

    /// Finds the blobs of `image` (of the size the detector was built for),
    /// in raster order of their first pixel.
    pub fn detect(&mut self, image: &GrayImage) -> Result<&[Detection]> {
        if image.width() != self.width || image.height() != self.height {
            return Err(VisionError::ImageSize {
                width: self.width,
                height: self.height,
                got_width: image.width(),
                got_height: image.height(),
            });
        }
        self.detections.clear();
        self.extract_runs(image)?;
        self.label();
        self.measure(image)?;
        Ok(&self.detections)
    }

    fn extract_runs(&mut self, image: &GrayImage) -> Result<()> {
        let t = self.config.threshold;
        let bg = f64::from(self.config.background);
        let w = self.width as usize;
        let buf: &[u8] = image.as_raw();
        self.runs.clear();
        let (mut prev_start, mut prev_end) = (0usize, 0usize);
        for y in 0..self.height {
            let row = &buf[y as usize * w..(y as usize + 1) * w];
            let cur_start = self.runs.len();
            let mut x = 0usize;
            while x < w {
                if x + 32 <= w && row[x..x + 32].iter().fold(0u8, |m, &p| m.max(p)) < t {
                    x += 32;
                    continue;
                }
                if row[x] < t {
                    x += 1;
                    continue;
                }
                let x0 = x;
                let (mut sw, mut swu) = (0.0, 0.0);
                while x < w && row[x] >= t {
                    let wgt = f64::from(row[x]) - bg;
                    sw += wgt;
                    swu += wgt * (x as f64 + 0.5);
                    x += 1;
                }
                if self.runs.len() == self.config.max_runs {
                    return Err(VisionError::TooManyRuns {
                        max: self.config.max_runs,
                        row: y,
                    });
                }
                let idx = self.runs.len() as u32;
                self.runs.push(Run {
                    y,
                    x0: x0 as u32,
                    x1: x as u32,
                    parent: idx,
                    sw,
                    swu,
                    swv: sw * (f64::from(y) + 0.5),
                });
            }
            // 8-connectivity with the previous row: [a0, a1) touches [b0, b1)
            // when a0 <= b1 and b0 <= a1
            let mut j = prev_start;
            for i in cur_start..self.runs.len() {
                let (x0, x1) = (self.runs[i].x0, self.runs[i].x1);
                while j < prev_end && self.runs[j].x1 < x0 {
                    j += 1;
                }
                let mut k = j;
                while k < prev_end && self.runs[k].x0 <= x1 {
                    self.union(i, k);
                    k += 1;
                }
            }
            prev_start = cur_start;
            prev_end = self.runs.len();
        }
        Ok(())
    }

    fn find(&mut self, mut i: usize) -> usize {
        while self.runs[i].parent as usize != i {
            let p = self.runs[i].parent as usize;
            self.runs[i].parent = self.runs[p].parent;
            i = p;
        }
        i
    }

    /// Joins the sets of runs `a` and `b`; the root is the earlier run, so a
    /// component's root comes first in raster order.
    fn union(&mut self, a: usize, b: usize) {
        let ra = self.find(a);
        let rb = self.find(b);
        if ra < rb {
            self.runs[rb].parent = ra as u32;
        } else if rb < ra {
            self.runs[ra].parent = rb as u32;
        }
    }

    fn label(&mut self) {
        self.comps.clear();
        self.comp_of.clear();
        for i in 0..self.runs.len() {
            let r = self.find(i);
            let run = self.runs[i];
            let c = if r == i {
                self.comps.push(Component {
                    rect: PixelRect {
                        x0: run.x0,
                        y0: run.y,
                        x1: run.x1,
                        y1: run.y + 1,
                    },
                    ..Component::default()
                });
                self.comps.len() - 1
            } else {
                self.comp_of[r] as usize
            };
            self.comp_of.push(c as u32);
            let comp = &mut self.comps[c];
            comp.sw += run.sw;
            comp.swu += run.swu;
            comp.swv += run.swv;
            comp.area += run.x1 - run.x0;
            comp.rect.x0 = comp.rect.x0.min(run.x0);
            comp.rect.x1 = comp.rect.x1.max(run.x1);
            comp.rect.y1 = comp.rect.y1.max(run.y + 1);
        }
    }

    fn measure(&mut self, image: &GrayImage) -> Result<()> {
        let t = self.config.threshold;
        let bg = i32::from(self.config.background);
        let w = self.width as usize;
        let buf: &[u8] = image.as_raw();
        for c in &self.comps {
            if c.area < self.config.min_area || c.area > self.config.max_area {
                continue;
            }
            if self.detections.len() == self.config.max_detections {
                return Err(VisionError::TooManyDetections {
                    found: self.detections.len() + 1,
                    max: self.config.max_detections,
                });
            }
            let (mut sw, mut swu, mut swv) = (c.sw, c.swu, c.swv);
            let y0 = c.rect.y0.saturating_sub(1);
            let x0 = c.rect.x0.saturating_sub(1);
            let y1 = (c.rect.y1 + 1).min(self.height);
            let x1 = (c.rect.x1 + 1).min(self.width);
            for y in y0..y1 {
                let row = &buf[y as usize * w..(y as usize + 1) * w];
                let v = f64::from(y) + 0.5;
                for x in x0..x1 {
                    let p = row[x as usize];
                    if p < t {
                        let wgt = i32::from(p) - bg;
                        if wgt > 0 {
                            let wgt = f64::from(wgt);
                            sw += wgt;
                            swu += wgt * (f64::from(x) + 0.5);
                            swv += wgt * v;
                        }
                    }
                }
            }
            self.detections.push(Detection {
                centroid: Pixel::new(swu / sw, swv / sw),
                area: c.area,
                mass: sw,
                rect: c.rect,
            });
        }
        Ok(())
    }
}
