//! How the figures are drawn: size, resolution (which sizes text and lines)
//! and the units of the image-space axes.

use crate::error::SimError;
use std::path::PathBuf;

/// Size in pixels of the time plots (`errors`, `depth`) with the default
/// [`FigureOptions`].
pub const TIME_PLOT_SIZE: (u32, u32) = (DEFAULT_WIDTH, DEFAULT_WIDTH * 9 / 16);

/// Default width of every figure, px.
pub const DEFAULT_WIDTH: u32 = 1600;
/// Default resolution, dots per inch: text and lines are drawn at
/// `dpi / 100` times their size at 100 dpi.
pub const DEFAULT_DPI: u32 = 160;

/// How the figures are drawn: their width (the height follows: 16:9 for the
/// time plots, the image's aspect ratio for the image plane), the resolution
/// that sizes text and lines, and the units of the image-space axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FigureOptions {
    /// Width, px (400 to 10000). Default [`DEFAULT_WIDTH`].
    pub width: u32,
    /// Dots per inch (50 to 1200): text, lines and margins scale with
    /// `dpi / 100`. Default [`DEFAULT_DPI`].
    pub dpi: u32,
    /// Image-space axes (the image plane, the feature errors) in normalized
    /// coordinates instead of pixels.
    pub normalized: bool,
}

impl Default for FigureOptions {
    fn default() -> Self {
        Self {
            width: DEFAULT_WIDTH,
            dpi: DEFAULT_DPI,
            normalized: false,
        }
    }
}

impl FigureOptions {
    /// Checks the ranges of the fields' docs, and that the plotting area keeps
    /// at least 200 px beside the axes and the legend.
    ///
    /// # Errors
    ///
    /// [`SimError::Invalid`] naming `--figure-width` or `--dpi`.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |key: &str, reason: String| SimError::Invalid {
            path: PathBuf::from("<command line>"),
            key: key.to_string(),
            reason,
        };
        if !(50..=1200).contains(&self.dpi) {
            return Err(bad("--dpi", format!("{} (must be in 50..=1200)", self.dpi)));
        }
        if !(400..=10_000).contains(&self.width) {
            return Err(bad(
                "--figure-width",
                format!("{} (must be in 400..=10000)", self.width),
            ));
        }
        let k = self.scale();
        let fixed = k.px(Y_LABEL_AREA + 2 * MARGIN + LEGEND_WIDTH);
        if self.width < fixed + 200 {
            return Err(bad(
                "--figure-width",
                format!(
                    "{} leaves no room for the plot at {} dpi (at least {} px)",
                    self.width,
                    self.dpi,
                    fixed + 200
                ),
            ));
        }
        Ok(())
    }

    pub(crate) fn scale(&self) -> Scale {
        Scale(f64::from(self.dpi) / 100.0)
    }

    /// Size in pixels of the time plots.
    pub fn time_size(&self) -> (u32, u32) {
        (self.width, self.width * 9 / 16)
    }

    /// Size in pixels of the `image` figure for a camera: the plotting area
    /// keeps the image's aspect ratio (its height clamped to 0.375..=1.5 times
    /// its width for extreme ratios).
    pub fn image_size(&self, cam: &vs_geom::CameraIntrinsics) -> (u32, u32) {
        let k = self.scale();
        let (plot_w, plot_h) = self.image_plot_size(cam);
        (
            plot_w + k.px(Y_LABEL_AREA + 2 * MARGIN + LEGEND_WIDTH),
            plot_h + k.px(X_LABEL_AREA + CAPTION + 2 * MARGIN),
        )
    }

    fn image_plot_size(&self, cam: &vs_geom::CameraIntrinsics) -> (u32, u32) {
        let k = self.scale();
        let plot_w = self
            .width
            .saturating_sub(k.px(Y_LABEL_AREA + 2 * MARGIN + LEGEND_WIDTH))
            .max(1);
        let (w, h) = (f64::from(cam.width), f64::from(cam.height));
        let pw = f64::from(plot_w);
        let plot_h = (pw * h / w).round().clamp(0.375 * pw, 1.5 * pw) as u32;
        (plot_w, plot_h)
    }
}

/// Sizes of text, lines and margins: `dpi / 100` times their size at 100 dpi.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Scale(f64);

impl Scale {
    pub(crate) fn px(self, v: u32) -> u32 {
        (f64::from(v) * self.0).round().max(1.0) as u32
    }
    pub(crate) fn i(self, v: i32) -> i32 {
        (f64::from(v) * self.0).round() as i32
    }
}

/// Width in pixels of the legend panel on the right of every figure, at 100 dpi.
pub(crate) const LEGEND_WIDTH: u32 = 210;
/// Margin, caption and label-area sizes, pixels at 100 dpi.
pub(crate) const MARGIN: u32 = 12;
pub(crate) const CAPTION: u32 = 40;
pub(crate) const X_LABEL_AREA: u32 = 45;
pub(crate) const Y_LABEL_AREA: u32 = 70;
