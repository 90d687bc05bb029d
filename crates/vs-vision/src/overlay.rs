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

fn segment(img: &mut RgbImage, a: Pixel, b: Pixel, c: Rgb<u8>) {
    let n = (b.u - a.u).abs().max((b.v - a.v).abs()).ceil().max(1.0) as usize;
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
    let n = (core::f64::consts::TAU * r).ceil().max(8.0) as usize;
    for k in 0..n {
        let a = core::f64::consts::TAU * k as f64 / n as f64;
        put(img, p.u + r * a.cos(), p.v + r * a.sin(), c);
    }
}
