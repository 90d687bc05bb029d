//! The rendered camera: grayscale images, at the camera's intrinsics, of the
//! target's dots (disks on the target, projected with perspective), clutter
//! blobs, sheets in front of the target, image-space occluder masks, the
//! reduced field of view and sensor noise, all seeded.
//!
//! Pixel `(i, j)` (column, row) covers `u in [i, i + 1)`, `v in [j, j + 1)`; its
//! centre is `(i + 0.5, j + 0.5)`, so the image is `[0, width] x [0, height]`
//! in the coordinates of [`vs_geom::CameraIntrinsics::to_pixel`] and of
//! [`vs_geom::ImageWindow`].
//!
//! A dot is rendered exactly in perspective: every sample ray
//! `(x, y, 1)`, `x = (u - u0)/px`, `y = (v - v0)/py` (eq (1) inverted), is
//! intersected with the dot's plane and kept when the hit lies within the
//! radius. Pixels whose footprint is wholly inside or outside the disk are
//! classified from their centre; the others (the rim) are supersampled
//! `s x s`, so the intensity is the disk's area coverage to `1/s^2` and the
//! intensity-weighted centroid is sub-pixel accurate.
//!
//! The centroid of a projected disk is not exactly the projection of its
//! centre: perspective moves it by about `f r^2 sin(2 beta) / (2 Z^2)` pixels
//! for a disk of radius `r` at depth `Z` tilted by `beta` (0.03 px for the
//! default 5 mm dots at 0.5 m and 30 degrees).
//!
//! Noise is a table of Gaussian gray-level offsets drawn once from the seed;
//! each frame reads it from a new random offset (one draw per frame), so a
//! frame costs no random draws per pixel.

use crate::error::{Result, VisionError};
use image::GrayImage;
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use vs_geom::{CameraIntrinsics, ImageWindow, MIN_DEPTH, Pixel, Pose};

/// Number of rim samples used to bound a dot's projection.
const RIM_SAMPLES: usize = 32;
/// Minimum length of the noise table (a 640 x 480 frame is 307 200 pixels).
const NOISE_TABLE_MIN: usize = 1 << 20;

/// A dot of the target: a flat disk of `radius` metres centred at `o_centre`
/// with normal `o_normal`, both in the object frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dot {
    /// Centre, object frame, m.
    pub o_centre: Point3<f64>,
    /// Normal of the disk, object frame (any non-zero length; either side).
    pub o_normal: Vector3<f64>,
    /// Radius, m (> 0).
    pub radius: f64,
}

impl Dot {
    /// A dot from its parts (checked by [`Renderer::new`]).
    pub fn new(o_centre: Point3<f64>, o_normal: Vector3<f64>, radius: f64) -> Self {
        Self {
            o_centre,
            o_normal,
            radius,
        }
    }

    fn validate(&self, index: usize) -> Result<()> {
        let bad = |reason| Err(VisionError::InvalidDot { index, reason });
        if !self.o_centre.coords.iter().all(|v| v.is_finite()) {
            return bad("centre is not finite");
        }
        let n = self.o_normal.norm();
        if !(n.is_finite() && n > 1e-12) {
            return bad("normal is zero or not finite");
        }
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return bad("radius must be finite and > 0");
        }
        Ok(())
    }
}

/// An image-space clutter blob: a bright disk of `radius_px` pixels at `centre`
/// (something in the scene that looks like a dot and is not one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Blob {
    /// Centre, pixels.
    pub centre: Pixel,
    /// Radius, pixels (> 0).
    pub radius_px: f64,
}

/// A planar rectangular sheet `centre + a half_u + b half_v`, `|a|, |b| <= 1`,
/// in the camera frame. It hides what lies behind it along the line of sight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sheet {
    /// Centre, camera frame, m.
    pub c_centre: Point3<f64>,
    /// First half-extent, camera frame, m.
    pub c_half_u: Vector3<f64>,
    /// Second half-extent, camera frame, m.
    pub c_half_v: Vector3<f64>,
}

/// Gray levels, noise, supersampling, the field of view and the seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderConfig {
    /// Gray level of the background inside the field of view. Default 40.
    pub background: u8,
    /// Gray level of a dot or blob (> `background`). Default 220.
    pub foreground: u8,
    /// Gray level of sheets and occluder masks. Default 70.
    pub occluder: u8,
    /// Gray level outside the reduced field of view. Default 0.
    pub outside: u8,
    /// Standard deviation of the Gaussian sensor noise, gray levels (>= 0,
    /// < 40). Default 0.
    pub noise_sigma: f64,
    /// Rim supersampling per axis, 1 to 16. Default 8.
    pub supersampling: u32,
    /// The reduced field of view, pixels; `None`: the whole image.
    pub window: Option<ImageWindow>,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for RenderConfig {
    fn default() -> Self {
        Self {
            background: 40,
            foreground: 220,
            occluder: 70,
            outside: 0,
            noise_sigma: 0.0,
            supersampling: 8,
            window: None,
            seed: 1,
        }
    }
}

impl RenderConfig {
    /// Checks the domains of the fields.
    pub fn validate(&self) -> Result<()> {
        if self.foreground <= self.background {
            return Err(VisionError::InvalidParameter {
                what: "foreground (must be brighter than background)",
                value: f64::from(self.foreground),
            });
        }
        if !(self.noise_sigma.is_finite() && (0.0..40.0).contains(&self.noise_sigma)) {
            return Err(VisionError::InvalidParameter {
                what: "noise_sigma (gray levels, in [0, 40))",
                value: self.noise_sigma,
            });
        }
        if !(1..=16).contains(&self.supersampling) {
            return Err(VisionError::InvalidParameter {
                what: "supersampling (1 to 16)",
                value: f64::from(self.supersampling),
            });
        }
        if let Some(w) = self.window {
            w.validate()?;
        }
        Ok(())
    }
}

/// What changes from frame to frame: the true pose of the target and what is
/// in front of it.
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a> {
    /// True `cMo`.
    pub c_m_o: &'a Pose,
    /// Image-space occluder masks, pixels (painted over everything).
    pub masks: &'a [ImageWindow],
    /// Sheets, camera frame.
    pub sheets: &'a [Sheet],
    /// Clutter blobs, pixels.
    pub blobs: &'a [Blob],
}

/// A half-open rectangle of pixel indices, columns `x0..x1`, rows `y0..y1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct PixelRect {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl PixelRect {
    /// True when the rectangle has no pixel.
    pub fn is_empty(&self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }

    /// True when pixel `(x, y)` is inside.
    #[inline]
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }

    /// The pixels whose centres lie inside `w` (borders included), clipped to
    /// `width x height`.
    pub fn of_window(w: &ImageWindow, width: u32, height: u32) -> Self {
        let lo = |m: f64, n: u32| ((m - 0.5).ceil().max(0.0) as u32).min(n);
        let hi = |m: f64, n: u32| (((m - 0.5).floor() + 1.0).max(0.0) as u32).min(n);
        Self {
            x0: lo(w.u_min, width),
            y0: lo(w.v_min, height),
            x1: hi(w.u_max, width),
            y1: hi(w.v_max, height),
        }
    }

    /// True when the two rectangles share a pixel.
    pub fn intersects(&self, o: &PixelRect) -> bool {
        !self.intersect(o).is_empty()
    }

    /// The rectangle grown by `m` pixels on every side (not clipped).
    pub fn grown(&self, m: u32) -> PixelRect {
        PixelRect {
            x0: self.x0.saturating_sub(m),
            y0: self.y0.saturating_sub(m),
            x1: self.x1.saturating_add(m),
            y1: self.y1.saturating_add(m),
        }
    }

    /// True when `o` lies wholly inside this rectangle.
    pub fn contains_rect(&self, o: &PixelRect) -> bool {
        o.x0 >= self.x0 && o.y0 >= self.y0 && o.x1 <= self.x1 && o.y1 <= self.y1
    }

    fn intersect(&self, o: &PixelRect) -> PixelRect {
        PixelRect {
            x0: self.x0.max(o.x0),
            y0: self.y0.max(o.y0),
            x1: self.x1.min(o.x1),
            y1: self.y1.min(o.y1),
        }
    }

    /// The pixels touched by the continuous box `[u0, u1] x [v0, v1]`, one
    /// pixel of margin, clipped to `clip`.
    fn around(u0: f64, v0: f64, u1: f64, v1: f64, clip: &PixelRect) -> PixelRect {
        let f = |v: f64| v.clamp(-1.0, 1e7) as i64;
        let c = |v: i64, lo: u32, hi: u32| v.clamp(i64::from(lo), i64::from(hi)) as u32;
        PixelRect {
            x0: c(f(u0.floor()) - 1, clip.x0, clip.x1),
            y0: c(f(v0.floor()) - 1, clip.y0, clip.y1),
            x1: c(f(u1.floor()) + 2, clip.x0, clip.x1),
            y1: c(f(v1.floor()) + 2, clip.y0, clip.y1),
        }
    }
}

/// Where a dot landed in the last rendered frame (the truth, for evaluation
/// and overlays).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RenderedDot {
    /// Projection of the dot's centre, pixels (`None` when any of the disk is
    /// at or behind the camera plane).
    pub centre: Option<Pixel>,
    /// Depth of the centre, m.
    pub depth: f64,
    /// The pixels the disk may cover, clipped to the field of view (empty
    /// when not drawn).
    pub rect: PixelRect,
    /// The box `[u_min, v_min, u_max, v_max]` (pixels, not clipped) that holds
    /// the projected disk (zeros when not drawn).
    pub extent: [f64; 4],
}

/// A dot moved into the camera frame for one frame.
#[derive(Clone, Copy, Debug)]
struct CameraDisk {
    c: Vector3<f64>,
    n: Vector3<f64>,
    nc: f64,
    r2: f64,
    r: f64,
    margin: f64,
}

impl CameraDisk {
    /// Distance from the disk's centre of the hit of ray `(x, y, 1)` on the
    /// disk's plane (`None` when the ray misses the plane in front).
    #[inline]
    fn hit_distance2(&self, x: f64, y: f64) -> Option<f64> {
        let nd = self.n.x * x + self.n.y * y + self.n.z;
        if nd.abs() < 1e-12 {
            return None;
        }
        let lambda = self.nc / nd;
        if !(lambda > 0.0) {
            return None;
        }
        let dx = lambda * x - self.c.x;
        let dy = lambda * y - self.c.y;
        let dz = lambda - self.c.z;
        Some(dx * dx + dy * dy + dz * dz)
    }
}

/// The rendered camera. Built once (image buffer, noise table); each
/// [`Self::render`] redraws the frame in place and allocates nothing.
#[derive(Clone, Debug)]
pub struct Renderer {
    camera: CameraIntrinsics,
    dots: Vec<Dot>,
    config: RenderConfig,
    fov: PixelRect,
    image: GrayImage,
    noise: Vec<i8>,
    noise_offset: usize,
    rng: ChaCha8Rng,
    rendered: Vec<RenderedDot>,
}

impl Renderer {
    /// A renderer for `camera` (checked) and the target's `dots` (each
    /// checked; at least one), with `config` (checked).
    pub fn new(camera: CameraIntrinsics, dots: Vec<Dot>, config: RenderConfig) -> Result<Self> {
        camera.validate()?;
        config.validate()?;
        if dots.is_empty() {
            return Err(VisionError::LengthMismatch {
                what: "dots (at least one)",
                expected: 1,
                got: 0,
            });
        }
        for (i, d) in dots.iter().enumerate() {
            d.validate(i)?;
        }
        let (w, h) = (camera.width, camera.height);
        let fov =
            PixelRect::of_window(&config.window.unwrap_or_else(|| camera.full_window()), w, h);
        let pixels = w as usize * h as usize;
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let noise = if config.noise_sigma > 0.0 {
            let len = NOISE_TABLE_MIN.max(2 * pixels);
            (0..len)
                .map(|_| {
                    let g: f64 = StandardNormal.sample(&mut rng);
                    (g * config.noise_sigma).round().clamp(-127.0, 127.0) as i8
                })
                .collect()
        } else {
            Vec::new()
        };
        let n = dots.len();
        Ok(Self {
            camera,
            dots,
            config,
            fov,
            image: GrayImage::new(w, h),
            noise,
            noise_offset: 0,
            rng,
            rendered: vec![RenderedDot::default(); n],
        })
    }

    /// The camera.
    pub fn camera(&self) -> &CameraIntrinsics {
        &self.camera
    }

    /// The configuration.
    pub fn config(&self) -> &RenderConfig {
        &self.config
    }

    /// The target's dots.
    pub fn dots(&self) -> &[Dot] {
        &self.dots
    }

    /// The pixels of the field of view.
    pub fn field_of_view(&self) -> PixelRect {
        self.fov
    }

    /// The last rendered image.
    pub fn image(&self) -> &GrayImage {
        &self.image
    }

    /// Where each dot landed in the last frame (same order as the dots).
    pub fn rendered_dots(&self) -> &[RenderedDot] {
        &self.rendered
    }

    /// Draws the frame: background and noise inside the field of view, the
    /// dots seen through `scene.c_m_o`, the clutter blobs, the sheets (where
    /// they are nearer than the dots), then the masks. Returns the image.
    ///
    /// A non-finite pose, blob or sheet is an error (the image is then left
    /// partly drawn). Allocates nothing.
    pub fn render(&mut self, scene: &Scene<'_>) -> Result<&GrayImage> {
        if !scene.c_m_o.is_finite() {
            return Err(VisionError::InvalidParameter {
                what: "c_m_o (not finite)",
                value: f64::NAN,
            });
        }
        validate_scene(scene)?;
        let span = self.camera.width as usize * self.camera.height as usize;
        if !self.noise.is_empty() {
            self.noise_offset = self.rng.random_range(0..=self.noise.len() - span);
        }
        self.fill_background();
        for k in 0..self.dots.len() {
            self.draw_dot(k, scene.c_m_o);
        }
        for b in scene.blobs {
            self.draw_blob(b);
        }
        for s in scene.sheets {
            self.draw_sheet(s);
        }
        for m in scene.masks {
            let r =
                PixelRect::of_window(m, self.camera.width, self.camera.height).intersect(&self.fov);
            self.paint(&r, self.config.occluder);
        }
        Ok(&self.image)
    }

    #[inline]
    fn noise_at(&self, p: usize) -> i16 {
        if self.noise.is_empty() {
            0
        } else {
            i16::from(self.noise[self.noise_offset + p])
        }
    }

    fn fill_background(&mut self) {
        let w = self.camera.width as usize;
        let fov = self.fov;
        let bg = i16::from(self.config.background);
        let buf: &mut [u8] = &mut self.image;
        buf.fill(self.config.outside);
        for y in fov.y0 as usize..fov.y1 as usize {
            let row = y * w;
            let dst = &mut buf[row + fov.x0 as usize..row + fov.x1 as usize];
            if self.noise.is_empty() {
                dst.fill(self.config.background);
            } else {
                let start = self.noise_offset + row + fov.x0 as usize;
                let src = &self.noise[start..start + dst.len()];
                for (d, &n) in dst.iter_mut().zip(src) {
                    *d = (bg + i16::from(n)).clamp(0, 255) as u8;
                }
            }
        }
    }

    /// Paints `r` with `level` plus noise.
    fn paint(&mut self, r: &PixelRect, level: u8) {
        if r.is_empty() {
            return;
        }
        let w = self.camera.width as usize;
        for y in r.y0 as usize..r.y1 as usize {
            for x in r.x0 as usize..r.x1 as usize {
                let p = y * w + x;
                let v = (i16::from(level) + self.noise_at(p)).clamp(0, 255) as u8;
                self.image.as_mut()[p] = v;
            }
        }
    }

    /// Writes `background + coverage (foreground - background) + noise` at
    /// pixel `p`, keeping the brighter of it and what is there.
    #[inline]
    fn shade(&mut self, p: usize, coverage: f64) {
        let bg = f64::from(self.config.background);
        let fg = f64::from(self.config.foreground);
        let v = (bg + coverage * (fg - bg) + f64::from(self.noise_at(p)))
            .round()
            .clamp(0.0, 255.0) as u8;
        let px = &mut self.image.as_mut()[p];
        *px = (*px).max(v);
    }

    fn draw_dot(&mut self, k: usize, c_m_o: &Pose) {
        let dot = self.dots[k];
        let cam = self.camera;
        let c = c_m_o.transform_point(&dot.o_centre).coords;
        let n = c_m_o.transform_vector(&dot.o_normal).normalize();
        self.rendered[k] = RenderedDot {
            centre: None,
            depth: c.z,
            rect: PixelRect::default(),
            extent: [0.0; 4],
        };
        // in-plane axes of the disk
        let helper = if n.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = n.cross(&helper).normalize();
        let e2 = n.cross(&e1);
        let (mut u0, mut v0, mut u1, mut v1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for i in 0..RIM_SAMPLES {
            let a = core::f64::consts::TAU * i as f64 / RIM_SAMPLES as f64;
            // the chord between rim samples bulges by r (1 - cos(pi/32)) < 0.005 r:
            // pushing the samples out by 1 % bounds the disk
            let p = c + (e1 * a.cos() + e2 * a.sin()) * (dot.radius * 1.01);
            if p.z <= MIN_DEPTH {
                return;
            }
            let u = cam.u0 + cam.px * p.x / p.z;
            let v = cam.v0 + cam.py * p.y / p.z;
            u0 = u0.min(u);
            v0 = v0.min(v);
            u1 = u1.max(u);
            v1 = v1.max(v);
        }
        if c.z <= MIN_DEPTH
            || !(u0.is_finite() && v0.is_finite() && u1.is_finite() && v1.is_finite())
        {
            return;
        }
        self.rendered[k].centre = Some(Pixel::new(
            cam.u0 + cam.px * c.x / c.z,
            cam.v0 + cam.py * c.y / c.z,
        ));
        let rect = PixelRect::around(u0, v0, u1, v1, &self.fov);
        self.rendered[k].rect = rect;
        self.rendered[k].extent = [u0, v0, u1, v1];
        if rect.is_empty() {
            return;
        }
        // footprint of a pixel on the disk's plane, m: distance / focal over
        // the cosine of the viewing angle (clamped near edge-on)
        let dist = c.norm();
        let cos = (n.dot(&c) / dist).abs().max(0.05);
        let footprint = dist / cam.px.min(cam.py) / cos;
        let disk = CameraDisk {
            c,
            n,
            nc: n.dot(&c),
            r2: dot.radius * dot.radius,
            r: dot.radius,
            // the pixel's half-diagonal is 0.71 footprint; 1.0 leaves 40 % for the
            // change of the footprint across the dot
            margin: footprint,
        };
        let s = self.config.supersampling;
        let inv_s = 1.0 / f64::from(s);
        let inv_s2 = inv_s * inv_s;
        let w = cam.width as usize;
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                let uc = f64::from(x) + 0.5;
                let vc = f64::from(y) + 0.5;
                let xc = (uc - cam.u0) / cam.px;
                let yc = (vc - cam.v0) / cam.py;
                let coverage = match disk.hit_distance2(xc, yc) {
                    Some(d2)
                        if {
                            let d = d2.sqrt();
                            d + disk.margin <= disk.r
                        } =>
                    {
                        1.0
                    }
                    Some(d2) if d2.sqrt() - disk.margin >= disk.r => 0.0,
                    _ => {
                        let mut hits = 0u32;
                        for b in 0..s {
                            let vs = f64::from(y) + (f64::from(b) + 0.5) * inv_s;
                            let ys = (vs - cam.v0) / cam.py;
                            for a in 0..s {
                                let us = f64::from(x) + (f64::from(a) + 0.5) * inv_s;
                                let xs = (us - cam.u0) / cam.px;
                                if disk.hit_distance2(xs, ys).is_some_and(|d2| d2 <= disk.r2) {
                                    hits += 1;
                                }
                            }
                        }
                        f64::from(hits) * inv_s2
                    }
                };
                if coverage > 0.0 {
                    self.shade(y as usize * w + x as usize, coverage);
                }
            }
        }
    }

    fn draw_blob(&mut self, b: &Blob) {
        let r = b.radius_px;
        let rect = PixelRect::around(
            b.centre.u - r,
            b.centre.v - r,
            b.centre.u + r,
            b.centre.v + r,
            &self.fov,
        );
        let s = self.config.supersampling;
        let inv_s = 1.0 / f64::from(s);
        let w = self.camera.width as usize;
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                let du = f64::from(x) + 0.5 - b.centre.u;
                let dv = f64::from(y) + 0.5 - b.centre.v;
                let d = du.hypot(dv);
                // 0.71: the pixel's half-diagonal
                let coverage = if d + 0.71 <= r {
                    1.0
                } else if d - 0.71 >= r {
                    0.0
                } else {
                    let mut hits = 0u32;
                    for bb in 0..s {
                        let dv = f64::from(y) + (f64::from(bb) + 0.5) * inv_s - b.centre.v;
                        for a in 0..s {
                            let du = f64::from(x) + (f64::from(a) + 0.5) * inv_s - b.centre.u;
                            if du * du + dv * dv <= r * r {
                                hits += 1;
                            }
                        }
                    }
                    f64::from(hits) * inv_s * inv_s
                };
                if coverage > 0.0 {
                    self.shade(y as usize * w + x as usize, coverage);
                }
            }
        }
    }

    fn draw_sheet(&mut self, sh: &Sheet) {
        let cam = self.camera;
        let normal = sh.c_half_u.cross(&sh.c_half_v);
        let nu2 = sh.c_half_u.norm_squared();
        let nv2 = sh.c_half_v.norm_squared();
        // bound the projection by the corners; a corner behind the camera: the
        // whole field of view is tested
        let mut rect = self.fov;
        let mut bounded = true;
        let (mut u0, mut v0, mut u1, mut v1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let p = sh.c_centre.coords + sh.c_half_u * a + sh.c_half_v * b;
            if p.z <= MIN_DEPTH {
                bounded = false;
                break;
            }
            let u = cam.u0 + cam.px * p.x / p.z;
            let v = cam.v0 + cam.py * p.y / p.z;
            u0 = u0.min(u);
            v0 = v0.min(v);
            u1 = u1.max(u);
            v1 = v1.max(v);
        }
        if bounded {
            rect = PixelRect::around(u0, v0, u1, v1, &self.fov);
        }
        let nc = normal.dot(&sh.c_centre.coords);
        let w = cam.width as usize;
        let level = i16::from(self.config.occluder);
        for y in rect.y0..rect.y1 {
            let yc = (f64::from(y) + 0.5 - cam.v0) / cam.py;
            for x in rect.x0..rect.x1 {
                let xc = (f64::from(x) + 0.5 - cam.u0) / cam.px;
                let nd = normal.x * xc + normal.y * yc + normal.z;
                if nd.abs() < 1e-15 {
                    continue;
                }
                let lambda = nc / nd;
                if !(lambda > MIN_DEPTH) {
                    continue;
                }
                let hit = Vector3::new(lambda * xc, lambda * yc, lambda) - sh.c_centre.coords;
                if hit.dot(&sh.c_half_u).abs() > nu2 || hit.dot(&sh.c_half_v).abs() > nv2 {
                    continue;
                }
                // a dot nearer than the sheet stays in front of it
                if self
                    .rendered
                    .iter()
                    .any(|d| d.rect.contains(x, y) && d.depth < lambda)
                {
                    continue;
                }
                let p = y as usize * w + x as usize;
                self.image.as_mut()[p] = (level + self.noise_at(p)).clamp(0, 255) as u8;
            }
        }
    }
}

fn validate_scene(scene: &Scene<'_>) -> Result<()> {
    for (index, b) in scene.blobs.iter().enumerate() {
        if !(b.centre.u.is_finite() && b.centre.v.is_finite()) {
            return Err(VisionError::InvalidShape {
                what: "blob",
                index,
                reason: "centre is not finite",
            });
        }
        if !(b.radius_px.is_finite() && b.radius_px > 0.0) {
            return Err(VisionError::InvalidShape {
                what: "blob",
                index,
                reason: "radius_px must be finite and > 0",
            });
        }
    }
    for (index, s) in scene.sheets.iter().enumerate() {
        let ok = s
            .c_centre
            .coords
            .iter()
            .chain(s.c_half_u.iter())
            .chain(s.c_half_v.iter())
            .all(|v| v.is_finite());
        if !ok || s.c_half_u.cross(&s.c_half_v).norm() < 1e-15 {
            return Err(VisionError::InvalidShape {
                what: "sheet",
                index,
                reason: "not finite, or half-extents parallel or zero",
            });
        }
    }
    for (index, m) in scene.masks.iter().enumerate() {
        if m.validate().is_err() {
            return Err(VisionError::InvalidShape {
                what: "mask",
                index,
                reason: "bounds not finite or min >= max",
            });
        }
    }
    Ok(())
}
