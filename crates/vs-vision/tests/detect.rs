//! The rendered camera and the detector: sub-pixel centroids against the
//! exact projection, components, occluders, the field of view, noise and bad
//! input.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{dist, projected_disk_centroid, square_dots};
use image::GrayImage;
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;
use vs_geom::{CameraIntrinsics, ImageWindow, Pixel, Pose, project_point};
use vs_vision::{
    Blob, Detector, DetectorConfig, Dot, RenderConfig, Renderer, Scene, Sheet, VisionError,
};

fn scene(c_m_o: &Pose) -> Scene<'_> {
    Scene {
        c_m_o,
        masks: &[],
        sheets: &[],
        blobs: &[],
    }
}

fn one_dot() -> Vec<Dot> {
    vec![Dot::new(Point3::origin(), Vector3::z(), 0.005)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Without noise, the detected centroid of a 5 mm dot is within 0.1 px of
    /// the projection of its centre (the requirement), over random
    /// poses at 0.4 to 1.3 m tilted up to 0.6 rad anywhere in the image; and
    /// within 0.03 px of the area centroid of the projected disk, which is
    /// what a centroid measures: the rest is the perspective bias of a disk.
    #[test]
    fn centroid_is_sub_pixel(
        z in 0.4f64..1.3,
        x in -0.3f64..0.3,
        y in -0.25f64..0.25,
        axis in prop::array::uniform3(-1.0f64..1.0),
        tilt in 0.0f64..0.6,
        frac in prop::array::uniform2(0.0f64..1.0),
    ) {
        let a = Vector3::from(axis);
        prop_assume!(a.norm() > 0.1);
        let tu = a.normalize() * tilt;
        // a sub-pixel offset so that the centre falls anywhere in its pixel
        let c_m_o = Pose::from_vector6(&[
            x * z + frac[0] * z / 800.0, y * z + frac[1] * z / 800.0, z, tu.x, tu.y, tu.z,
        ]).unwrap();
        let cam = CameraIntrinsics::default();
        let dots = one_dot();
        let mut r = Renderer::new(cam, dots.clone(), RenderConfig::default()).unwrap();
        let mut det = Detector::new(640, 480, DetectorConfig::default()).unwrap();
        let img = r.render(&scene(&c_m_o)).unwrap();
        let d = det.detect(img).unwrap();
        prop_assert_eq!(d.len(), 1);
        let (s, _) = project_point(&c_m_o, &Point3::origin(), 0).unwrap();
        let truth = cam.to_pixel(&s);
        let area = projected_disk_centroid(&cam, &c_m_o, &dots[0]);
        // 8 x 8 rim supersampling and 8-bit levels: the rim pixels' weights
        // are off by at most 1/128 of a pixel's, 0.03 px covers it with margin
        prop_assert!(dist(d[0].centroid, area) < 0.03, "{:?} vs area centroid {:?}", d[0].centroid, area);
        prop_assert!(dist(d[0].centroid, truth) < 0.1, "{:?} vs projection {:?}", d[0].centroid, truth);
    }
}

#[test]
fn four_dots_and_the_field_of_view() {
    let cam = CameraIntrinsics::default();
    let window = ImageWindow::centered_normalized(&cam, 0.12, 0.12).unwrap();
    let cfg = RenderConfig {
        window: Some(window),
        ..RenderConfig::default()
    };
    let mut r = Renderer::new(cam, square_dots(), cfg).unwrap();
    let mut det = Detector::new(640, 480, DetectorConfig::default()).unwrap();
    // dots at x = +-0.1 (inside the +-0.12 window)
    let c_m_o = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]).unwrap();
    assert_eq!(
        det.detect(r.render(&scene(&c_m_o)).unwrap()).unwrap().len(),
        4
    );
    let img = r.image();
    assert_eq!(img.get_pixel(10, 10).0[0], 0, "outside the window");
    assert_eq!(img.get_pixel(320, 240).0[0], 40, "background inside");
    // shifted right by 0.05 m: the two right dots (x = 0.2) leave the window
    let c_m_o = Pose::from_vector6(&[0.05, 0.0, 0.5, 0.0, 0.0, 0.0]).unwrap();
    let d = det.detect(r.render(&scene(&c_m_o)).unwrap()).unwrap();
    assert_eq!(d.len(), 2);
    assert!(
        d.iter().all(|d| (d.centroid.u - 320.0).abs() < 0.1),
        "the left dots, now at x = 0"
    );
}

#[test]
fn masks_and_sheets_hide_dots_behind_them_only() {
    let cam = CameraIntrinsics::default();
    let mut r = Renderer::new(cam, square_dots(), RenderConfig::default()).unwrap();
    let mut det = Detector::new(640, 480, DetectorConfig::default()).unwrap();
    let c_m_o = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]).unwrap();
    // the left half of the image
    let masks = [ImageWindow::new(0.0, 0.0, 320.0, 480.0).unwrap()];
    let s = Scene {
        masks: &masks,
        ..scene(&c_m_o)
    };
    let d = det.detect(r.render(&s).unwrap()).unwrap();
    assert_eq!(d.len(), 2, "two dots are under the mask");
    // a 4 x 4 cm sheet in front of dot 1 (x = y = -0.05 at Z = 0.5): at 0.4 m
    let front = [Sheet {
        c_centre: Point3::new(-0.04, -0.04, 0.4),
        c_half_u: Vector3::new(0.02, 0.0, 0.0),
        c_half_v: Vector3::new(0.0, 0.02, 0.0),
    }];
    let s = Scene {
        sheets: &front,
        ..scene(&c_m_o)
    };
    assert_eq!(det.detect(r.render(&s).unwrap()).unwrap().len(), 3);
    // the same sheet behind the target (scaled to cover the same pixels)
    let behind = [Sheet {
        c_centre: Point3::new(-0.06, -0.06, 0.6),
        c_half_u: Vector3::new(0.03, 0.0, 0.0),
        c_half_v: Vector3::new(0.0, 0.03, 0.0),
    }];
    let s = Scene {
        sheets: &behind,
        ..scene(&c_m_o)
    };
    assert_eq!(det.detect(r.render(&s).unwrap()).unwrap().len(), 4);
}

#[test]
fn noise_moves_the_centroid_little_and_is_seeded() {
    let cam = CameraIntrinsics::default();
    let dots = one_dot();
    let cfg = RenderConfig {
        noise_sigma: 4.0,
        seed: 7,
        ..RenderConfig::default()
    };
    let c_m_o = Pose::from_vector6(&[0.01, -0.02, 0.6, 0.2, -0.1, 0.3]).unwrap();
    let truth = projected_disk_centroid(&cam, &c_m_o, &dots[0]);
    let mut a = Renderer::new(cam, dots.clone(), cfg).unwrap();
    let mut b = Renderer::new(cam, dots, cfg).unwrap();
    let mut det = Detector::new(640, 480, DetectorConfig::default()).unwrap();
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let ia = a.render(&scene(&c_m_o)).unwrap().clone();
        let ib = b.render(&scene(&c_m_o)).unwrap();
        assert_eq!(&ia, ib, "same seed, same frames");
        let d = det.detect(&ia).unwrap();
        assert_eq!(d.len(), 1);
        worst = worst.max(dist(d[0].centroid, truth));
    }
    // a 6.7 px dot: sigma * sqrt(sum (x - c)^2 over ~200 px) / mass is
    // 4 * 60 / 25000 = 0.01 px; the clipped background noise of the rim box
    // adds a bias of the same order; 0.1 px is 5 times both
    assert!(worst < 0.1, "worst {worst}");
}

fn image_from(rows: &[&str]) -> GrayImage {
    let h = rows.len() as u32;
    let w = rows[0].len() as u32;
    GrayImage::from_fn(w, h, |x, y| {
        let c = rows[y as usize].as_bytes()[x as usize];
        image::Luma([if c == b'#' { 200 } else { 40 }])
    })
}

#[test]
fn components_are_eight_connected_and_merge_late() {
    // a U (two runs joined two rows down), a diagonal pair, and a lone pixel
    let img = image_from(&[
        "#..#......",
        "#..#...#..",
        "####....#.",
        "..........",
        "........#.",
    ]);
    let cfg = DetectorConfig {
        min_area: 1,
        ..DetectorConfig::default()
    };
    let mut det = Detector::new(10, 5, cfg).unwrap();
    let d = det.detect(&img).unwrap();
    assert_eq!(d.len(), 3, "{d:?}");
    assert_eq!(d[0].area, 8);
    assert_eq!(d[1].area, 2);
    assert_eq!(d[2].area, 1);
    // the lone pixel's centroid is its centre
    assert!(dist(d[2].centroid, Pixel::new(8.5, 4.5)) < 1e-12);
    // the diagonal pair: halfway between (7.5, 1.5) and (8.5, 2.5)
    assert!(dist(d[1].centroid, Pixel::new(8.0, 2.0)) < 1e-12);
    // the area filter
    let mut det = Detector::new(10, 5, DetectorConfig::default()).unwrap();
    assert_eq!(det.detect(&img).unwrap().len(), 1, "min_area 3 keeps the U");
}

#[test]
fn bad_input_is_an_error() {
    let cam = CameraIntrinsics::default();
    let bad_dot = vec![Dot::new(Point3::origin(), Vector3::zeros(), 0.005)];
    assert!(matches!(
        Renderer::new(cam, bad_dot, RenderConfig::default()),
        Err(VisionError::InvalidDot { index: 0, .. })
    ));
    let neg = vec![Dot::new(Point3::origin(), Vector3::z(), -1.0)];
    assert!(Renderer::new(cam, neg, RenderConfig::default()).is_err());
    assert!(Renderer::new(cam, vec![], RenderConfig::default()).is_err());
    let dark = RenderConfig {
        foreground: 10,
        ..RenderConfig::default()
    };
    assert!(Renderer::new(cam, one_dot(), dark).is_err());
    let noisy = RenderConfig {
        noise_sigma: f64::NAN,
        ..RenderConfig::default()
    };
    assert!(Renderer::new(cam, one_dot(), noisy).is_err());
    let mut r = Renderer::new(cam, one_dot(), RenderConfig::default()).unwrap();
    let c_m_o = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]).unwrap();
    let blobs = [Blob {
        centre: Pixel::new(f64::NAN, 3.0),
        radius_px: 2.0,
    }];
    let s = Scene {
        blobs: &blobs,
        ..scene(&c_m_o)
    };
    assert!(matches!(
        r.render(&s),
        Err(VisionError::InvalidShape {
            what: "blob",
            index: 0,
            ..
        })
    ));
    let cfg = DetectorConfig {
        background: 200,
        ..DetectorConfig::default()
    };
    assert!(Detector::new(640, 480, cfg).is_err());
    let mut det = Detector::new(320, 240, DetectorConfig::default()).unwrap();
    let img = r.render(&scene(&c_m_o)).unwrap();
    assert!(matches!(
        det.detect(img),
        Err(VisionError::ImageSize { .. })
    ));
    // capacities: a checkerboard has one run per bright pixel
    let board = GrayImage::from_fn(64, 64, |x, y| {
        image::Luma([if (x + y) % 4 == 0 { 200 } else { 40 }])
    });
    let small = DetectorConfig {
        max_runs: 100,
        ..DetectorConfig::default()
    };
    let mut det = Detector::new(64, 64, small).unwrap();
    assert!(matches!(
        det.detect(&board),
        Err(VisionError::TooManyRuns { max: 100, .. })
    ));
    let few = DetectorConfig {
        max_detections: 2,
        min_area: 1,
        ..DetectorConfig::default()
    };
    let mut det = Detector::new(64, 64, few).unwrap();
    assert!(matches!(
        det.detect(&board),
        Err(VisionError::TooManyDetections { max: 2, .. })
    ));
}
