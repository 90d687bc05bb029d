//! The analytic sensor: true projection, field-of-view window, image-space
//! occluders, planar sheets in the world, random drop-outs, points behind the
//! camera, and pixel noise.

use crate::scenario::{OccluderSpec, SheetFrame, SheetSpec};
use crate::sim::sensor::{FrameTruth, Hidden, Observation, Sensor};
use nalgebra::{Point3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use vs_geom::{CameraIntrinsics, ImagePoint, ImageWindow, Pixel, Pose, project_point};
use vs_predict::FeaturesRef;

impl Sensor for AnalyticSensor {
    fn observe(
        &mut self,
        truth: &FrameTruth<'_>,
        _predicted: FeaturesRef<'_>,
        rng: &mut ChaCha8Rng,
        out: &mut Observation<'_>,
    ) -> Result<(), String> {
        AnalyticSensor::observe(self, truth, rng, out);
        Ok(())
    }
}

/// Where the camera and the target are, for [`AnalyticSensor::visibility`].
struct Placement<'a> {
    c_m_o: &'a Pose,
    w_m_o: Pose,
    w_c: Vector3<f64>,
}

/// A sheet: a rectangle `centre + a u + b v`, `|a|, |b| <= 1`, in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sheet {
    centre: Vector3<f64>,
    half_u: Vector3<f64>,
    half_v: Vector3<f64>,
    normal: Vector3<f64>,
    frame: SheetFrame,
    t_start: f64,
    t_end: f64,
}

impl Sheet {
    fn new(s: &SheetSpec) -> Self {
        let half_u = Vector3::from(s.half_u);
        let half_v = Vector3::from(s.half_v);
        Self {
            centre: Vector3::from(s.centre),
            half_u,
            half_v,
            normal: half_u.cross(&half_v),
            frame: s.frame,
            t_start: s.t_start,
            t_end: s.t_end,
        }
    }

    /// True when the segment from the camera centre `w_c` to the point `w_p`
    /// crosses the rectangle strictly between them.
    fn hides(&self, w_c: &Vector3<f64>, w_p: &Vector3<f64>) -> bool {
        let d = w_p - w_c;
        let denom = self.normal.dot(&d);
        if denom.abs() < 1e-15 {
            return false;
        }
        let lambda = self.normal.dot(&(self.centre - w_c)) / denom;
        if !(lambda > 0.0 && lambda < 1.0) {
            return false;
        }
        let hit = w_c + d * lambda - self.centre;
        let a = hit.dot(&self.half_u) / self.half_u.norm_squared();
        let b = hit.dot(&self.half_v) / self.half_v.norm_squared();
        a.abs() <= 1.0 && b.abs() <= 1.0
    }
}

/// The simulated camera and tracker.
#[derive(Clone, Debug)]
pub struct AnalyticSensor {
    /// True intrinsics (pixels are produced with these).
    pub camera: CameraIntrinsics,
    /// Intrinsics the estimator believes (pixels are converted back with these).
    pub camera_model: CameraIntrinsics,
    /// The field of view (the reduced window, or the whole image).
    pub window: ImageWindow,
    occluders: Vec<OccluderSpec>,
    sheets: Vec<Sheet>,
    dropout: f64,
    pixel_sigma: f64,
}

impl AnalyticSensor {
    /// A sensor from its parts.
    pub fn new(
        camera: CameraIntrinsics,
        camera_model: CameraIntrinsics,
        window: Option<ImageWindow>,
        occluders: &[OccluderSpec],
        sheets: &[SheetSpec],
        dropout: f64,
        pixel_sigma: f64,
    ) -> Self {
        Self {
            camera,
            camera_model,
            window: window.unwrap_or_else(|| camera.full_window()),
            occluders: occluders.to_vec(),
            sheets: sheets.iter().map(Sheet::new).collect(),
            dropout,
            pixel_sigma,
        }
    }

    /// Projects the target through the true `c_m_o` and fills the truth
    /// (`s_true`, `z_true`; NaN for points behind the camera) and the
    /// measurements (visibility, noise). `w_m_c` places the camera in the
    /// world for the sheets. Allocates nothing.
    pub fn observe(&self, truth: &FrameTruth<'_>, rng: &mut ChaCha8Rng, out: &mut Observation<'_>) {
        let w_c = truth.w_m_c.translation();
        let at = Placement {
            c_m_o: truth.c_m_o,
            w_m_o: truth.w_m_c * truth.c_m_o,
            w_c,
        };
        for (i, o_p) in truth.o_points.iter().enumerate() {
            match self.visibility(truth.t, &at, o_p, i, rng) {
                Ok((s, z, pixel)) => {
                    out.s_true[i] = s;
                    out.z_true[i] = z;
                    let noisy = if self.pixel_sigma > 0.0 {
                        let du: f64 = StandardNormal.sample(rng);
                        let dv: f64 = StandardNormal.sample(rng);
                        Pixel::new(
                            pixel.u + self.pixel_sigma * du,
                            pixel.v + self.pixel_sigma * dv,
                        )
                    } else {
                        pixel
                    };
                    out.meas.set(i, self.camera_model.to_normalized(&noisy));
                }
                Err((s, z, _why)) => {
                    out.s_true[i] = s;
                    out.z_true[i] = z;
                    out.meas.hide(i);
                }
            }
        }
    }

    /// The occluders as [`crate::record::log::Overlay`]s (their rectangles in
    /// normalized coordinates of the true camera).
    pub fn occluder_overlays(&self) -> Vec<crate::record::log::Overlay> {
        self.occluders
            .iter()
            .map(|o| {
                let r = &o.rect;
                let corners = [
                    (r.u_min, r.v_min),
                    (r.u_max, r.v_min),
                    (r.u_max, r.v_max),
                    (r.u_min, r.v_max),
                ];
                crate::record::log::Overlay {
                    kind: crate::record::log::OverlayKind::Occluder,
                    t_start: o.t_start,
                    t_end: o.t_end,
                    seen_at: o.t_start,
                    outline: corners
                        .iter()
                        .map(|&(u, v)| self.camera.to_normalized(&Pixel::new(u, v)))
                        .collect(),
                }
            })
            .collect()
    }

    /// Number of sheets.
    pub fn n_sheets(&self) -> usize {
        self.sheets.len()
    }

    /// Sheet `j` as an [`crate::record::log::Overlay`] seen through the true
    /// `c_m_o` (`w_m_c` for a sheet fixed in the world) at time `t`, when it
    /// hides at `t` and all four corners are in front of the camera (`None`
    /// otherwise: a sheet across the camera plane has no bounded outline).
    pub fn sheet_overlay(
        &self,
        j: usize,
        t: f64,
        c_m_o: &Pose,
        w_m_c: &Pose,
    ) -> Option<crate::record::log::Overlay> {
        let sh = self.sheets.get(j)?;
        if !(t >= sh.t_start && t < sh.t_end) {
            return None;
        }
        let c_m_w = w_m_c.inverse();
        let mut outline = Vec::with_capacity(4);
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let p = Point3::from(sh.centre + sh.half_u * a + sh.half_v * b);
            let c_p = match sh.frame {
                SheetFrame::World => c_m_w.transform_point(&p),
                SheetFrame::Object => c_m_o.transform_point(&p),
            };
            // 1 um in front of the camera plane: nearer, x/z is meaningless
            if !(c_p.z > 1e-6) {
                return None;
            }
            outline.push(ImagePoint::new(c_p.x / c_p.z, c_p.y / c_p.z));
        }
        Some(crate::record::log::Overlay {
            kind: crate::record::log::OverlayKind::Sheet,
            t_start: sh.t_start,
            t_end: sh.t_end,
            seen_at: t,
            outline,
        })
    }

    /// Visible: `Ok((s, Z, pixel))`; hidden: `Err((s, Z, why))` with the true
    /// projection (NaN behind the camera).
    #[allow(clippy::type_complexity)]
    fn visibility(
        &self,
        t: f64,
        at: &Placement<'_>,
        o_p: &Point3<f64>,
        index: usize,
        rng: &mut ChaCha8Rng,
    ) -> Result<(ImagePoint, f64, Pixel), (ImagePoint, f64, Hidden)> {
        let (c_m_o, w_m_o, w_c) = (at.c_m_o, &at.w_m_o, &at.w_c);
        let Ok((s, z)) = project_point(c_m_o, o_p, index) else {
            let c_p = c_m_o.transform_point(o_p);
            return Err((
                ImagePoint::new(f64::NAN, f64::NAN),
                c_p.z,
                Hidden::BehindCamera,
            ));
        };
        let pixel = self.camera.to_pixel(&s);
        if !self.window.contains_pixel(&pixel) {
            return Err((s, z, Hidden::OutsideWindow));
        }
        if self
            .occluders
            .iter()
            .any(|o| t >= o.t_start && t < o.t_end && o.rect.contains_pixel(&pixel))
        {
            return Err((s, z, Hidden::Occluded));
        }
        if !self.sheets.is_empty() {
            let w_p = w_m_o.transform_point(o_p).coords;
            let o_c = w_m_o.inverse_transform_point(&Point3::from(*w_c)).coords;
            if self.sheets.iter().any(|sh| {
                t >= sh.t_start
                    && t < sh.t_end
                    && match sh.frame {
                        SheetFrame::World => sh.hides(w_c, &w_p),
                        SheetFrame::Object => sh.hides(&o_c, &o_p.coords),
                    }
            }) {
                return Err((s, z, Hidden::BehindSheet));
            }
        }
        if self.dropout > 0.0 && rng.random::<f64>() < self.dropout {
            return Err((s, z, Hidden::Dropout));
        }
        Ok((s, z, pixel))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use vs_predict::Measurements;

    #[test]
    fn sheet_hides_points_behind_it_only() {
        let sheet = Sheet::new(&SheetSpec {
            frame: SheetFrame::World,
            centre: [0.0, 0.0, 0.5],
            half_u: [0.1, 0.0, 0.0],
            half_v: [0.0, 0.1, 0.0],
            t_start: 0.0,
            t_end: f64::INFINITY,
        });
        let c = Vector3::zeros();
        assert!(sheet.hides(&c, &Vector3::new(0.0, 0.0, 1.0)));
        assert!(
            !sheet.hides(&c, &Vector3::new(0.0, 0.0, 0.4)),
            "in front of the sheet"
        );
        assert!(
            !sheet.hides(&c, &Vector3::new(0.5, 0.0, 1.0)),
            "beside the sheet"
        );
    }

    #[test]
    fn window_and_occluder() {
        let cam = CameraIntrinsics::default();
        let window = ImageWindow::centered_normalized(&cam, 0.12, 0.12).ok();
        let occ = OccluderSpec {
            rect: ImageWindow::new(300.0, 200.0, 340.0, 280.0).expect("valid"),
            t_start: 1.0,
            t_end: 2.0,
        };
        let sensor = AnalyticSensor::new(cam, cam, window, &[occ], &[], 0.0, 0.0);
        let pts = [Point3::new(0.0, 0.0, 0.0), Point3::new(0.1, 0.0, 0.0)];
        let c_m_o = Pose::from_vector6(&[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]).expect("finite");
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut s = [ImagePoint::default(); 2];
        let mut z = [0.0; 2];
        let mut m = Measurements::new(2);
        let w_m_c = Pose::identity();
        let truth = |t| FrameTruth {
            k: 0,
            t,
            c_m_o: &c_m_o,
            w_m_c: &w_m_c,
            o_points: &pts,
        };
        sensor.observe(
            &truth(0.0),
            &mut rng,
            &mut Observation {
                s_true: &mut s,
                z_true: &mut z,
                meas: &mut m,
            },
        );
        assert_eq!(m.visible(), [true, false], "x = 0.2 is outside +-0.12");
        sensor.observe(
            &truth(1.5),
            &mut rng,
            &mut Observation {
                s_true: &mut s,
                z_true: &mut z,
                meas: &mut m,
            },
        );
        assert_eq!(
            m.visible(),
            [false, false],
            "the centre is occluded at t = 1.5"
        );
        assert!((s[1].x - 0.2).abs() < 1e-15, "truth is kept when hidden");
    }
}
