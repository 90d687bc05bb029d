//! The figures of a run, as in Figs 1-4 of the paper: image-plane paths, feature
//! errors `e_i(t)` and depth errors `|Z_m,i - Z_i|`, each written as SVG and PNG.
//!
//! One colour per feature (the order of [`FEATURE_COLORS`]) in every figure;
//! the line style tells the phases apart, as in the paper: solid while the
//! feature is measured, dashed while it is predicted, and in the image a thin
//! line of a lighter tint for the true path of a predicted feature (the
//! "expected ones" of Fig. 2). The field-of-view window is a blue box,
//! occluders and sheets translucent areas. Image-space axes are in pixels
//! (normalized coordinates as an option, [`FigureOptions::normalized`]).
//! Titles name the quantity, never the run: the run name is the caption of
//! `index.html`.
//!
//! Text is rendered with the bundled DejaVu Sans (pure Rust, through plotters'
//! `ab_glyph` feature): no system font library is needed.
//!
//! The module is split by concept: [`options`](FigureOptions) (size,
//! resolution, units), `clip` (pieces, clipping, axis ranges), `legend`,
//! `image_plane` and `time_series` (the two kinds of figure).

mod clip;
mod image_plane;
mod legend;
mod options;
mod time_series;

pub use options::{DEFAULT_DPI, DEFAULT_WIDTH, FigureOptions, TIME_PLOT_SIZE};

use crate::error::SimError;
use crate::record::log::RunLog;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The colours of the features, in order (feature `i` takes entry
/// `i % 10`): the ten of Tableau's palette, distinct in print and for most
/// colour-blind readers.
pub const FEATURE_COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of feature `i` ([`FEATURE_COLORS`], cycling).
pub fn feature_color(i: usize) -> RGBColor {
    FEATURE_COLORS[i % FEATURE_COLORS.len()]
}

/// The lighter tint of a feature's colour for its true path while it is
/// predicted: half-way to white.
pub fn true_path_color(c: RGBColor) -> RGBColor {
    let t = |v: u8| ((u16::from(v) + 255) / 2) as u8;
    RGBColor(t(c.0), t(c.1), t(c.2))
}

/// The line styles' swatches in the legends (the features' colours carry the
/// identity, this neutral colour the style).
pub const STYLE_SWATCH: RGBColor = RGBColor(60, 60, 60);
/// The field-of-view window (the paper's "blue box").
pub const WINDOW: RGBColor = RGBColor(0, 0, 200);
/// Image-space occluders (translucent fill, outline).
pub const OCCLUDER: RGBColor = RGBColor(90, 90, 90);
/// Sheets seen in the image (translucent fill, outline).
pub const SHEET: RGBColor = RGBColor(160, 110, 40);
/// Opacity of the occluders' and sheets' fill.
pub(crate) const AREA_ALPHA: f64 = 0.18;
/// Desired features, one colour per task (black for the first task, then
/// purple as the second task of Fig. 4a; further tasks cycle through the rest).
pub const TASK_COLORS: [RGBColor; 5] = [
    RGBColor(0, 0, 0),
    RGBColor(150, 0, 190),
    RGBColor(230, 120, 0),
    RGBColor(0, 140, 140),
    RGBColor(120, 70, 20),
];
/// Final positions of the features in the image.
pub const FINAL: RGBColor = RGBColor(0, 0, 0);
/// Task switches in the time plots.
pub const TASK_SWITCH: RGBColor = RGBColor(140, 140, 140);

/// The lowest the depth plot's log axis goes, m: below it an error is drawn
/// at it. Above it the axis follows the data (its lowest decade is the
/// smallest positive error's; an error of exactly zero is drawn at the bottom).
pub const DEPTH_ERROR_FLOOR: f64 = 1e-18;

/// The stems of the figures [`write_figures`] writes, in order (each as `.svg` and `.png`).
pub const FIGURE_STEMS: [&str; 3] = ["image", "errors", "depth"];

/// The family name under which the bundled font is registered with plotters.
pub(crate) const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the bundled font (DejaVu Sans, `assets/`) with plotters once per
/// process, as [`FONT`]; every figure of the crate draws its text with it.
pub(crate) fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the bundled DejaVuSans.ttf is not a valid font".to_string())
        })
        .clone()
}

/// Writes the three figures of `log` into `dir` (created if missing), each as SVG
/// and PNG, with the default [`FigureOptions`]: `image` (image-plane paths in
/// pixels, v down, with the field-of-view window, occluders and sheets, the
/// desired features of each task, initial and final positions), `errors`
/// (`e_i(t) = ||s_i(t) - s_i*||` of Figs 1c, 2b, 3b, 4c, pixels) and `depth`
/// (`|Z_m,i(t) - Z_i(t)|` of Figs 2c and 3c, metres, on a log axis that
/// follows the data down to [`DEPTH_ERROR_FLOOR`]).
///
/// Returns the paths written, in the order of [`FIGURE_STEMS`], SVG before PNG.
/// Non-finite values are skipped (the curve breaks there); an empty log or a
/// single frame gives figures with axes and whatever points there are.
///
/// # Errors
///
/// [`SimError::Output`] naming the file when the directory cannot be created,
/// when a figure cannot be drawn or written, or when the log is inconsistent
/// (a frame whose per-feature vectors do not have one entry per feature, a task
/// index without desired features, invalid intrinsics or window; then the path
/// is `dir`).
///
/// # Example
///
/// ```
/// use vs_geom::{CameraIntrinsics, ImagePoint};
/// use vs_sim::RunLog;
/// # fn main() -> Result<(), vs_sim::SimError> {
/// let log = RunLog {
///     name: "empty".into(),
///     camera: CameraIntrinsics::default(),
///     window: None,
///     s_star: vec![vec![ImagePoint::new(0.0, 0.0)]],
///     frames: Vec::new(),
///     period: 0.04,
///     joint_names: Vec::new(),
///     overlays: Vec::new(),
///     horizons: Vec::new(),
/// };
/// let dir = std::env::temp_dir().join(format!("vs-sim-doc-figures-{}", std::process::id()));
/// let written = vs_sim::figures::write_figures(&log, &dir)?;
/// assert_eq!(written.len(), 6);
/// assert!(written.iter().all(|p| p.exists()));
/// # std::fs::remove_dir_all(&dir).ok();
/// # Ok(()) }
/// ```
pub fn write_figures(log: &RunLog, dir: &Path) -> Result<Vec<PathBuf>, SimError> {
    write_figures_with(log, dir, &FigureOptions::default())
}

/// Size in pixels of the `image` figure for a camera with the default
/// [`FigureOptions`] (see [`FigureOptions::image_size`]).
///
/// ```
/// let (w, h) = vs_sim::figures::image_figure_size(&vs_geom::CameraIntrinsics::default());
/// assert!(w >= 1600 && h > 900);
/// ```
pub fn image_figure_size(cam: &vs_geom::CameraIntrinsics) -> (u32, u32) {
    FigureOptions::default().image_size(cam)
}

/// [`write_figures`] with the given size, resolution and units.
///
/// # Errors
///
/// As [`write_figures`], and [`SimError::Invalid`] for options out of range
/// ([`FigureOptions::validate`]).
pub fn write_figures_with(
    log: &RunLog,
    dir: &Path,
    options: &FigureOptions,
) -> Result<Vec<PathBuf>, SimError> {
    options.validate()?;
    validate(log).map_err(|reason| output(dir, reason))?;
    ensure_font().map_err(|reason| output(dir, reason))?;
    std::fs::create_dir_all(dir).map_err(|e| output(dir, e))?;

    let mut written = Vec::with_capacity(2 * FIGURE_STEMS.len());
    let image = image_plane::ImageFigure::new(log, options);
    write_figure(&image, dir, FIGURE_STEMS[0], &mut written)?;
    let errors = time_series::TimeFigure::errors(log, options);
    write_figure(&errors, dir, FIGURE_STEMS[1], &mut written)?;
    let depth = time_series::TimeFigure::depth(log, options);
    write_figure(&depth, dir, FIGURE_STEMS[2], &mut written)?;
    Ok(written)
}

fn output(path: &Path, reason: impl ToString) -> SimError {
    SimError::Output {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    }
}

/// Checks that every per-feature vector has one entry per feature and that every
/// task index has desired features, so that drawing never indexes out of bounds.
fn validate(log: &RunLog) -> Result<(), String> {
    log.camera
        .validate()
        .map_err(|e| format!("run `{}`: camera: {e}", log.name))?;
    if let Some(w) = &log.window {
        w.validate()
            .map_err(|e| format!("run `{}`: window: {e}", log.name))?;
    }
    let n = log.n_features();
    for (task, s_star) in log.s_star.iter().enumerate() {
        if s_star.len() != n {
            return Err(format!(
                "run `{}`: s_star[{task}] has {} features, s_star[0] has {n}",
                log.name,
                s_star.len()
            ));
        }
    }
    for (index, f) in log.frames.iter().enumerate() {
        for (what, len) in [
            ("s", f.s.len()),
            ("measured", f.measured.len()),
            ("s_true", f.s_true.len()),
            ("z_true", f.z_true.len()),
            ("z_model", f.z_model.len()),
        ] {
            if len != n {
                return Err(format!(
                    "run `{}`: frame {index} (k = {}): `{what}` has {len} entries, expected {n} (one per feature)",
                    log.name, f.k
                ));
            }
        }
        if f.task >= log.s_star.len() {
            return Err(format!(
                "run `{}`: frame {index} (k = {}): task {} has no desired features ({} tasks)",
                log.name,
                f.k,
                f.task,
                log.s_star.len()
            ));
        }
    }
    Ok(())
}

/// A figure drawable on any plotters backend.
pub(crate) trait Figure {
    /// Size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws the whole figure on `root`.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>;
}

/// Writes `stem.svg` and `stem.png` into `dir`, appending their paths to `written`.
fn write_figure<F: Figure>(
    fig: &F,
    dir: &Path,
    stem: &str,
    written: &mut Vec<PathBuf>,
) -> Result<(), SimError> {
    let svg = dir.join(format!("{stem}.svg"));
    {
        let root = SVGBackend::new(&svg, fig.size()).into_drawing_area();
        fig.draw(&root).map_err(|e| output(&svg, e))?;
        root.present().map_err(|e| output(&svg, e))?;
    }
    written.push(svg);
    let png = dir.join(format!("{stem}.png"));
    {
        let root = BitMapBackend::new(&png, fig.size()).into_drawing_area();
        fig.draw(&root).map_err(|e| output(&png, e))?;
        root.present().map_err(|e| output(&png, e))?;
    }
    written.push(png);
    Ok(())
}
