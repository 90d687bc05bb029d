//! Camera intrinsics, pixel and normalized coordinates, and image windows.
//!
//! Image features are normalized coordinates `(x, y) = (X/Z, Y/Z)`. Pixels appear
//! only at the camera boundary, with ViSP's convention (no distortion):
//! `u = u0 + px x`, `v = v0 + py y`.

use crate::error::{GeomError, Result};
use serde::{Deserialize, Serialize};

/// A point in normalized image coordinates `(x, y) = (X/Z, Y/Z)` (no unit).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct ImagePoint {
    /// `X/Z`.
    pub x: f64,
    /// `Y/Z`.
    pub y: f64,
}

impl ImagePoint {
    /// A point from its coordinates.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// True when both coordinates are finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

/// A point in pixel coordinates `(u, v)`, u to the right, v down.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Pixel {
    /// Column, pixels.
    pub u: f64,
    /// Row, pixels.
    pub v: f64,
}

impl Pixel {
    /// A pixel from its coordinates.
    pub const fn new(u: f64, v: f64) -> Self {
        Self { u, v }
    }
}

/// Pinhole camera intrinsics without distortion (ViSP's `vpCameraParameters`
/// with the perspective projection without distortion).
///
/// ```
/// use vs_geom::{CameraIntrinsics, ImagePoint};
/// # fn main() -> Result<(), vs_geom::GeomError> {
/// let cam = CameraIntrinsics::new(800.0, 800.0, 320.0, 240.0, 640, 480)?;
/// let p = cam.to_pixel(&ImagePoint::new(0.1, -0.05));
/// assert!((p.u - 400.0).abs() < 1e-12 && (p.v - 200.0).abs() < 1e-12);
/// let back = cam.to_normalized(&p);
/// assert!((back.x - 0.1).abs() < 1e-15);
/// # Ok(()) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraIntrinsics {
    /// Ratio between the focal length and the pixel width, pixels (> 0).
    pub px: f64,
    /// Ratio between the focal length and the pixel height, pixels (> 0).
    pub py: f64,
    /// Principal point column, pixels.
    pub u0: f64,
    /// Principal point row, pixels.
    pub v0: f64,
    /// Image width, pixels (> 0).
    pub width: u32,
    /// Image height, pixels (> 0).
    pub height: u32,
}

impl Default for CameraIntrinsics {
    /// 640 x 480, `px = py = 800`, principal point at the centre.
    fn default() -> Self {
        Self {
            px: 800.0,
            py: 800.0,
            u0: 320.0,
            v0: 240.0,
            width: 640,
            height: 480,
        }
    }
}

impl CameraIntrinsics {
    /// Checked constructor: focal ratios finite and positive, principal point
    /// finite, sizes non-zero.
    pub fn new(px: f64, py: f64, u0: f64, v0: f64, width: u32, height: u32) -> Result<Self> {
        let c = Self {
            px,
            py,
            u0,
            v0,
            width,
            height,
        };
        c.validate()?;
        Ok(c)
    }

    /// Checks the invariants of [`Self::new`] (for values built by hand or by serde).
    pub fn validate(&self) -> Result<()> {
        for (what, value) in [("px", self.px), ("py", self.py)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(GeomError::InvalidIntrinsics { what, value });
            }
        }
        for (what, value) in [("u0", self.u0), ("v0", self.v0)] {
            if !value.is_finite() {
                return Err(GeomError::InvalidIntrinsics { what, value });
            }
        }
        for (what, value) in [("width", self.width), ("height", self.height)] {
            if value == 0 {
                return Err(GeomError::InvalidIntrinsics {
                    what,
                    value: f64::from(value),
                });
            }
        }
        Ok(())
    }

    /// `u = u0 + px x`, `v = v0 + py y`.
    #[inline]
    pub fn to_pixel(&self, s: &ImagePoint) -> Pixel {
        Pixel::new(self.u0 + self.px * s.x, self.v0 + self.py * s.y)
    }

    /// `x = (u - u0)/px`, `y = (v - v0)/py`.
    #[inline]
    pub fn to_normalized(&self, p: &Pixel) -> ImagePoint {
        ImagePoint::new((p.u - self.u0) / self.px, (p.v - self.v0) / self.py)
    }

    /// The window of the whole image, `[0, width] x [0, height]` in pixels.
    pub fn full_window(&self) -> ImageWindow {
        ImageWindow {
            u_min: 0.0,
            v_min: 0.0,
            u_max: f64::from(self.width),
            v_max: f64::from(self.height),
        }
    }
}

/// An axis-aligned rectangle of the image, in pixels: the whole image, or an
/// artificially smaller field of view (the paper's "blue box").
///
/// ```
/// use vs_geom::{CameraIntrinsics, ImagePoint, ImageWindow};
/// # fn main() -> Result<(), vs_geom::GeomError> {
/// let cam = CameraIntrinsics::default();
/// // +-0.12 in normalized coordinates around the principal point
/// let fov = ImageWindow::centered_normalized(&cam, 0.12, 0.12)?;
/// assert!(fov.contains(&cam, &ImagePoint::new(0.1, -0.1)));
/// assert!(!fov.contains(&cam, &ImagePoint::new(0.13, 0.0)));
/// # Ok(()) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageWindow {
    /// Left edge, pixels.
    pub u_min: f64,
    /// Top edge, pixels.
    pub v_min: f64,
    /// Right edge, pixels.
    pub u_max: f64,
    /// Bottom edge, pixels.
    pub v_max: f64,
}

impl ImageWindow {
    /// Checked constructor: finite bounds with `min < max` on both axes.
    pub fn new(u_min: f64, v_min: f64, u_max: f64, v_max: f64) -> Result<Self> {
        let w = Self {
            u_min,
            v_min,
            u_max,
            v_max,
        };
        w.validate()?;
        Ok(w)
    }

    /// Checks the invariants of [`Self::new`].
    pub fn validate(&self) -> Result<()> {
        for (what, min, max) in [("u", self.u_min, self.u_max), ("v", self.v_min, self.v_max)] {
            if !(min.is_finite() && max.is_finite() && min < max) {
                return Err(GeomError::InvalidWindow { what, min, max });
            }
        }
        Ok(())
    }

    /// The window `|x| <= half_x`, `|y| <= half_y` in normalized coordinates,
    /// converted to pixels with `cam`.
    pub fn centered_normalized(cam: &CameraIntrinsics, half_x: f64, half_y: f64) -> Result<Self> {
        Self::new(
            cam.u0 - cam.px * half_x,
            cam.v0 - cam.py * half_y,
            cam.u0 + cam.px * half_x,
            cam.v0 + cam.py * half_y,
        )
    }

    /// True when the pixel lies inside the window (borders included).
    #[inline]
    pub fn contains_pixel(&self, p: &Pixel) -> bool {
        p.u >= self.u_min && p.u <= self.u_max && p.v >= self.v_min && p.v <= self.v_max
    }

    /// True when the normalized point, seen by `cam`, lies inside the window.
    #[inline]
    pub fn contains(&self, cam: &CameraIntrinsics, s: &ImagePoint) -> bool {
        self.contains_pixel(&cam.to_pixel(s))
    }

    /// Signed distance in pixels from the pixel to the nearest border: positive
    /// inside, negative outside (the L-infinity distance to the box edges).
    pub fn border_distance(&self, p: &Pixel) -> f64 {
        let du = (p.u - self.u_min).min(self.u_max - p.u);
        let dv = (p.v - self.v_min).min(self.v_max - p.v);
        du.min(dv)
    }

    /// Width in pixels.
    pub fn width(&self) -> f64 {
        self.u_max - self.u_min
    }

    /// Height in pixels.
    pub fn height(&self) -> f64 {
        self.v_max - self.v_min
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_intrinsics() {
        assert!(matches!(
            CameraIntrinsics::new(0.0, 800.0, 320.0, 240.0, 640, 480),
            Err(GeomError::InvalidIntrinsics { what: "px", .. })
        ));
        assert!(CameraIntrinsics::new(800.0, f64::NAN, 320.0, 240.0, 640, 480).is_err());
        assert!(CameraIntrinsics::new(800.0, 800.0, 320.0, 240.0, 0, 480).is_err());
        assert!(ImageWindow::new(10.0, 0.0, 5.0, 10.0).is_err());
    }

    #[test]
    fn window_contains_and_distance() {
        let cam = CameraIntrinsics::default();
        let w = cam.full_window();
        assert!(w.contains_pixel(&Pixel::new(0.0, 0.0)));
        assert!(!w.contains_pixel(&Pixel::new(-0.1, 10.0)));
        assert!((w.border_distance(&Pixel::new(10.0, 100.0)) - 10.0).abs() < 1e-12);
        assert!(w.border_distance(&Pixel::new(-3.0, 100.0)) < 0.0);
    }
}
