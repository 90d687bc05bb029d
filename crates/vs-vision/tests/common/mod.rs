//! Fixtures shared by the integration tests.

#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use nalgebra::Vector3;
use vs_geom::{CameraIntrinsics, Pixel, Pose};
use vs_vision::{Detection, Dot, RenderedDot};

/// The paper's 10 cm square ([`vs_testkit::fixtures::square`]) with 5 mm dots.
pub fn square_dots() -> Vec<Dot> {
    vs_testkit::fixtures::square()
        .iter()
        .map(|&p| Dot::new(p, Vector3::z(), 0.005))
        .collect()
}

/// The area centroid of the projection of a disk, from its rim projected at
/// 4096 points (the projection of a disk is an ellipse, so the polygon
/// converges to it; at 4096 vertices its centroid is within 1e-5 px).
pub fn projected_disk_centroid(cam: &CameraIntrinsics, c_m_o: &Pose, dot: &Dot) -> Pixel {
    let c = c_m_o.transform_point(&dot.o_centre).coords;
    let n = c_m_o.transform_vector(&dot.o_normal).normalize();
    let helper = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = n.cross(&helper).normalize();
    let e2 = n.cross(&e1);
    let k = 4096;
    let pts: Vec<(f64, f64)> = (0..k)
        .map(|i| {
            let a = core::f64::consts::TAU * i as f64 / k as f64;
            let p = c + (e1 * a.cos() + e2 * a.sin()) * dot.radius;
            (cam.u0 + cam.px * p.x / p.z, cam.v0 + cam.py * p.y / p.z)
        })
        .collect();
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..k {
        let (x0, y0) = pts[i];
        let (x1, y1) = pts[(i + 1) % k];
        let cr = x0 * y1 - x1 * y0;
        a += cr;
        cx += (x0 + x1) * cr;
        cy += (y0 + y1) * cr;
    }
    Pixel::new(cx / (3.0 * a), cy / (3.0 * a))
}

/// Distance between two pixels.
pub fn dist(a: Pixel, b: Pixel) -> f64 {
    (a.u - b.u).hypot(a.v - b.v)
}

/// The true source of a detection: the dot whose projected centre is nearest,
/// if within `radius_px + 2` pixels (a fragment or a clutter blob otherwise).
pub fn source(det: &Detection, dots: &[RenderedDot], radius_px: f64) -> Option<usize> {
    dots.iter()
        .enumerate()
        .filter_map(|(i, d)| d.centre.map(|c| (i, dist(c, det.centroid))))
        .filter(|&(_, e)| e <= radius_px + 2.0)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}
