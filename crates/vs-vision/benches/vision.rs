//! Render + detect + associate one 640 x 480 frame of the paper's 4-dot
//! target: `vision/frame/{clean,noisy}`, and the parts alone.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use std::hint::black_box;
use vs_geom::{CameraIntrinsics, ImageWindow, Pixel, Pose};
use vs_vision::{
    Blob, Detector, DetectorConfig, Dot, RenderConfig, Renderer, Scene, Tracker, TrackerConfig,
};

fn dots() -> Vec<Dot> {
    vs_testkit::fixtures::square()
        .iter()
        .map(|&p| Dot::new(p, Vector3::z(), 0.005))
        .collect()
}

fn bench(c: &mut Criterion) {
    let cam = CameraIntrinsics::default();
    // a pose of the paper's B experiment on the way in: Z about 0.7 m, tilted
    let c_m_o = Pose::from_vector6(&[-0.02, -0.01, 0.7, -0.15, 0.12, 0.02]).unwrap();
    let blobs = [Blob {
        centre: Pixel::new(250.0, 200.0),
        radius_px: 4.0,
    }];
    for (name, sigma, window) in [
        ("clean", 0.0, None),
        (
            "noisy_fov_clutter",
            3.0,
            Some(ImageWindow::centered_normalized(&cam, 0.12, 0.12).unwrap()),
        ),
    ] {
        let cfg = RenderConfig {
            noise_sigma: sigma,
            window,
            ..RenderConfig::default()
        };
        let mut r = Renderer::new(cam, dots(), cfg).unwrap();
        let mut det = Detector::new(640, 480, DetectorConfig::default()).unwrap();
        let mut t = Tracker::new(4, 64, TrackerConfig::default()).unwrap();
        let scene = Scene {
            c_m_o: &c_m_o,
            masks: &[],
            sheets: &[],
            blobs: if sigma > 0.0 { &blobs } else { &[] },
        };
        r.render(&scene).unwrap();
        let predicted: Vec<Pixel> = r
            .rendered_dots()
            .iter()
            .map(|d| {
                let p = d.centre.unwrap();
                Pixel::new(p.u + 1.0, p.v - 1.0)
            })
            .collect();
        c.bench_function(&format!("vision/frame/{name}"), |b| {
            b.iter(|| {
                r.render(black_box(&scene)).unwrap();
                let d = det.detect(r.image()).unwrap();
                let m = t.associate(d, black_box(&predicted), None).unwrap();
                black_box(m[0]);
            })
        });
        c.bench_function(&format!("vision/render/{name}"), |b| {
            b.iter(|| {
                black_box(r.render(black_box(&scene)).unwrap());
            })
        });
        c.bench_function(&format!("vision/detect/{name}"), |b| {
            b.iter(|| {
                black_box(det.detect(r.image()).unwrap().len());
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
