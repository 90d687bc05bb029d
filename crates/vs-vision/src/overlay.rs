//! A sample image for people: the rendered frame in gray with, per feature,
//! the gate (red circle) around its centre (red cross), the detections (green
//! crosses) and a yellow segment from each gate centre to the detection
//! associated with it. PNG through the `image` crate.

use crate::detect::Detection;
use crate::error::{Result, VisionError};
use crate::track::FeatureMatch;
use image::{GrayImage, ImageFormat, Rgb, RgbImage};
use std::path::Path;
use vs_geom::Pixel;

const RED: Rgb<u8> = Rgb([230, 40, 40]);
const GREEN: Rgb<u8> = Rgb([40, 220, 60]);
const YELLOW: Rgb<u8> = Rgb([240, 220, 40]);

/// The overlay of `detections`, the gate `centres` (one per feature, `None`
/// for no gate) of radius `gate_px`, and the `matches`, on `image`.
pub fn draw_overlay(
    image: &GrayImage,
    detections: &[Detection],
    centres: &[Option<Pixel>],
    matches: &[FeatureMatch],
    gate_px: f64,
) -> RgbImage {
    let mut out = RgbImage::from_fn(image.width(), image.height(), |x, y| {
        let g = image.get_pixel(x, y).0[0];
        Rgb([g, g, g])
    });
    for d in detections {
        cross(&mut out, d.centroid, 4.0, GREEN);
    }
    for (i, c) in centres.iter().enumerate() {
        let Some(c) = c else { continue };
        circle(&mut out, *c, gate_px, RED);
        cross(&mut out, *c, 3.0, RED);
        if let Some(j) = matches.get(i).and_then(FeatureMatch::detection)
            && let Some(d) = detections.get(j)
        {
            segment(&mut out, *c, d.centroid, YELLOW);
        }
    }
    out
}

/// Writes `image` as a PNG file.
pub fn write_png(path: &Path, image: &RgbImage) -> Result<()> {
    image
        .save_with_format(path, ImageFormat::Png)
        .map_err(|e| VisionError::Image {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
}

fn put(img: &mut RgbImage, u: f64, v: f64, c: Rgb<u8>) {
    if u >= 0.0 && v >= 0.0 && u < f64::from(img.width()) && v < f64::from(img.height()) {
        img.put_pixel(u as u32, v as u32, c);
    }
}

/// The most points a segment or a circle is drawn with: four per pixel of the
/// image's width plus height. A shape larger than that (a gate of 1e16 px, a
/// gate centre far outside the image) is drawn with gaps; it was drawn with
/// one point per pixel of its length, which for a gate of 1e16 px never ended.
fn max_points(img: &RgbImage) -> f64 {
    4.0 * (f64::from(img.width()) + f64::from(img.height()))
}

fn segment(img: &mut RgbImage, a: Pixel, b: Pixel, c: Rgb<u8>) {
    let n = (b.u - a.u)
        .abs()
        .max((b.v - a.v).abs())
        .ceil()
        .clamp(1.0, max_points(img).max(1.0)) as usize;
    for k in 0..=n {
        let t = k as f64 / n as f64;
        put(img, a.u + t * (b.u - a.u), a.v + t * (b.v - a.v), c);
    }
}

fn cross(img: &mut RgbImage, p: Pixel, r: f64, c: Rgb<u8>) {
    segment(img, Pixel::new(p.u - r, p.v), Pixel::new(p.u + r, p.v), c);
    segment(img, Pixel::new(p.u, p.v - r), Pixel::new(p.u, p.v + r), c);
}

fn circle(img: &mut RgbImage, p: Pixel, r: f64, c: Rgb<u8>) {
    let n = (core::f64::consts::TAU * r)
        .ceil()
        .clamp(8.0, max_points(img).max(8.0)) as usize;
    for k in 0..n {
        let a = core::f64::consts::TAU * k as f64 / n as f64;
        put(img, p.u + r * a.cos(), p.v + r * a.sin(), c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A gate of 1e16 px, or a centre 1e15 px away, is drawn at once (they
    /// were drawn one point per pixel of their length: forever).
    #[test]
    fn huge_gates_and_far_centres_are_drawn_at_once() {
        let image = GrayImage::new(64, 48);
        let start = std::time::Instant::now();
        let centres = [Some(Pixel::new(32.0, 24.0)), Some(Pixel::new(1e15, -1e15))];
        let out = draw_overlay(&image, &[], &centres, &[], 1e16);
        let far = [Some(Pixel::new(32.0, 24.0))];
        let det = [Detection {
            centroid: Pixel::new(1e15, 1e15),
            ..Detection::default()
        }];
        let matches = [FeatureMatch::Associated {
            detection: 0,
            distance_px: 1.0,
        }];
        let _ = draw_overlay(&image, &det, &far, &matches, 5.0);
        assert_eq!(out.dimensions(), (64, 48));
        // 1.7e3 points a shape: microseconds; a second is far above
        assert!(start.elapsed().as_secs_f64() < 1.0, "{:?}", start.elapsed());
    }
}
