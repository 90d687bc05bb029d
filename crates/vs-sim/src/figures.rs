//! The figures of a run, as in Figs 1-4 of the paper: image-plane paths, feature
//! errors `e_i(t)` and depth errors `|Z_m,i - Z_i|`, each written as SVG and PNG.
//!
//! Text is rendered with the bundled DejaVu Sans (pure Rust, through plotters'
//! `ab_glyph` feature): no system font library is needed.
//!
//! Colours follow the paper: in the image, measured paths are green and predicted
//! paths blue, the true path of a predicted feature red (the "expected ones" of
//! Fig. 2), the field-of-view window a blue box; in the time plots, measured phases
//! are red and predicted phases blue (Figs 2b, 2c, 3b, 3c, 4c).

use crate::{RunLog, SimError};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Measured parts of the image-plane paths (green, Figs 2a and 3a).
pub const MEASURED_PATH: RGBColor = RGBColor(0, 160, 0);
/// Predicted parts of every curve (blue, Figs 2 and 3).
pub const PREDICTED: RGBColor = RGBColor(0, 0, 255);
/// Measured parts of the time plots (red, Figs 2b and 3b), and the true path of a
/// feature while it is predicted in the image (red, Fig. 2a).
pub const MEASURED_CURVE: RGBColor = RGBColor(220, 0, 0);
/// The field-of-view window (the paper's "blue box"), lighter than [`PREDICTED`].
pub const WINDOW: RGBColor = RGBColor(70, 130, 180);
/// Desired features, one colour per task (green for the first task and purple
/// for the second, as in Fig. 4a; further tasks cycle through the rest).
pub const TASK_COLORS: [RGBColor; 5] = [
    RGBColor(0, 110, 0),
    RGBColor(150, 0, 190),
    RGBColor(230, 120, 0),
    RGBColor(0, 140, 140),
    RGBColor(120, 70, 20),
];
/// Initial positions of the features in the image.
pub const INITIAL: RGBColor = RGBColor(200, 0, 0);
/// Final positions of the features in the image.
pub const FINAL: RGBColor = RGBColor(0, 0, 0);
/// Task switches in the time plots.
const TASK_SWITCH: RGBColor = RGBColor(140, 140, 140);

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

    fn scale(&self) -> Scale {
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
struct Scale(f64);

impl Scale {
    fn px(self, v: u32) -> u32 {
        (f64::from(v) * self.0).round().max(1.0) as u32
    }
    fn i(self, v: i32) -> i32 {
        (f64::from(v) * self.0).round() as i32
    }
}
/// Width in pixels of the legend panel on the right of every figure, at 100 dpi.
const LEGEND_WIDTH: u32 = 210;
/// Margin, caption and label-area sizes, pixels at 100 dpi.
const MARGIN: u32 = 12;
const CAPTION: u32 = 40;
const X_LABEL_AREA: u32 = 45;
const Y_LABEL_AREA: u32 = 70;

/// Depth errors below this are drawn at this value on the log scale, m (the
/// axis otherwise follows the data: its lowest decade is the smallest error's).
pub const DEPTH_ERROR_FLOOR: f64 = 1e-18;

/// The stems of the figures [`write_figures`] writes, in order (each as `.svg` and `.png`).
pub const FIGURE_STEMS: [&str; 3] = ["image", "errors", "depth"];

/// The family name under which the bundled font is registered with plotters.
pub(crate) const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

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
/// and PNG: `image` (image-plane paths in pixels, v down, with the field-of-view
/// window, the desired features of each task, initial and final positions),
/// `errors` (`e_i(t) = ||s_i(t) - s_i*||` of Figs 1c, 2b, 3b, 4c, normalized
/// units) and `depth` (`|Z_m,i(t) - Z_i(t)|` of Figs 2c and 3c, metres, log scale
/// floored at [`DEPTH_ERROR_FLOOR`]).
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
    let image = ImageFigure::new(log, options);
    write_figure(&image, dir, FIGURE_STEMS[0], &mut written)?;
    let errors = TimeFigure::errors(log, options);
    write_figure(&errors, dir, FIGURE_STEMS[1], &mut written)?;
    let depth = TimeFigure::depth(log, options);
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
trait Figure {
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

// ---------------------------------------------------------------------------
// Curve pieces and clipping (pure geometry, unit-tested below)

/// A polyline drawn in one style: measured or predicted.
#[derive(Clone, Debug, PartialEq)]
struct Piece {
    predicted: bool,
    points: Vec<(f64, f64)>,
}

/// Splits a sampled curve into pieces of constant style. A `None` sample (a
/// non-finite value) breaks the curve. When the style changes between two finite
/// samples, the new piece starts at the last point of the previous one so that
/// the curve stays connected; the connecting segment takes the new style.
fn pieces(samples: impl IntoIterator<Item = (Option<(f64, f64)>, bool)>) -> Vec<Piece> {
    let mut out = Vec::new();
    let mut current: Option<Piece> = None;
    for (point, predicted) in samples {
        let Some(p) = point else {
            out.extend(current.take());
            continue;
        };
        match current.as_mut() {
            Some(c) if c.predicted == predicted => c.points.push(p),
            Some(c) => {
                let last = c.points.last().copied();
                out.extend(current.take());
                current = Some(Piece {
                    predicted,
                    points: last.into_iter().chain(std::iter::once(p)).collect(),
                });
            }
            None => {
                current = Some(Piece {
                    predicted,
                    points: vec![p],
                })
            }
        }
    }
    out.extend(current);
    out
}

/// `Some(p)` when both coordinates are finite.
fn finite(p: (f64, f64)) -> Option<(f64, f64)> {
    (p.0.is_finite() && p.1.is_finite()).then_some(p)
}

/// An axis-aligned rectangle `[x0, x1] x [y0, y1]` with `x0 < x1`, `y0 < y1`.
#[derive(Clone, Copy, Debug)]
struct Rect {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Rect {
    fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
}

/// Liang-Barsky: the parameters `0 <= t0 <= t1 <= 1` of the part of the segment
/// `a + t (b - a)` inside `r`, or `None` when it misses `r`.
fn clip_segment(a: (f64, f64), b: (f64, f64), r: &Rect) -> Option<(f64, f64)> {
    let d = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0_f64;
    let mut t1 = 1.0_f64;
    for (p, q) in [
        (-d.0, a.0 - r.x0),
        (d.0, r.x1 - a.0),
        (-d.1, a.1 - r.y0),
        (d.1, r.y1 - a.1),
    ] {
        if p.abs() < f64::MIN_POSITIVE {
            // parallel to this edge: inside its half-plane or not at all
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((t0, t1))
}

fn lerp(a: (f64, f64), b: (f64, f64), t: f64) -> (f64, f64) {
    (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
}

/// The parts of a polyline inside `r`, as polylines. Plotters does not clip to
/// the plotting area, and a diverging prediction can leave the image by orders of
/// magnitude: clipping keeps the drawing inside the axes and the pixel
/// coordinates small.
fn clip_polyline(points: &[(f64, f64)], r: &Rect) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    if let [p] = points {
        if r.contains(*p) {
            out.push(vec![*p]);
        }
        return out;
    }
    let mut current: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        match clip_segment(a, b, r) {
            Some((t0, t1)) => {
                // continue the current polyline only when this segment starts
                // where the previous one ended, inside the rectangle
                if t0 > 0.0 || current.is_empty() {
                    if current.len() > 1 {
                        out.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(lerp(a, b, t0));
                }
                current.push(lerp(a, b, t1));
                if t1 < 1.0 {
                    out.push(std::mem::take(&mut current));
                }
            }
            None => {
                if current.len() > 1 {
                    out.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() > 1 {
        out.push(current);
    }
    out
}

/// `[lo, hi]` of the finite values, or `None`.
fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A log axis from the decade below `lo` to the decade above `hi` (`0 < lo`),
/// spanning at least two decades so that it always has labelled ticks.
fn decade_range(lo: f64, hi: f64) -> (f64, f64) {
    let hi = hi.max(lo);
    let mut lo_d = lo.log10().floor();
    let mut hi_d = hi.log10().ceil();
    while hi_d - lo_d < 2.0 {
        lo_d -= 1.0;
        hi_d += 1.0;
    }
    (10f64.powf(lo_d), 10f64.powf(hi_d))
}

/// The time axis: the finite frame times, widened when they span no time.
fn time_range(log: &RunLog) -> (f64, f64) {
    let pad = if log.period.is_finite() && log.period > 0.0 {
        log.period
    } else {
        1.0
    };
    match finite_range(log.frames.iter().map(|f| f.t)) {
        Some((lo, hi)) if hi - lo > 1e-12 * hi.abs().max(1.0) => (lo, hi),
        Some((lo, hi)) => (lo - pad, hi + pad),
        None => (0.0, 1.0),
    }
}

/// Draws `title` centred in the top [`CAPTION`] pixels of `area` and returns the
/// rest. Done by hand rather than with plotters' caption so that the plotting
/// area has an exact size (the image keeps its aspect ratio).
fn titled<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    k: Scale,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let (top, rest) = area.split_vertically(k.px(CAPTION));
    let (w, h) = top.dim_in_pixel();
    let style = (FONT, k.px(22))
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Center));
    top.draw(&Text::new(
        title.to_string(),
        ((w / 2) as i32, (h / 2 + k.px(MARGIN) / 2) as i32),
        style,
    ))?;
    Ok(rest)
}

// ---------------------------------------------------------------------------
// Legend panel (drawn by hand on the right: it never hides a curve)

enum Mark {
    /// Text only, no swatch.
    Note,
    Line(RGBColor, u32),
    Dashed(RGBColor),
    Cross(RGBColor),
    Circle(RGBColor, bool),
    Box(RGBColor),
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(Mark, String)],
    k: Scale,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let text = (FONT, k.px(15))
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let top = k.px(CAPTION + MARGIN + 10) as i32;
    for (row, (mark, label)) in entries.iter().enumerate() {
        let y = top + k.i(26) * row as i32;
        let (x0, x1, xc) = (k.i(8), k.i(40), k.i(24));
        match mark {
            Mark::Note => {}
            Mark::Line(c, w) => {
                area.draw(&PathElement::new(
                    vec![(x0, y), (x1, y)],
                    c.stroke_width(k.px(*w)),
                ))?;
            }
            Mark::Dashed(c) => {
                area.draw(&DashedPathElement::new(
                    vec![(x0, y), (x1, y)],
                    k.px(5),
                    k.px(4),
                    c.stroke_width(k.px(1)),
                ))?;
            }
            Mark::Cross(c) => area.draw(&Cross::new((xc, y), k.px(6), c.stroke_width(k.px(2))))?,
            Mark::Circle(c, filled) => {
                let style = if *filled {
                    c.filled()
                } else {
                    c.stroke_width(k.px(2))
                };
                area.draw(&Circle::new((xc, y), 5, style))?;
            }
            Mark::Box(c) => area.draw(&Rectangle::new(
                [(x0 + k.i(4), y - k.i(8)), (x1 - k.i(4), y + k.i(8))],
                c.stroke_width(k.px(2)),
            ))?,
        }
        area.draw(&Text::new(label.clone(), (x1 + k.i(10), y), text.clone()))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// The image-plane figure (Figs 1a, 1b, 2a, 3a, 4a, 4b)

struct ImageFigure<'a> {
    log: &'a RunLog,
    options: FigureOptions,
    /// The image, `[0, width] x [0, height]` in pixels.
    bounds: Rect,
    /// Per feature, the pieces of the path the control law used, in pixels.
    paths: Vec<Vec<Piece>>,
    /// Per feature, the true path during predicted phases, in pixels.
    true_paths: Vec<Vec<Vec<(f64, f64)>>>,
    /// Per task, the desired features in pixels (finite ones).
    desired: Vec<Vec<(f64, f64)>>,
    initial: Vec<(f64, f64)>,
    last: Vec<(f64, f64)>,
}

impl<'a> ImageFigure<'a> {
    fn new(log: &'a RunLog, options: &FigureOptions) -> Self {
        let cam = &log.camera;
        let n = log.n_features();
        let normalized = options.normalized;
        let px = |s: &vs_geom::ImagePoint| {
            if normalized {
                finite((s.x, s.y))
            } else {
                let p = cam.to_pixel(s);
                finite((p.u, p.v))
            }
        };
        let (w, h) = (f64::from(cam.width), f64::from(cam.height));
        let bounds = if normalized {
            Rect {
                x0: -cam.u0 / cam.px,
                x1: (w - cam.u0) / cam.px,
                y0: -cam.v0 / cam.py,
                y1: (h - cam.v0) / cam.py,
            }
        } else {
            Rect {
                x0: 0.0,
                x1: w,
                y0: 0.0,
                y1: h,
            }
        };
        // a step longer than a quarter of the image's diagonal between two
        // frames is a jump of a diverging prediction, not a path: no line
        let max_step = 0.25 * (bounds.x1 - bounds.x0).hypot(bounds.y1 - bounds.y0);
        let paths = (0..n)
            .map(|i| {
                split_jumps(
                    pieces(log.frames.iter().map(|f| (px(&f.s[i]), !f.measured[i]))),
                    max_step,
                )
            })
            .collect();
        // the truth while the feature is predicted; `None` while measured breaks it
        let true_paths = (0..n)
            .map(|i| {
                pieces(log.frames.iter().map(|f| {
                    let p = if f.measured[i] {
                        None
                    } else {
                        px(&f.s_true[i])
                    };
                    (p, true)
                }))
                .into_iter()
                .map(|p| p.points)
                .collect()
            })
            .collect();
        let desired = log
            .s_star
            .iter()
            .map(|task| task.iter().filter_map(&px).collect())
            .collect();
        let initial = log
            .frames
            .first()
            .map(|f| f.s.iter().filter_map(&px).collect())
            .unwrap_or_default();
        let last = log
            .frames
            .last()
            .map(|f| f.s.iter().filter_map(&px).collect())
            .unwrap_or_default();
        Self {
            log,
            options: *options,
            bounds,
            paths,
            true_paths,
            desired,
            initial,
            last,
        }
    }

    fn any_predicted(&self) -> bool {
        self.paths.iter().flatten().any(|p| p.predicted)
    }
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

/// Each piece cut where two consecutive points are farther apart than
/// `max_step` (the parts keep the piece's style; single points stay as dots).
fn split_jumps(pieces: Vec<Piece>, max_step: f64) -> Vec<Piece> {
    let mut out = Vec::with_capacity(pieces.len());
    for piece in pieces {
        let mut current: Vec<(f64, f64)> = Vec::new();
        for p in piece.points {
            if let Some(q) = current.last() {
                if (p.0 - q.0).hypot(p.1 - q.1) > max_step {
                    out.push(Piece {
                        predicted: piece.predicted,
                        points: std::mem::take(&mut current),
                    });
                }
            }
            current.push(p);
        }
        if !current.is_empty() {
            out.push(Piece {
                predicted: piece.predicted,
                points: current,
            });
        }
    }
    out
}

impl Figure for ImageFigure<'_> {
    fn size(&self) -> (u32, u32) {
        self.options.image_size(&self.log.camera)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let k = self.options.scale();
        let normalized = self.options.normalized;
        root.fill(&WHITE)?;
        let (width, _) = self.size();
        let (left, right) = root.split_horizontally(width - k.px(LEGEND_WIDTH));
        let b = self.bounds;
        let left = titled(&left, "image-plane paths", k)?;
        let mut chart = ChartBuilder::on(&left)
            .margin(k.px(MARGIN))
            .x_label_area_size(k.px(X_LABEL_AREA))
            .y_label_area_size(k.px(Y_LABEL_AREA))
            // v grows downwards, as in an image
            .build_cartesian_2d(b.x0..b.x1, b.y1..b.y0)?;
        chart
            .configure_mesh()
            .x_desc(if normalized {
                "x (normalized)"
            } else {
                "u (px)"
            })
            .y_desc(if normalized {
                "y (normalized)"
            } else {
                "v (px)"
            })
            .x_label_formatter(&|v| {
                if normalized {
                    format!("{v:.2}")
                } else {
                    format!("{v:.0}")
                }
            })
            .y_label_formatter(&|v| {
                if normalized {
                    format!("{v:.2}")
                } else {
                    format!("{v:.0}")
                }
            })
            .max_light_lines(4)
            .label_style((FONT, k.px(14)))
            .axis_desc_style((FONT, k.px(16)))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()?;

        if let Some(w) = &self.log.window {
            let cam = &self.log.camera;
            let (wu0, wu1, wv0, wv1) = if normalized {
                (
                    (w.u_min - cam.u0) / cam.px,
                    (w.u_max - cam.u0) / cam.px,
                    (w.v_min - cam.v0) / cam.py,
                    (w.v_max - cam.v0) / cam.py,
                )
            } else {
                (w.u_min, w.u_max, w.v_min, w.v_max)
            };
            // the part of the window inside the image, in case it overhangs
            let (u0, u1) = (wu0.max(b.x0), wu1.min(b.x1));
            let (v0, v1) = (wv0.max(b.y0), wv1.min(b.y1));
            if u0 < u1 && v0 < v1 {
                // a closed path rather than a rectangle: SVG rectangles drop the stroke width
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(u0, v0), (u1, v0), (u1, v1), (u0, v1), (u0, v0)],
                    WINDOW.stroke_width(k.px(3)),
                )))?;
            }
        }

        // true paths of predicted features first, so that predictions draw over them
        for polyline in self.true_paths.iter().flatten() {
            for part in clip_polyline(polyline, &b) {
                chart.draw_series(std::iter::once(PathElement::new(
                    part,
                    MEASURED_CURVE.stroke_width(k.px(1)),
                )))?;
            }
        }
        // predicted pieces last: an occlusion phase stays visible where curves overlap
        let ordered = self
            .paths
            .iter()
            .flatten()
            .filter(|p| !p.predicted)
            .chain(self.paths.iter().flatten().filter(|p| p.predicted));
        for piece in ordered {
            let color = if piece.predicted {
                PREDICTED
            } else {
                MEASURED_PATH
            };
            for part in clip_polyline(&piece.points, &b) {
                if let [p] = part.as_slice() {
                    chart.draw_series(std::iter::once(Circle::new(*p, k.px(2), color.filled())))?;
                } else {
                    chart.draw_series(std::iter::once(PathElement::new(
                        part,
                        color.stroke_width(k.px(2)),
                    )))?;
                }
            }
        }
        for (task, desired) in self.desired.iter().enumerate() {
            let color = TASK_COLORS[task % TASK_COLORS.len()];
            chart.draw_series(
                desired
                    .iter()
                    .filter(|p| b.contains(**p))
                    .map(|p| Cross::new(*p, k.px(7), color.stroke_width(k.px(2)))),
            )?;
        }
        chart.draw_series(
            self.initial
                .iter()
                .filter(|p| b.contains(**p))
                .map(|p| Circle::new(*p, k.px(6), INITIAL.stroke_width(k.px(2)))),
        )?;
        let label = (FONT, k.px(14)).into_font().color(&INITIAL);
        for (i, p) in self.initial.iter().enumerate() {
            if b.contains(*p) {
                chart.draw_series(std::iter::once(
                    EmptyElement::at(*p)
                        + Text::new(format!("{i}"), (k.i(8), k.i(-18)), label.clone()),
                ))?;
            }
        }
        chart.draw_series(
            self.last
                .iter()
                .filter(|p| b.contains(**p))
                .map(|p| Circle::new(*p, k.px(4), FINAL.filled())),
        )?;

        let mut legend = vec![(Mark::Line(MEASURED_PATH, 2), "measured path".to_string())];
        if self.any_predicted() {
            legend.push((Mark::Line(PREDICTED, 2), "predicted path".to_string()));
            legend.push((
                Mark::Line(MEASURED_CURVE, 1),
                "true path (predicted)".to_string(),
            ));
        }
        for task in 0..self.desired.len() {
            legend.push((
                Mark::Cross(TASK_COLORS[task % TASK_COLORS.len()]),
                if self.desired.len() > 1 {
                    format!("desired s*, task {}", task + 1)
                } else {
                    "desired s*".to_string()
                },
            ));
        }
        legend.push((Mark::Circle(INITIAL, false), "initial".to_string()));
        legend.push((Mark::Circle(FINAL, true), "final".to_string()));
        if self.log.window.is_some() {
            legend.push((Mark::Box(WINDOW), "field of view".to_string()));
        }
        draw_legend(&right, &legend, k)
    }
}

// ---------------------------------------------------------------------------
// The time plots (Figs 1c, 2b, 2c, 3b, 3c, 4c)

struct TimeFigure<'a> {
    log: &'a RunLog,
    options: FigureOptions,
    title: &'static str,
    y_desc: &'static str,
    measured_label: &'static str,
    predicted_label: &'static str,
    log_scale: bool,
    /// Per feature, the pieces of the curve `(t, value)`.
    curves: Vec<Vec<Piece>>,
    /// Times at which the task changes.
    switches: Vec<f64>,
}

impl<'a> TimeFigure<'a> {
    /// Per feature, the pieces of `(t, value(frame, i))`, predicted where not measured.
    fn curves(log: &RunLog, value: impl Fn(&crate::FrameRecord, usize) -> f64) -> Vec<Vec<Piece>> {
        (0..log.n_features())
            .map(|i| {
                pieces(log.frames.iter().map(|f| {
                    let p = if f.t.is_finite() {
                        finite((f.t, value(f, i)))
                    } else {
                        None
                    };
                    (p, !f.measured[i])
                }))
            })
            .collect()
    }

    fn switches(log: &RunLog) -> Vec<f64> {
        log.frames
            .windows(2)
            .filter(|w| w[0].task != w[1].task && w[1].t.is_finite())
            .map(|w| w[1].t)
            .collect()
    }

    /// `e_i(t) = ||s_i(t) - s_i*||` against the desired feature of the running
    /// task, in pixels (`px dx`, `py dy`) unless the options ask for normalized units.
    fn errors(log: &'a RunLog, options: &FigureOptions) -> Self {
        let cam = log.camera;
        let normalized = options.normalized;
        let curves = Self::curves(log, |f, i| {
            let d = &log.s_star[f.task][i];
            let (dx, dy) = (f.s[i].x - d.x, f.s[i].y - d.y);
            if normalized {
                dx.hypot(dy)
            } else {
                (cam.px * dx).hypot(cam.py * dy)
            }
        });
        Self {
            log,
            options: *options,
            title: "feature errors e_i(t) = ||s_i - s_i*||",
            y_desc: if normalized {
                "e_i (normalized)"
            } else {
                "e_i (px)"
            },
            measured_label: "e_i, measured",
            predicted_label: "e_i, predicted",
            log_scale: false,
            curves,
            switches: Self::switches(log),
        }
    }

    /// `|Z_m,i(t) - Z_i(t)|`, floored at [`DEPTH_ERROR_FLOOR`].
    fn depth(log: &'a RunLog, options: &FigureOptions) -> Self {
        let curves = Self::curves(log, |f, i| {
            let e = (f.z_model[i] - f.z_true[i]).abs();
            if e.is_finite() {
                e.max(DEPTH_ERROR_FLOOR)
            } else {
                e
            }
        });
        Self {
            log,
            options: *options,
            title: "depth errors |Z_m,i - Z_i|",
            y_desc: "|Z_m,i - Z_i| (m)",
            measured_label: "measured",
            predicted_label: "predicted",
            log_scale: true,
            curves,
            switches: Self::switches(log),
        }
    }

    fn y_range(&self) -> (f64, f64) {
        let values = self
            .curves
            .iter()
            .flatten()
            .flat_map(|p| p.points.iter().map(|q| q.1));
        let range = finite_range(values);
        if self.log_scale {
            match range {
                Some((lo, hi)) => decade_range(lo.max(DEPTH_ERROR_FLOOR), hi),
                None => (DEPTH_ERROR_FLOOR, 1.0),
            }
        } else {
            match range {
                Some((_, hi)) if hi > 0.0 => (0.0, hi * 1.05),
                _ => (0.0, 1.0),
            }
        }
    }

    fn any_predicted(&self) -> bool {
        self.curves.iter().flatten().any(|p| p.predicted)
    }

    fn draw_curves<DB: DrawingBackend, X, Y>(
        &self,
        chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
        y_range: (f64, f64),
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
    where
        X: Ranged<ValueType = f64>,
        Y: Ranged<ValueType = f64>,
    {
        let k = self.options.scale();
        for t in &self.switches {
            chart.draw_series(std::iter::once(DashedPathElement::new(
                vec![(*t, y_range.0), (*t, y_range.1)],
                k.px(6),
                k.px(5),
                TASK_SWITCH.stroke_width(k.px(1)),
            )))?;
        }
        // predicted pieces last: an occlusion phase stays visible where curves overlap
        let ordered = self
            .curves
            .iter()
            .flatten()
            .filter(|p| !p.predicted)
            .chain(self.curves.iter().flatten().filter(|p| p.predicted));
        for piece in ordered {
            let color = if piece.predicted {
                PREDICTED
            } else {
                MEASURED_CURVE
            };
            if let [p] = piece.points.as_slice() {
                chart.draw_series(std::iter::once(Circle::new(*p, k.px(3), color.filled())))?;
            } else {
                chart.draw_series(std::iter::once(PathElement::new(
                    piece.points.clone(),
                    color.stroke_width(k.px(2)),
                )))?;
            }
        }
        Ok(())
    }
}

impl Figure for TimeFigure<'_> {
    fn size(&self) -> (u32, u32) {
        self.options.time_size()
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let k = self.options.scale();
        root.fill(&WHITE)?;
        let (left, right) = root.split_horizontally(self.size().0 - k.px(LEGEND_WIDTH));
        let (t0, t1) = time_range(self.log);
        let (y0, y1) = self.y_range();
        let left = titled(&left, self.title, k)?;
        let mut builder = ChartBuilder::on(&left);
        builder
            .margin(k.px(MARGIN))
            .x_label_area_size(k.px(X_LABEL_AREA))
            .y_label_area_size(k.px(Y_LABEL_AREA));
        if self.log_scale {
            let mut chart = builder.build_cartesian_2d(t0..t1, (y0..y1).log_scale())?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(self.y_desc)
                .max_light_lines(4)
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style((FONT, k.px(14)))
                .axis_desc_style((FONT, k.px(16)))
                .light_line_style(RGBColor(235, 235, 235))
                .bold_line_style(RGBColor(215, 215, 215))
                .draw()?;
            self.draw_curves(&mut chart, (y0, y1))?;
        } else {
            let mut chart = builder.build_cartesian_2d(t0..t1, y0..y1)?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(self.y_desc)
                .max_light_lines(4)
                .label_style((FONT, k.px(14)))
                .axis_desc_style((FONT, k.px(16)))
                .light_line_style(RGBColor(235, 235, 235))
                .bold_line_style(RGBColor(215, 215, 215))
                .draw()?;
            self.draw_curves(&mut chart, (y0, y1))?;
        }

        let mut legend = vec![(
            Mark::Line(MEASURED_CURVE, 2),
            self.measured_label.to_string(),
        )];
        if self.any_predicted() {
            legend.push((Mark::Line(PREDICTED, 2), self.predicted_label.to_string()));
        }
        if !self.switches.is_empty() {
            legend.push((Mark::Dashed(TASK_SWITCH), "task switch".to_string()));
        }
        legend.push((Mark::Note, format!("{} features", self.log.n_features())));
        draw_legend(&right, &legend, k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const R: Rect = Rect {
        x0: 0.0,
        x1: 640.0,
        y0: 0.0,
        y1: 480.0,
    };

    #[test]
    fn pieces_split_on_flag_and_break_on_nan() {
        let s = |x: f64| Some((x, x));
        let got = pieces([
            (s(0.0), false),
            (s(1.0), false),
            (s(2.0), true),
            (s(3.0), true),
            (None, true),
            (s(5.0), true),
            (s(6.0), false),
        ]);
        let want = vec![
            Piece {
                predicted: false,
                points: vec![(0.0, 0.0), (1.0, 1.0)],
            },
            // starts at the last measured point: the curve stays connected
            Piece {
                predicted: true,
                points: vec![(1.0, 1.0), (2.0, 2.0), (3.0, 3.0)],
            },
            Piece {
                predicted: true,
                points: vec![(5.0, 5.0)],
            },
            Piece {
                predicted: false,
                points: vec![(5.0, 5.0), (6.0, 6.0)],
            },
        ];
        assert_eq!(got, want);
        assert!(pieces(std::iter::empty()).is_empty());
        assert!(pieces([(None, false), (None, true)]).is_empty());
    }

    #[test]
    fn clip_keeps_inside_and_cuts_at_the_border() {
        // inside: unchanged
        let inside = [(10.0, 10.0), (20.0, 30.0), (40.0, 5.0)];
        assert_eq!(clip_polyline(&inside, &R), vec![inside.to_vec()]);
        // leaves through u = 640 at v = 100, comes back through the same edge
        let out_and_back = [(600.0, 100.0), (680.0, 100.0), (600.0, 200.0)];
        let parts = clip_polyline(&out_and_back, &R);
        assert_eq!(parts.len(), 2);
        assert!((parts[0][1].0 - 640.0).abs() < 1e-9 && (parts[0][1].1 - 100.0).abs() < 1e-9);
        // (680,100) -> (600,200) crosses u = 640 at t = 0.5, v = 150
        assert!((parts[1][0].0 - 640.0).abs() < 1e-9 && (parts[1][0].1 - 150.0).abs() < 1e-9);
        // a diverging prediction far away: nothing drawn, nothing huge
        assert!(clip_polyline(&[(1e12, 1e12), (2e12, -1e12)], &R).is_empty());
        // crossing the whole image
        let across = clip_polyline(&[(-1e9, 240.0), (1e9, 240.0)], &R);
        assert_eq!(across.len(), 1);
        assert!((across[0][0].0).abs() < 1e-6 && (across[0][1].0 - 640.0).abs() < 1e-6);
        // single points
        assert_eq!(clip_polyline(&[(1.0, 2.0)], &R), vec![vec![(1.0, 2.0)]]);
        assert!(clip_polyline(&[(-1.0, 2.0)], &R).is_empty());
    }

    #[test]
    fn ranges_skip_nan_and_widen_empty_spans() {
        assert_eq!(
            finite_range([f64::NAN, 2.0, -1.0, f64::INFINITY]),
            Some((-1.0, 2.0))
        );
        assert_eq!(finite_range([f64::NAN]), None);
    }

    #[test]
    fn log_axis_spans_whole_decades() {
        // relative tolerance 1e-12: powf of an integer exponent is exact to a few ulps
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        let (lo, hi) = decade_range(DEPTH_ERROR_FLOOR, DEPTH_ERROR_FLOOR);
        assert!(close(lo, 1e-10) && close(hi, 1e-8), "{lo} {hi}");
        let (lo, hi) = decade_range(3e-7, 0.2);
        assert!(close(lo, 1e-7) && close(hi, 1.0), "{lo} {hi}");
        let (lo, hi) = decade_range(0.02, 0.05);
        assert!(close(lo, 1e-3) && close(hi, 1.0), "{lo} {hi}");
    }

    /// Distance from `p` to the segment `[a, b]`.
    fn dist_to_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
        let d = (b.0 - a.0, b.1 - a.1);
        let l2 = d.0 * d.0 + d.1 * d.1;
        let t = if l2 > 0.0 {
            (((p.0 - a.0) * d.0 + (p.1 - a.1) * d.1) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = lerp(a, b, t);
        (p.0 - q.0).hypot(p.1 - q.1)
    }

    proptest! {
        /// Every clipped point lies inside the rectangle and on the original
        /// polyline, and every original vertex inside the rectangle is kept.
        /// Tolerance 1e-9 px: coordinates below 2e3 px, so a few ulps of the
        /// interpolation `a + t (b - a)` are below 1e-12.
        #[test]
        fn clipped_polylines_lie_inside_and_on_the_path(
            pts in prop::collection::vec((-1000.0..1640.0f64, -1000.0..1480.0f64), 1..12)
        ) {
            let parts = clip_polyline(&pts, &R);
            for part in &parts {
                for p in part {
                    prop_assert!(p.0 >= -1e-9 && p.0 <= 640.0 + 1e-9);
                    prop_assert!(p.1 >= -1e-9 && p.1 <= 480.0 + 1e-9);
                    let on_path = if pts.len() == 1 {
                        (p.0 - pts[0].0).hypot(p.1 - pts[0].1)
                    } else {
                        pts.windows(2)
                            .map(|w| dist_to_segment(*p, w[0], w[1]))
                            .fold(f64::INFINITY, f64::min)
                    };
                    prop_assert!(on_path < 1e-9, "point {p:?} off the path by {on_path}");
                }
            }
            for v in pts.iter().filter(|v| R.contains(**v)) {
                let kept = parts.iter().flatten().any(|p| (p.0 - v.0).hypot(p.1 - v.1) < 1e-9);
                prop_assert!(kept, "vertex {v:?} inside the image was dropped");
            }
        }
    }
}
