//! Render, detect and associate allocate nothing once built: a counting
//! global allocator watches 200 frames of a moving target with noise, a
//! reduced field of view, a mask, a sheet and clutter, through both gatings.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use nalgebra::{Point3, Vector3};
use vs_geom::{CameraIntrinsics, ImageWindow, Pixel, Pose};
use vs_vision::{
    Blob, Detector, DetectorConfig, Gating, RenderConfig, Renderer, Scene, Sheet, Tracker,
    TrackerConfig,
};

#[global_allocator]
static GLOBAL: vs_testkit::CountingAllocator = vs_testkit::CountingAllocator;

#[test]
fn per_frame_path_allocates_nothing() {
    let cam = CameraIntrinsics::default();
    let cfg = RenderConfig {
        noise_sigma: 3.0,
        window: Some(ImageWindow::centered_normalized(&cam, 0.3, 0.25).unwrap()),
        ..RenderConfig::default()
    };
    let mut r = Renderer::new(cam, common::square_dots(), cfg).unwrap();
    let mut det = Detector::new(640, 480, DetectorConfig::default()).unwrap();
    let mut trackers = [
        Tracker::new(4, 64, TrackerConfig::default()).unwrap(),
        Tracker::new(
            4,
            64,
            TrackerConfig {
                gating: Gating::LastSeen,
                ..TrackerConfig::default()
            },
        )
        .unwrap(),
    ];
    let masks = [ImageWindow::new(300.0, 0.0, 340.0, 480.0).unwrap()];
    let sheets = [Sheet {
        c_centre: Point3::new(0.05, 0.05, 0.3),
        c_half_u: Vector3::new(0.01, 0.0, 0.0),
        c_half_v: Vector3::new(0.0, 0.01, 0.0),
    }];
    let blobs = [
        Blob {
            centre: Pixel::new(250.0, 200.0),
            radius_px: 4.0,
        },
        Blob {
            centre: Pixel::new(260.0, 205.0),
            radius_px: 3.0,
        },
    ];
    let mut predicted = [Pixel::default(); 4];
    let mut associated = 0usize;
    let tracking = vs_testkit::track();
    for k in 0..200 {
        let a = k as f64 * 0.01;
        let c_m_o = Pose::from_vector6(&[
            0.05 * a.sin(),
            0.03 * a.cos(),
            0.5 + 0.1 * a.sin(),
            0.1,
            -0.2 * a.cos(),
            a,
        ])
        .unwrap();
        let scene = Scene {
            c_m_o: &c_m_o,
            masks: if k % 50 < 20 { &masks } else { &[] },
            sheets: &sheets,
            blobs: &blobs,
        };
        r.render(&scene).unwrap();
        for (p, d) in predicted.iter_mut().zip(r.rendered_dots()) {
            let c = d.centre.unwrap();
            *p = Pixel::new(c.u + 1.0, c.v - 0.5);
        }
        let d = det.detect(r.image()).unwrap();
        for t in &mut trackers {
            let m = if k == 0 {
                t.associate_around(d, &predicted).unwrap()
            } else {
                t.associate(d, &predicted, None).unwrap()
            };
            associated += m.iter().filter(|m| m.detection().is_some()).count();
        }
    }
    let n = tracking.count();
    drop(tracking);
    assert!(associated > 800, "the frames did associate ({associated})");
    assert_eq!(n, 0, "{n} allocations in 200 frames");
}
